//! Lights in camera space, in the units of the scene description (Blender's, converted as
//! Cycles converts them), with their shadows.
//!
//! Interface: [`Light::illuminate_grid`] gives, for a grid's shading points and their normals,
//! the directions light arrives from and the irradiance each delivers (already shadowed): one
//! sample for point, spot and distant lights, `light_samples` stratified samples for sphere,
//! rect, disk and dome lights, the grid's shadow rays traced together ([`Light::illuminate`]
//! for one point). Shadows come from the frame's [`Visibility`] when
//! the light has one ([`Light::with_visibility`]), so materials never see how shadows are
//! computed.

use std::f32::consts::PI;
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec2, Vec3};
use reyes_scene as desc;

use super::area_lights::{sample_sphere, LightSample, Planar};
use super::dome::{Dome, LatLong};
use super::light_sequence::{hash, SampleSequence};
use super::Visibility;

/// Samples per shading vertex of area and dome lights when the options give none.
pub const DEFAULT_LIGHT_SAMPLES: u32 = 16;

/// How many times its first samples a point takes of an area light it sees only part of
/// (a penumbra, or a light across its horizon). Measured on `area-light-soft-shadow` at 16
/// samples (README, "Lights"): 4 takes the noise against a converged render from 0.0021 to
/// 0.0015 RMS for 1.6 times the shadow rays; 16 reaches only 0.0014 for 3.9 times.
pub const PENUMBRA_REFINEMENT: u32 = 4;

/// Most light samples (with their shadow rays) one pass of [`Light::illuminate_grid`] holds:
/// enough points for full packets of rays, few enough that a grid of 289 points at 1024 light
/// samples does not hold 26 MB of them at once (about 1.5 MB here).
pub const SAMPLES_PER_PASS: usize = 16 * 1024;

/// What emits, in camera space.
#[derive(Debug, Clone)]
enum Emitter {
    /// Radiant intensity `intensity` (W/sr per channel) from `position`, optionally a sphere of
    /// `radius`, optionally masked by a spot cone.
    Point {
        position: Vec3,
        intensity: Vec3,
        radius: f32,
        cone: Option<Cone>,
    },
    /// Parallel light.
    Distant { to_light: Vec3, irradiance: Vec3 },
    /// A rectangle or disk.
    Planar(Planar),
    /// Light from every direction.
    Dome(Dome),
}

/// A spot light's cone, as Cycles masks a Blender spot light.
#[derive(Debug, Clone, Copy)]
struct Cone {
    /// Unit direction the cone points.
    axis: Vec3,
    /// Cosine of the outer half-angle (zero light beyond).
    cos_outer: f32,
    /// How far above `cos_outer` the cosine rises before the light is full: Blender's
    /// spot_blend times `1 − cos_outer` (Cycles' `spot_smooth`); 0 is a hard cone.
    smooth: f32,
}

impl Cone {
    /// The cone of half-angle `outer_deg` whose edge softens over `blend` (Blender's
    /// spot_blend, clamped to [0, 1]) of its cosine range.
    fn new(axis: Vec3, outer_deg: f32, blend: f32) -> Cone {
        let cos_outer = outer_deg.to_radians().cos();
        Cone {
            axis,
            cos_outer,
            smooth: (1.0 - cos_outer) * blend.clamp(0.0, 1.0),
        }
    }

    /// The mask for light leaving along unit `dir`: Cycles' `spot_attenuation`, a smoothstep
    /// from 0 to 1 as the cosine rises from `cos_outer` to `cos_outer + smooth`.
    fn mask(&self, dir: Vec3) -> f32 {
        let t = dir.dot(self.axis) - self.cos_outer;
        if t <= 0.0 {
            0.0
        } else if t >= self.smooth {
            1.0
        } else {
            let x = t / self.smooth;
            x * x * (3.0 - 2.0 * x)
        }
    }
}

/// A light moved to camera space, ready to illuminate points.
#[derive(Debug, Clone)]
pub struct Light {
    emitter: Emitter,
    /// Samples per shading point (1 for lights without extent).
    samples: u32,
    /// What answers its shadow queries, when it has shadows.
    visibility: Option<Arc<dyn Visibility>>,
    /// Whether the description asks for shadows.
    shadows: bool,
    /// Decorrelates the sample patterns of different lights.
    salt: u32,
}

