//! The built-in materials (constant, matte, plastic, glTF metallic-roughness) as one
//! [`SurfaceShader`], with their texture maps and vertex colours.
//!
//! Units: lights deliver irradiance E (W/m²) and a BRDF f turns it into radiance
//! L = f · E · cos θ, so a white Lambertian surface facing a 1 W/m² distant light has radiance
//! 1/π, as in Cycles. Double-sided surfaces turn the normal towards the viewer; single-sided
//! ones cull the micropolygons that face away.
//!
//! Per vertex, before the lights: base colour = factor × base colour texture × vertex colour;
//! opacity = material opacity × the base colour texture's alpha × the vertex colour's alpha ×
//! the opacity texture (glTF's alpha = factor × texture × vertex; OPAQUE sets it to 1);
//! metallic and roughness = factors × the metallic-roughness texture's B and G (or separate
//! maps); emission = emissive factor × emissive texture; specular colour (plastic) × its map.
//! A normal map is applied in the tangent frame built from the grid itself — dP/ds and dP/dt
//! solved from dP/du, dP/dv and the differences of s, t across the grid — with +Y of the map
//! pointing towards decreasing t (up the image, as glTF says), so no tangent attribute is
//! needed. Occlusion maps are not applied: in glTF they darken indirect light only, and these
//! lights are direct (Blender's glTF importer leaves them unconnected too).

use std::f32::consts::PI;

use glam::{Vec2, Vec3, Vec4};
use reyes_scene::{AlphaMode, Channel, Material, MaterialModel, MaterialTextures};

use super::ggx_energy::MultipleScattering;
use super::surface::{CoverageHint, ShadingContext, Side, SurfaceOutput, SurfaceShader};
use crate::grid::Grid;
use crate::texture::{footprints, Footprints, SlotKind, Texture, TextureCache};

/// The texture maps of a material, bound to their images.
#[derive(Debug, Clone, Default)]
struct Maps {
    base_color: Option<Texture>,
    /// glTF's packed map (G roughness, B metallic), read once for both.
    metallic_roughness: Option<Texture>,
    metallic: Option<Texture>,
    roughness: Option<Texture>,
    normal: Option<Texture>,
    normal_scale: f32,
    emissive: Option<Texture>,
    opacity: Option<Texture>,
    specular: Option<Texture>,
}

impl Maps {
    fn bind(t: &MaterialTextures, cache: &mut TextureCache, material: &str) -> Maps {
        let color = SlotKind {
            color: true,
            channel: None,
        };
        let data = |channel| SlotKind {
            color: false,
            channel: Some(channel),
        };
        let mut bind = |r: &Option<_>, kind| r.as_ref().and_then(|r| cache.bind(r, kind, material));
        // The packed map serves whichever of the two has no map of its own.
        let packed = if t.metallic.is_none() || t.roughness.is_none() {
            &t.metallic_roughness
        } else {
            &None
        };
        Maps {
            base_color: bind(&t.base_color, color),
            metallic_roughness: bind(packed, data(Channel::G)),
            metallic: bind(&t.metallic, data(Channel::B)),
            roughness: bind(&t.roughness, data(Channel::G)),
            normal: bind(&t.normal, data(Channel::R)),
            normal_scale: t.normal_scale,
            emissive: bind(&t.emissive, color),
            opacity: bind(
                &t.opacity,
                SlotKind {
                    color: false,
                    channel: None,
                },
            ),
            specular: bind(&t.specular, color),
        }
    }
}

/// The built-in materials on the [`SurfaceShader`] interface: a scene description's material
/// with its textures bound.
#[derive(Debug, Clone)]
pub struct StandardSurface {
    model: MaterialModel,
    opacity: Vec3,
    alpha_mode: AlphaMode,
    alpha_cutoff: f32,
    double_sided: bool,
    maps: Maps,
}

impl StandardSurface {
    /// The shader of `material`, its textures loaded through `cache` (an image that cannot be
    /// read leaves its slot to the factor, with a warning in the cache).
    pub fn new(material: &Material, cache: &mut TextureCache) -> StandardSurface {
        StandardSurface {
            model: material.model,
            opacity: material.opacity,
            alpha_mode: material.alpha_mode,
            alpha_cutoff: material.alpha_cutoff,
            double_sided: material.double_sided,
            maps: Maps::bind(&material.textures, cache, &material.name),
        }
    }