impl Light {
    /// Moves a described light into camera space (reading a dome's image), with
    /// [`DEFAULT_LIGHT_SAMPLES`] samples and no shadows until [`Light::with_visibility`].
    pub fn new(light: &desc::Light, world_to_camera: &Mat4) -> Result<Light, String> {
        let point = |p: Vec3| world_to_camera.transform_point3(p);
        let dir = |d: Vec3| world_to_camera.transform_vector3(d).normalize_or_zero();
        let power_intensity = |power_w: f32, color: Vec3| color * (power_w / (4.0 * PI));
        let (emitter, shadows) = match light {
            &desc::Light::Point {
                position,
                power_w,
                color,
                radius,
                shadows,
            } => (
                Emitter::Point {
                    position: point(position),
                    intensity: power_intensity(power_w, color),
                    radius,
                    cone: None,
                },
                shadows,
            ),
            &desc::Light::Spot {
                position,
                direction,
                power_w,
                outer_deg,
                blend,
                color,
                radius,
                shadows,
            } => (
                Emitter::Point {
                    position: point(position),
                    intensity: power_intensity(power_w, color),
                    radius,
                    cone: Some(Cone::new(dir(direction), outer_deg, blend)),
                },
                shadows,
            ),
            &desc::Light::Distant {
                direction,
                irradiance,
                color,
                shadows,
            } => (
                Emitter::Distant {
                    to_light: -dir(direction),
                    irradiance: color * irradiance,
                },
                shadows,
            ),
            &desc::Light::Rect {
                transform,
                width,
                height,
                power_w,
                color,
                shadows,
            } => (
                planar(
                    world_to_camera,
                    transform,
                    width / 2.0,
                    height / 2.0,
                    false,
                    color * power_w,
                ),
                shadows,
            ),
            &desc::Light::Disk {
                transform,
                radius,
                power_w,
                color,
                shadows,
            } => (
                planar(
                    world_to_camera,
                    transform,
                    radius,
                    radius,
                    true,
                    color * power_w,
                ),
                shadows,
            ),
            desc::Light::Dome {
                color,
                strength,
                texture,
                transform,
                shadows,
            } => {
                let map = match texture {
                    None => None,
                    Some(path) => Some(Arc::new(LatLong::read(path)?)),
                };
                let camera_to_world = Mat3::from_mat4(world_to_camera.inverse());
                let world_to_dome = Mat3::from_mat4(*transform).inverse();
                (
                    Emitter::Dome(Dome {
                        radiance: *color * *strength,
                        map,
                        camera_to_dome: world_to_dome * camera_to_world,
                    }),
                    *shadows,
                )
            }
        };
        let salt = hash(
            format!("{light:?}")
                .bytes()
                .fold(0u32, |h, b| h.rotate_left(5) ^ u32::from(b)),
        );
        Ok(Light {
            emitter,
            samples: DEFAULT_LIGHT_SAMPLES,
            visibility: None,
            shadows,
            salt,
        })
    }

    /// The light taking `samples` (≥ 1) samples per shading point when it has extent.
    pub fn with_samples(mut self, samples: u32) -> Light {
        self.samples = samples.max(1);
        self
    }

    /// The light shadowed as `visibility` says (unless its description turns shadows off).
    pub fn with_visibility(mut self, visibility: &Arc<dyn Visibility>) -> Light {
        if self.shadows {
            self.visibility = Some(visibility.clone());
        }
        self
    }

    /// Whether the light asks for shadows.
    pub fn casts_shadows(&self) -> bool {
        self.shadows
    }

    /// Samples taken per shading point at first, and whether a point that sees only part of
    /// the light takes [`PENUMBRA_REFINEMENT`] times as many.
    fn sample_count(&self) -> (u32, bool) {
        match &self.emitter {
            Emitter::Point { radius, .. } if *radius > 0.0 => (self.samples, true),
            Emitter::Point { .. } | Emitter::Distant { .. } => (1, false),
            Emitter::Planar(_) => (self.samples, true),
            // Nearly every point sees part of the sky, so refining would multiply every ray.
            Emitter::Dome(_) => (self.samples, false),
        }
    }

    /// The light arriving at each point `p[i]`, whose unit normal facing the viewer is `n[i]`,
    /// handed to `lit(i, direction, irradiance)` point by point: for each sample, the unit
    /// direction towards the light and the irradiance it delivers on a surface facing it (no
    /// cosine term; shadowed; divided by the number of samples). Directions below the horizon
    /// of `n[i]`, and samples the light does not reach, are not given: they light nothing, and
    /// skipping those below the horizon saves shadow rays.
    ///
    /// Point, spot and distant lights take one sample a point. Lights with extent take
    /// `light_samples` samples of a (0, 2)-sequence scrambled per point and light; where those
    /// disagree (some shadowed or below the horizon, others not: a penumbra) the point takes
    /// the sequence on to [`PENUMBRA_REFINEMENT`] times as many, which keeps the set stratified
    /// (README, "Lights": measured on `area-light-soft-shadow`). Each pass's shadow rays are
    /// traced together ([`Visibility::transmissions`]): a grid's rays towards one light start
    /// close together and head nearly the same way. The points are lit a run at a time, so a
    /// pass holds at most [`SAMPLES_PER_PASS`] samples (or one point's) whatever the grid's
    /// size and the light's sample count.
    pub fn illuminate_grid(&self, p: &[Vec3], n: &[Vec3], mut lit: impl FnMut(usize, Vec3, Vec3)) {
        let (count, refine) = self.sample_count();
        let most = if refine {
            count.saturating_mul(PENUMBRA_REFINEMENT)
        } else {
            count
        };
        let run = (SAMPLES_PER_PASS / most.max(1) as usize).max(1);
        for start in (0..p.len()).step_by(run) {
            self.illuminate_run(
                p,
                n,
                start..(start + run).min(p.len()),
                (count, refine),
                &mut lit,
            );
        }
    }

    /// [`Light::illuminate_grid`] for the points `points` of `p`, taking `count` samples a
    /// point and refining penumbrae if `refine`.
    fn illuminate_run(
        &self,
        p: &[Vec3],
        n: &[Vec3],
        points: std::ops::Range<usize>,
        (count, refine): (u32, bool),
        lit: &mut impl FnMut(usize, Vec3, Vec3),
    ) {
        let first = self.samples_at(p, n, points.clone().map(|i| (i, 0..count)));
        let per_point = count as usize;
        let seen = |s: &Option<Shadowed>| s.as_ref().map_or(Vec3::ZERO, |s| s.through);
        let in_penumbra =
            |samples: &[Option<Shadowed>]| samples.iter().any(|s| seen(s) != seen(&samples[0]));
        let refined: Vec<usize> = if refine {
            first
                .chunks_exact(per_point)
                .zip(points.clone())
                .filter(|(samples, _)| in_penumbra(samples))
                .map(|(_, i)| i)
                .collect()
        } else {
            Vec::new()
        };
        let total = count.saturating_mul(PENUMBRA_REFINEMENT);
        let more = self.samples_at(p, n, refined.iter().map(|&i| (i, count..total)));
        let mut more = more.chunks_exact((total - count) as usize);
        let mut refined = refined.into_iter().peekable();
        for (i, taken) in points.zip(first.chunks_exact(per_point)) {
            let extra = refined.next_if_eq(&i).and_then(|_| more.next());
            let weight = 1.0 / (taken.len() + extra.map_or(0, <[_]>::len)) as f32;
            for s in taken.iter().chain(extra.into_iter().flatten()).flatten() {
                let e = s.e * s.through;
                if e.max_element() > 0.0 {
                    lit(i, s.l, e * weight);
                }
            }
        }
    }

    /// [`Light::illuminate_grid`] at one point `p` with normal `n`: for a shader that works point
    /// by point (a grid's points at once trace their shadow rays together).
    pub fn illuminate(&self, p: Vec3, n: Vec3) -> impl Iterator<Item = (Vec3, Vec3)> {
        let mut lit = Vec::new();
        self.illuminate_grid(&[p], &[n], |_, l, e| lit.push((l, e)));
        lit.into_iter()
    }