    /// A material without textures, opaque and double-sided.
    pub fn untextured(model: MaterialModel) -> StandardSurface {
        StandardSurface::new(&Material::new("", model), &mut TextureCache::default())
    }
}

/// Texture coordinate sets of a grid with footprints, computed when first asked for.
struct Coordinates<'g> {
    grid: &'g Grid,
    raster: &'g [Vec3],
    sets: [Option<Footprints>; 2],
}

impl<'g> Coordinates<'g> {
    fn new(grid: &'g Grid, raster: &'g [Vec3]) -> Self {
        Coordinates {
            grid,
            raster,
            sets: [None, None],
        }
    }

    /// Set `uv_set` (set 0 when the grid lacks it).
    fn set(&mut self, uv_set: u32) -> &Footprints {
        let g = self.grid;
        let k = usize::from(uv_set == 1 && !g.st1.is_empty());
        self.sets[k].get_or_insert_with(|| {
            let st = if k == 1 {
                g.st1.clone()
            } else {
                g.s.iter()
                    .zip(&g.t)
                    .map(|(&s, &t)| Vec2::new(s, t))
                    .collect()
            };
            footprints(st, g.nu, g.nv, self.raster)
        })
    }

    /// The texture's RGBA at every vertex (one grid-wide lookup).
    fn lookup(&mut self, tex: &Texture) -> Vec<Vec4> {
        tex.lookup_grid(self.set(tex.uv_set))
    }

    /// The texture's scalar channel at every vertex (one grid-wide lookup).
    fn scalars(&mut self, tex: &Texture) -> Vec<f32> {
        tex.scalar_grid(self.set(tex.uv_set))
    }
}

impl SurfaceShader for StandardSurface {
    fn shade(&self, grid: &Grid, ctx: &ShadingContext, out: &mut SurfaceOutput) {
        let count = grid.len();
        let mut uv = Coordinates::new(grid, ctx.raster);
        let maps = &self.maps;
        let view: Vec<Vec3> = grid.p.iter().map(|&p| ctx.to_eye(p)).collect();

        // Base colour: factor × texture × vertex colour; their alphas are opacity.
        let factor = match self.model {
            MaterialModel::Constant { color }
            | MaterialModel::Matte { color }
            | MaterialModel::Plastic { color, .. } => color,
            MaterialModel::MetallicRoughness { base_color, .. } => base_color,
        };
        let mut base = vec![factor; count];
        let mut opacity = vec![self.opacity; count];
        if let Some(t) = &maps.base_color {
            let texels = uv.lookup(t);
            for ((c, o), x) in base.iter_mut().zip(&mut opacity).zip(texels) {
                *c *= x.truncate();
                *o *= x.w;
            }
        }
        if grid.color.len() == count {
            for ((c, o), v) in base.iter_mut().zip(&mut opacity).zip(&grid.color) {
                *c *= v.truncate();
                *o *= v.w;
            }
        }
        if let Some(t) = &maps.opacity {
            for (o, x) in opacity.iter_mut().zip(uv.scalars(t)) {
                *o *= x;
            }
        }
        out.cull_back_faces = !self.double_sided;
        match self.alpha_mode {
            AlphaMode::Opaque => opacity.fill(Vec3::ONE),
            AlphaMode::Mask => out.cutoff = Some(self.alpha_cutoff),
            AlphaMode::Blend => {}
        }
        out.opacity = opacity;

        if let MaterialModel::Constant { .. } = self.model {
            out.color = base;
            return;
        }
        let normals = self.shading_normals(grid, &mut uv, &view, ctx);
        let mut ci = vec![Vec3::ZERO; count];
        match self.model {
            MaterialModel::Constant { .. } => unreachable!("handled above"),
            MaterialModel::Matte { .. } => {
                for light in ctx.lights {
                    light.illuminate_grid(&grid.p, &normals, |i, l, e| {
                        ci[i] += base[i] * (e * (normals[i].dot(l).max(0.0) / PI));
                    });
                }
            }
            MaterialModel::Plastic {
                specular_color,
                kd,
                ks,
                roughness,
                ..
            } => {
                let specular = match &maps.specular {
                    Some(t) => uv
                        .lookup(t)
                        .into_iter()
                        .map(|x| specular_color * x.truncate())
                        .collect(),
                    None => vec![specular_color; count],
                };
                let exponent = 8.0 / roughness.max(1e-3);
                let norm = (exponent + 8.0) / (8.0 * PI);
                for light in ctx.lights {
                    light.illuminate_grid(&grid.p, &normals, |i, l, e| {
                        let n = normals[i];
                        let cos = n.dot(l);
                        if cos <= 0.0 {
                            return;
                        }
                        let h = (l + view[i]).normalize_or_zero();
                        let spec = norm * n.dot(h).max(0.0).powf(exponent);
                        ci[i] += (base[i] * (kd / PI) + specular[i] * (ks * spec)) * (e * cos);
                    });
                }
            }
            MaterialModel::MetallicRoughness {
                metallic,
                roughness,
                emissive,
                ..
            } => {
                let scalar = |uv: &mut Coordinates, t: &Option<Texture>, f: f32| match t {
                    Some(t) => uv.scalars(t).into_iter().map(|x| f * x).collect(),
                    None => vec![f; count],
                };
                let mut metal = scalar(&mut uv, &maps.metallic, metallic);
                let mut rough = scalar(&mut uv, &maps.roughness, roughness);
                if let Some(t) = &maps.metallic_roughness {
                    let texels = uv.lookup(t);
                    for i in 0..count {
                        if maps.metallic.is_none() {
                            metal[i] = metallic * texels[i].z;
                        }
                        if maps.roughness.is_none() {
                            rough[i] = roughness * texels[i].y;
                        }
                    }
                }
                match &maps.emissive {
                    Some(t) => {
                        for (c, x) in ci.iter_mut().zip(uv.lookup(t)) {
                            *c = emissive * x.truncate();
                        }
                    }
                    None => ci.fill(emissive),
                }
                let brdfs: Vec<MetallicRoughness> = (0..count)
                    .map(|i| MetallicRoughness::new(base[i], metal[i], rough[i]))
                    .collect();
                for light in ctx.lights {
                    light.illuminate_grid(&grid.p, &normals, |i, l, e| {
                        let cos = normals[i].dot(l);
                        if cos > 0.0 {
                            ci[i] += brdfs[i].eval(normals[i], view[i], l) * (e * cos);
                        }
                    });
                }
            }
        }
        out.color = ci;
    }

    fn coverage_hint(&self) -> CoverageHint {
        CoverageHint {
            single_sided: !self.double_sided,
            // Opaque mode forces opacity to 1 whatever the factor and textures say.
            opaque: self.alpha_mode == AlphaMode::Opaque,
        }
    }

    /// Opacity where shadow rays hit, as `shade` makes it at a vertex (the factor times the
    /// base colour texture's alpha times the vertex alpha times the opacity texture, or the
    /// alpha test's cut-out), read at the finest level at `st`; `None` for an opaque material
    /// and for one whose opacity is a constant there (no texture, no alpha test, alpha 1).
    /// Maps on the second st set are read at the first set's coordinates, the only ones
    /// shadow triangles carry.
    fn shadow_opacity(&self, st: Vec2, alpha: f32) -> Option<Vec3> {
        let maps = &self.maps;
        let mask = self.alpha_mode == AlphaMode::Mask;
        let textured = maps.base_color.is_some() || maps.opacity.is_some();
        if self.alpha_mode == AlphaMode::Opaque || !(textured || mask || alpha < 1.0) {
            return None;
        }
        let mut opacity = self.opacity * alpha;
        if let Some(t) = &maps.base_color {
            opacity *= t.lookup(st, Vec2::ZERO, Vec2::ZERO).w;
        }
        if let Some(t) = &maps.opacity {
            opacity *= t.scalar(st, Vec2::ZERO, Vec2::ZERO);
        }
        if mask {
            let mean = (opacity.x + opacity.y + opacity.z) / 3.0;
            opacity = Vec3::splat(if mean >= self.alpha_cutoff { 1.0 } else { 0.0 });
        }
        Some(opacity)
    }
}