    /// For each `(i, ks)` of `wanted`, the samples `ks` of the sequence at point `p[i]` with
    /// normal `n[i]`, in that order: `None` below the horizon, else shadowed, every shadow ray
    /// of the call traced together.
    fn samples_at(
        &self,
        p: &[Vec3],
        n: &[Vec3],
        wanted: impl Iterator<Item = (usize, std::ops::Range<u32>)>,
    ) -> Vec<Option<Shadowed>> {
        let mut taken = Vec::new();
        let mut rays = Vec::new();
        let mut traced = Vec::new();
        for (i, ks) in wanted {
            let (p, n) = (p[i], n[i]);
            let scramble = self.scramble(p);
            for k in ks {
                let s = self.sample_above(p, n, scramble.at(k));
                if let (Some(s), Some(occ)) = (&s, &self.visibility) {
                    traced.push(taken.len());
                    rays.push(shadow_ray(occ.as_ref(), p, n, s));
                }
                taken.push(s.map(|s| Shadowed {
                    l: s.l,
                    e: s.e,
                    through: Vec3::ONE,
                }));
            }
        }
        if let Some(occ) = &self.visibility {
            let mut through = vec![Vec3::ZERO; rays.len()];
            occ.transmissions(&rays, &mut through);
            for (at, t) in traced.into_iter().zip(through) {
                if let Some(s) = &mut taken[at] {
                    s.through = t;
                }
            }
        }
        taken
    }

    /// The (0, 2)-sequence of this light's samples at `p`, scrambled by the point and light.
    fn scramble(&self, p: Vec3) -> SampleSequence {
        SampleSequence::scrambled(hash(
            p.x.to_bits() ^ hash(p.y.to_bits() ^ hash(p.z.to_bits() ^ self.salt)),
        ))
    }

    /// One unshadowed sample for `u` in [0, 1)² that can light a surface of normal `n`: above
    /// its horizon. Both the point-by-point and the grid paths take their samples here, so
    /// they light and shadow the same points.
    #[inline]
    fn sample_above(&self, p: Vec3, n: Vec3, u: Vec2) -> Option<LightSample> {
        self.sample(p, n, u).filter(|s| s.l.dot(n) > 0.0)
    }

    /// One unshadowed sample for `u` in [0, 1)².
    #[inline]
    fn sample(&self, p: Vec3, n: Vec3, u: Vec2) -> Option<LightSample> {
        match &self.emitter {
            &Emitter::Point {
                position,
                intensity,
                radius,
                cone,
            } => {
                let d = position - p;
                let d2 = d.length_squared();
                if d2 <= 0.0 {
                    return None;
                }
                let mask = match cone {
                    Some(c) => c.mask(-d / d2.sqrt()),
                    None => 1.0,
                };
                if mask <= 0.0 {
                    return None;
                }
                if radius > 0.0 {
                    // Radiance of a sphere whose radiant intensity is `intensity`.
                    let radiance = intensity * (mask / (PI * radius * radius));
                    sample_sphere(position, radius, radiance, p, u)
                } else {
                    let distance = d2.sqrt();
                    Some(LightSample {
                        l: d / distance,
                        e: intensity * (mask / d2),
                        distance,
                    })
                }
            }
            &Emitter::Distant {
                to_light,
                irradiance,
            } => Some(LightSample {
                l: to_light,
                e: irradiance,
                distance: f32::INFINITY,
            }),
            Emitter::Planar(planar) => planar.sample(p, u),
            Emitter::Dome(dome) => dome.sample(n, u).map(|(l, e)| LightSample {
                l,
                e,
                distance: f32::INFINITY,
            }),
        }
    }
}

/// A rectangle (`disk` false) or disk of half extents `hx`, `hy` in the XY plane of
/// `light_to_world`, emitting `power` towards its −Z, in camera space.
fn planar(
    world_to_camera: &Mat4,
    light_to_world: Mat4,
    hx: f32,
    hy: f32,
    disk: bool,
    power: Vec3,
) -> Emitter {
    let m = *world_to_camera * light_to_world;
    let x = m.transform_vector3(Vec3::X * hx);
    let y = m.transform_vector3(Vec3::Y * hy);
    // The emitting side: −Z of the light, as the light's own axes turn it (mirroring included).
    let normal =
        -x.cross(y).normalize_or_zero() * m.transform_vector3(Vec3::Z).dot(x.cross(y)).signum();
    Emitter::Planar(Planar::new(
        m.transform_point3(Vec3::ZERO),
        x,
        y,
        normal,
        disk,
        power,
    ))
}