impl StandardSurface {
    /// Shading normals, normal-mapped when the material has a normal map, turned to the side
    /// `ctx.side` names (a single-sided surface's always to its outside).
    fn shading_normals(
        &self,
        grid: &Grid,
        uv: &mut Coordinates,
        view: &[Vec3],
        ctx: &ShadingContext,
    ) -> Vec<Vec3> {
        // The shading normal is first put on the geometric normal's side (user normals need
        // not follow the winding).
        let mut n: Vec<Vec3> = grid
            .n
            .iter()
            .zip(&grid.ng)
            .map(|(&n, &ng)| if n.dot(ng) < 0.0 { -n } else { n })
            .collect();
        let derivatives = grid.dpdu.len() == n.len() && grid.dpdv.len() == n.len();
        if let (Some(t), true) = (&self.maps.normal, derivatives) {
            let texels = uv.lookup(t);
            let fp = uv.set(t.uv_set);
            let scale = self.maps.normal_scale;
            for (i, n) in n.iter_mut().enumerate() {
                let (a, b) = (fp.du[i], fp.dv[i]);
                // One grid step moves P by dPdu·du and st by a (along u), dPdv·dv and b (v).
                let (pu, pv) = (grid.dpdu[i] * grid.du, grid.dpdv[i] * grid.dv);
                let det = a.x * b.y - b.x * a.y;
                if det.abs() <= 1e-20 || !det.is_finite() {
                    continue;
                }
                let dpds = (pu * b.y - pv * a.y) / det;
                let dpdt = (pv * a.x - pu * b.x) / det;
                let normal = *n;
                let tangent = (dpds - normal * normal.dot(dpds)).normalize_or_zero();
                let mut bitangent = normal.cross(tangent);
                if bitangent.dot(-dpdt) < 0.0 {
                    bitangent = -bitangent;
                }
                let m = texels[i].truncate() * 2.0 - Vec3::ONE;
                let mapped = tangent * (m.x * scale) + bitangent * (m.y * scale) + normal * m.z;
                if let Some(mapped) = mapped.try_normalize() {
                    *n = mapped;
                }
            }
        }
        // A single-sided surface is seen only from its front, so its normals stay on the
        // geometric normal's side: a vertex of it facing away from the eye at the shading key
        // belongs to a culled back face, to the silhouette of a front face, or to a limb that
        // faces the eye at another time of the shutter, each lit from outside. A double-sided
        // one is turned as `ctx.side` says.
        let side = if self.double_sided {
            ctx.side
        } else {
            Side::Outside
        };
        for ((n, &ng), &v) in n.iter_mut().zip(&grid.ng).zip(view) {
            // Face-forward by the geometric normal: a smooth or normal-mapped normal near a
            // silhouette may face away from the eye on a surface that faces it, and turning it
            // would light (and shadow) the surface from inside.
            let turn = match side {
                Side::Facing => ng.dot(v) < 0.0 || (ng == Vec3::ZERO && n.dot(v) < 0.0),
                Side::Outside => false,
                Side::Inside => true,
            };
            if turn {
                *n = -*n;
            }
        }
        n
    }
}

/// glTF 2.0's metallic-roughness BRDF (specification, appendix B): GGX distribution, separable
/// Smith visibility, Schlick Fresnel, Lambert diffuse mixed by metallic; plus the energy the
/// single-scattering lobe loses to bounces between microfacets, given back as Cycles'
/// multiscatter GGX keeps it (see [`super::ggx_energy`]: without it a rough metal is about a
/// third as bright as Blender renders it).
struct MetallicRoughness {
    f0: Vec3,
    diffuse: Vec3,
    alpha2: f32,
    multiple: MultipleScattering,
}

impl MetallicRoughness {
    fn new(base_color: Vec3, metallic: f32, roughness: f32) -> Self {
        let alpha = (roughness * roughness).clamp(1e-3, 1.0);
        let f0 = Vec3::splat(0.04).lerp(base_color, metallic);
        MetallicRoughness {
            f0,
            diffuse: base_color * (1.0 - metallic),
            alpha2: alpha * alpha,
            multiple: MultipleScattering::new(alpha, f0),
        }
    }

    /// BRDF value for normal `n`, view `v` and light `l` (all unit, towards the surface's
    /// outside). Cycles scales the specular lobe by the energy compensation seen from the
    /// view alone, so the sum is not reciprocal; its two lobes are.
    #[inline]
    fn eval(&self, n: Vec3, v: Vec3, l: Vec3) -> Vec3 {
        let (diffuse, specular) = self.lobes(n, v, l);
        diffuse + specular * self.multiple.energy_scale(n.dot(v).abs().min(1.0))
    }