/// The shadow ray of sample `s` at `p` (unit normal `n`, on the light's side) as `occ` places
/// it: origin, direction and length. Off the surface along the normal, then as far again
/// towards the light: a point on a concave edge (where two walls meet) lies on the other
/// surface's plane too, which the normal's offset alone keeps it on, so its ray would hit that
/// surface at once and shadow a band as wide as a micropolygon. It stops short of the light's
/// own surface.
#[inline]
fn shadow_ray(occ: &dyn Visibility, p: Vec3, n: Vec3, s: &LightSample) -> (Vec3, Vec3, f32) {
    let off = occ.shadow_origin(p, n);
    let origin = off + s.l * (off - p).length();
    let t_max = (s.distance - (origin - p).length()) * (1.0 - 1e-4);
    (origin, s.l, t_max)
}

/// One sample of a light at a shading point: the direction towards it, the irradiance it
/// delivers unshadowed, and the fraction of that which gets through ([`Vec3::ONE`] without
/// shadows).
#[derive(Debug, Clone, Copy)]
struct Shadowed {
    l: Vec3,
    e: Vec3,
    through: Vec3,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(l: desc::Light) -> Light {
        Light::new(&l, &Mat4::IDENTITY).expect("light")
    }

    /// Mean of the irradiance times cosine over the samples: what a white surface receives.
    fn received(l: &Light, p: Vec3, n: Vec3) -> f32 {
        l.illuminate(p, n).map(|(dir, e)| e.x * dir.dot(n)).sum()
    }

    /// Shadows every ray that starts at negative x; lets half of those through that start at x
    /// in [0, 1) heading towards −x, and all the others.
    #[derive(Debug)]
    struct HalfSpace;

    impl Visibility for HalfSpace {
        fn shadow_origin(&self, p: Vec3, n: Vec3) -> Vec3 {
            p + n * 1e-3
        }

        fn transmission(&self, origin: Vec3, dir: Vec3, _t_max: f32) -> Vec3 {
            match origin.x {
                x if x < 0.0 => Vec3::ZERO,
                x if x < 1.0 && dir.x < 0.0 => Vec3::splat(0.5),
                _ => Vec3::ONE,
            }
        }
    }

    /// The light at one point taken ray by ray, as the renderer first did: the specification
    /// the grid path is checked against.
    fn one_point(l: &Light, p: Vec3, n: Vec3) -> Vec<(Vec3, Vec3)> {
        let (count, refine) = l.sample_count();
        let scramble = l.scramble(p);
        let shadowed = |k: u32| {
            l.sample_above(p, n, scramble.at(k)).map(|s| {
                let through = l.visibility.as_ref().map_or(Vec3::ONE, |occ| {
                    let (origin, dir, t_max) = shadow_ray(occ.as_ref(), p, n, &s);
                    occ.transmission(origin, dir, t_max)
                });
                (s.l, s.e * through, through)
            })
        };
        let mut taken: Vec<_> = (0..count).map(shadowed).collect();
        let seen = |s: &Option<(Vec3, Vec3, Vec3)>| s.map_or(Vec3::ZERO, |(_, _, t)| t);
        if refine && taken.iter().any(|s| seen(s) != seen(&taken[0])) {
            taken.extend((count..count * PENUMBRA_REFINEMENT).map(shadowed));
        }
        let weight = 1.0 / taken.len() as f32;
        taken
            .into_iter()
            .flatten()
            .filter(|(_, e, _)| e.max_element() > 0.0)
            .map(|(l, e, _)| (l, e * weight))
            .collect()
    }