    /// The diffuse and the single-scattering specular lobe's values (see [`Self::eval`]).
    #[inline]
    fn lobes(&self, n: Vec3, v: Vec3, l: Vec3) -> (Vec3, Vec3) {
        let h = (l + v).normalize_or_zero();
        let nl = n.dot(l).max(0.0);
        let nv = n.dot(v).abs().max(1e-4);
        let nh = n.dot(h).max(0.0);
        let vh = v.dot(h).abs();
        let a2 = self.alpha2;
        let fresnel = self.f0 + (Vec3::ONE - self.f0) * (1.0 - vh).powi(5);
        let denom = nh * nh * (a2 - 1.0) + 1.0;
        let d = a2 / (PI * denom * denom);
        let vis = 1.0
            / ((nl + (a2 + (1.0 - a2) * nl * nl).sqrt())
                * (nv + (a2 + (1.0 - a2) * nv * nv).sqrt()));
        (
            (Vec3::ONE - fresnel) * self.diffuse / PI,
            fresnel * (d * vis),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::{shade_grid, Light};
    use reyes_scene as desc;

    fn shade(g: &Grid, model: MaterialModel, lights: &[Light]) -> Vec<Vec3> {
        let ctx = ShadingContext {
            lights,
            orthographic: false,
            raster: &[],
            side: Side::Facing,
        };
        shade_grid(g, &StandardSurface::untextured(model), &ctx).color
    }

    fn one_vertex_grid(n: Vec3) -> Grid {
        Grid {
            nu: 0,
            nv: 0,
            p: vec![Vec3::new(0.0, 0.0, 5.0)],
            n: vec![n],
            ng: vec![n],
            ..Grid::default()
        }
    }

    fn sun_from_eye() -> Light {
        Light::new(
            &desc::Light::Distant {
                direction: Vec3::Z,
                irradiance: 2.0,
                color: Vec3::ONE,
                shadows: true,
            },
            &glam::Mat4::IDENTITY,
        )
        .expect("a distant light")
    }

    #[test]
    fn white_matte_facing_the_light_is_e_over_pi() {
        let g = one_vertex_grid(-Vec3::Z);
        let ci = shade(
            &g,
            MaterialModel::Matte { color: Vec3::ONE },
            &[sun_from_eye()],
        );
        assert!((ci[0] - Vec3::splat(2.0 / PI)).length() < 1e-5, "{}", ci[0]);
        // Two-sided: the back face is shaded the same.
        let back = one_vertex_grid(Vec3::Z);
        let cb = shade(
            &back,
            MaterialModel::Matte { color: Vec3::ONE },
            &[sun_from_eye()],
        );
        assert_eq!(ci[0], cb[0]);
    }

    #[test]
    fn metallic_roughness_conserves_energy_and_its_lobes_are_reciprocal() {
        let n = Vec3::Z;
        for (metallic, roughness) in [(0.0, 0.5), (1.0, 0.3), (0.0, 1.0), (1.0, 1.0)] {
            let brdf = MetallicRoughness::new(Vec3::ONE, metallic, roughness);
            // Directional albedo by quadrature over the hemisphere, for a few view angles.
            for theta_v in [0.1f32, 0.8, 1.2] {
                let v = Vec3::new(theta_v.sin(), 0.0, theta_v.cos());
                let (nt, np) = (256, 128);
                let mut albedo = Vec3::ZERO;
                for it in 0..nt {
                    let th = (it as f32 + 0.5) / nt as f32 * PI / 2.0;
                    for ip in 0..np {
                        let ph = (ip as f32 + 0.5) / np as f32 * 2.0 * PI;
                        let l = Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
                        let w =
                            th.sin() * th.cos() * (PI / 2.0 / nt as f32) * (2.0 * PI / np as f32);
                        albedo += brdf.eval(n, v, l) * w;
                    }
                }
                // The glTF model's (1 − F) diffuse weighting lets a white dielectric reflect a
                // few per cent more than it receives; a wrong π or a doubled lobe is far more.
                assert!(
                    albedo.max_element() <= 1.05,
                    "albedo {albedo} > 1 at {metallic} {roughness}"
                );
                // Metals keep the energy single scattering loses (a third at roughness 1).
                let least = if metallic == 1.0 { 0.95 } else { 0.3 };
                assert!(
                    albedo.min_element() > least,
                    "albedo {albedo} implausibly low at {metallic} {roughness}"
                );
                let l = Vec3::new(-0.3, 0.4, 0.866).normalize();
                let sum = |(d, s): (Vec3, Vec3)| d + s;
                let a = sum(brdf.lobes(n, v, l));
                let b = sum(brdf.lobes(n, l, v));
                assert!(
                    (a - b).length() < 1e-4 * a.length().max(1.0),
                    "not reciprocal"
                );
            }
        }
    }
}