    #[test]
    fn a_grid_is_lit_as_its_points_are_one_by_one() {
        let visibility: Arc<dyn Visibility> = Arc::new(HalfSpace);
        let above = Vec3::new(0.5, 3.0, 0.2);
        let spot = desc::Light::Spot {
            position: above,
            direction: -Vec3::Y,
            power_w: 300.0,
            outer_deg: 40.0,
            blend: 0.2,
            color: Vec3::new(1.0, 0.8, 0.6),
            radius: 0.0,
            shadows: true,
        };
        let sphere = desc::Light::Point {
            position: above,
            power_w: 300.0,
            color: Vec3::ONE,
            radius: 0.4,
            shadows: true,
        };
        let rect = desc::Light::Rect {
            transform: Mat4::from_translation(above)
                * Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2),
            width: 1.0,
            height: 0.5,
            power_w: 300.0,
            color: Vec3::ONE,
            shadows: true,
        };
        // Points across the shadow's edges and the cone's, some facing away from the light.
        let p: Vec<Vec3> = (0..40)
            .map(|k| {
                Vec3::new(
                    -2.0 + 0.1 * k as f32,
                    0.01 * k as f32,
                    0.05 * (k % 7) as f32,
                )
            })
            .collect();
        let n: Vec<Vec3> = (0..40)
            .map(|k| {
                if k % 5 == 4 {
                    -Vec3::Y
                } else {
                    Vec3::new(0.1, 1.0, 0.0).normalize()
                }
            })
            .collect();
        // At 1024 light samples a pass holds a few points (`SAMPLES_PER_PASS`): the grid is
        // lit in several runs, and must be lit just the same.
        assert!(SAMPLES_PER_PASS / (1024 * PENUMBRA_REFINEMENT as usize) < p.len() / 4);
        for (name, desc, light_samples, samples) in [
            ("spot", spot, 8, 1),
            ("sphere", sphere.clone(), 8, 8),
            ("rect", rect, 8, 8),
            ("sphere lit in runs", sphere, 1024, 1024),
        ] {
            let light = light(desc)
                .with_samples(light_samples)
                .with_visibility(&visibility);
            let mut grid = Vec::new();
            light.illuminate_grid(&p, &n, |i, l, e| grid.push((i, l, e)));
            let mut want = Vec::new();
            for (i, (&p, &n)) in p.iter().zip(&n).enumerate() {
                want.extend(one_point(&light, p, n).into_iter().map(|(l, e)| (i, l, e)));
            }
            assert_eq!(grid, want, "{name}");
            // The set is not trivial: points lit and points shadowed or facing away (skipped);
            // with extent, points in the penumbra taking four times the samples.
            let at = |i: usize| grid.iter().filter(|s| s.0 == i).count();
            assert!(grid.iter().all(|s| s.2.max_element() > 0.0), "{name}");
            assert!(
                (0..20).all(|i| at(i) == 0),
                "{name}: shadowed points are unlit"
            );
            assert!((20..40).any(|i| at(i) > 0), "{name}");
            assert!((20..40).any(|i| at(i) == 0), "{name}: facing away");
            let most = (0..40).map(at).max().unwrap();
            assert_eq!(most, samples * if samples > 1 { 4 } else { 1 }, "{name}");
        }
    }

    #[test]
    fn point_light_follows_the_inverse_square_law_in_watts() {
        let l = light(desc::Light::Point {
            position: Vec3::new(0.0, 2.0, 0.0),
            power_w: 4.0 * PI * 8.0,
            color: Vec3::ONE,
            radius: 0.0,
            shadows: true,
        });
        let got: Vec<_> = l.illuminate(Vec3::ZERO, Vec3::Y).collect();
        assert_eq!(got.len(), 1);
        let (dir, e) = got[0];
        assert!((dir - Vec3::Y).length() < 1e-6);
        // I = P / 4π = 8 W/sr; at 2 m: 2 W/m².
        assert!((e - Vec3::splat(2.0)).length() < 1e-5);
        // Below the horizon: nothing.
        assert_eq!(l.illuminate(Vec3::ZERO, -Vec3::Y).count(), 0);
    }

    #[test]
    fn a_small_sphere_light_is_as_bright_as_the_point_light() {
        let point = |radius| {
            light(desc::Light::Point {
                position: Vec3::new(0.3, 3.0, 0.0),
                power_w: 100.0,
                color: Vec3::ONE,
                radius,
                shadows: true,
            })
        };
        let p = received(&point(0.0), Vec3::ZERO, Vec3::Y);
        let s = received(&point(0.05), Vec3::ZERO, Vec3::Y);
        assert!((s / p - 1.0).abs() < 2e-3, "{s} vs {p}");
    }

    /// A unit-intensity spot at the origin pointing down −Y, its irradiance at unit distance
    /// `deg` off its axis (`None`: no light).
    fn spot_at(outer_deg: f32, blend: f32, deg: f32) -> Option<f32> {
        let l = light(desc::Light::Spot {
            position: Vec3::ZERO,
            direction: -Vec3::Y,
            power_w: 4.0 * PI,
            outer_deg,
            blend,
            color: Vec3::ONE,
            radius: 0.0,
            shadows: true,
        });
        let r = deg.to_radians();
        let p = Vec3::new(r.sin(), -r.cos(), 0.0);
        l.illuminate(p, -p).next().map(|(_, e)| e.x)
    }

    #[test]
    fn spot_falloff_is_cycles_smoothstep_on_the_cosine() {
        let (outer, blend) = (30.0f32, 0.4f32);
        let cos_outer = outer.to_radians().cos();
        // Cycles: smoothstep(0, spot_smooth, cos θ − cos outer), spot_smooth = blend (1 − cos outer).
        let expected = |deg: f32| {
            let x = ((deg.to_radians().cos() - cos_outer) / (blend * (1.0 - cos_outer)))
                .clamp(0.0, 1.0);
            x * x * (3.0 - 2.0 * x)
        };
        for tenth in 0..=300 {
            let deg = tenth as f32 / 10.0;
            let got = spot_at(outer, blend, deg).unwrap_or(0.0);
            assert!(
                (got - expected(deg)).abs() < 1e-4,
                "{deg}°: {got} vs {}",
                expected(deg)
            );
        }
        // Full strength ends where the cosine has risen by the blend: at about 23.1° here,
        // outside the 18° an angle-linear reading of the blend (outer · (1 − blend)) gives.
        let full = (cos_outer + blend * (1.0 - cos_outer)).acos().to_degrees();
        assert!((full - 23.13).abs() < 0.05, "{full}");
        assert!((spot_at(outer, blend, 20.0).unwrap() - 1.0).abs() < 1e-5);
        assert!(spot_at(outer, blend, full + 0.2).unwrap() < 1.0 - 1e-4);
        assert!(spot_at(outer, blend, 30.5).is_none());
    }

    #[test]
    fn a_spot_without_blend_is_a_hard_cone() {
        assert!((spot_at(25.0, 0.0, 24.9).unwrap() - 1.0).abs() < 1e-5);
        assert!(spot_at(25.0, 0.0, 25.1).is_none());
        // Blend 1 softens the whole cone: half strength where the cosine is half-way.
        let half = ((1.0 + 25f32.to_radians().cos()) / 2.0).acos().to_degrees();
        assert!((spot_at(25.0, 1.0, half).unwrap() - 0.5).abs() < 1e-4);
    }

    #[test]
    fn rect_light_emits_from_its_minus_z_side_only() {
        // A 1 × 1 m rect 2 m above the origin, its −Z turned to face down (−Y).
        let transform = Mat4::from_translation(Vec3::new(0.0, 2.0, 0.0))
            * Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2);
        let l = light(desc::Light::Rect {
            transform,
            width: 1.0,
            height: 1.0,
            power_w: 100.0,
            color: Vec3::ONE,
            shadows: true,
        })
        .with_samples(64);
        let below = received(&l, Vec3::ZERO, Vec3::Y);
        // L = P / πA; E = π L F = P F with the square's form factor (four quarters of
        // a = b = 0.25, see area_lights' tests): 7.348 W/m².
        let a: f32 = 0.25;
        let s = (1.0 + a * a).sqrt();
        let exact = 100.0 * 4.0 * (a / s) * (a / s).atan() / PI;
        assert!((below / exact - 1.0).abs() < 0.01, "{below} vs {exact}");
        // Cycles (Blender 5.0, 64 samples in each of 16 × 16 pixels) renders a white diffuse floor
        // there at radiance
        // 2.3373, E = π · 2.3373 = 7.343 W/m².
        assert!((below / (PI * 2.3373) - 1.0).abs() < 0.01, "{below}");
        assert_eq!(received(&l, Vec3::new(0.0, 4.0, 0.0), -Vec3::Y), 0.0);
    }
}
