//! Surface shading: the scattering models, evaluated per grid vertex.
//!
//! Units: lights deliver irradiance E (W/m²) and a BRDF f turns it into radiance
//! L = f · E · cos θ, so a white Lambertian surface facing a 1 W/m² distant light has radiance
//! 1/π, as in Cycles. Surfaces are two-sided: the normal is turned towards the viewer.

use std::f32::consts::PI;

use glam::Vec3;
use reyes_importers::scene::MaterialModel;

use super::Light;
use crate::dicing::Grid;

/// A material ready for shading (the scene description's model as it is).
pub type Material = MaterialModel;

/// Outgoing radiance towards the eye at every vertex of `grid`, shaded with `material` under
/// `lights`. `orthographic` says the eye looks along +z rather than from the origin.
pub fn shade_grid(
    grid: &Grid,
    material: &Material,
    lights: &[Light],
    orthographic: bool,
) -> Vec<Vec3> {
    let count = grid.p.len();
    // View vectors (towards the eye) and face-forwarded normals.
    let v: Vec<Vec3> = grid
        .p
        .iter()
        .map(|&p| {
            if orthographic {
                -Vec3::Z
            } else {
                (-p).normalize_or_zero()
            }
        })
        .collect();
    // The side seen is told by the geometric normal: a smooth normal near a silhouette may
    // face away from the eye on a surface that faces it, and turning it would light (and
    // shadow) the surface from inside. The shading normal is first put on the geometric
    // normal's side (user normals need not follow the winding).
    let n: Vec<Vec3> = grid
        .n
        .iter()
        .zip(&grid.ng)
        .zip(&v)
        .map(|((&n, &ng), &v)| {
            let n = if n.dot(ng) < 0.0 { -n } else { n };
            if ng.dot(v) < 0.0 {
                -n
            } else {
                n
            }
        })
        .collect();
    let mut ci = vec![Vec3::ZERO; count];
    match *material {
        MaterialModel::Constant { color } => ci.fill(color),
        MaterialModel::Matte { color } => {
            for light in lights {
                for i in 0..count {
                    for (l, e) in light.illuminate(grid.p[i], n[i]) {
                        ci[i] += color * (e * (n[i].dot(l).max(0.0) / PI));
                    }
                }
            }
        }
        MaterialModel::Plastic {
            color,
            specular_color,
            kd,
            ks,
            roughness,
        } => {
            let exponent = 8.0 / roughness.max(1e-3);
            let norm = (exponent + 8.0) / (8.0 * PI);
            for light in lights {
                for i in 0..count {
                    for (l, e) in light.illuminate(grid.p[i], n[i]) {
                        let cos = n[i].dot(l);
                        if cos <= 0.0 {
                            continue;
                        }
                        let h = (l + v[i]).normalize_or_zero();
                        let spec = norm * n[i].dot(h).max(0.0).powf(exponent);
                        ci[i] += (color * (kd / PI) + specular_color * (ks * spec)) * (e * cos);
                    }
                }
            }
        }
        MaterialModel::MetallicRoughness {
            base_color,
            metallic,
            roughness,
            emissive,
        } => {
            ci.fill(emissive);
            let brdf = MetallicRoughness::new(base_color, metallic, roughness);
            for light in lights {
                for i in 0..count {
                    for (l, e) in light.illuminate(grid.p[i], n[i]) {
                        let cos = n[i].dot(l);
                        if cos > 0.0 {
                            ci[i] += brdf.eval(n[i], v[i], l) * (e * cos);
                        }
                    }
                }
            }
        }
    }
    ci
}

/// glTF 2.0's metallic-roughness BRDF (specification, appendix B): GGX distribution, separable
/// Smith visibility, Schlick Fresnel, Lambert diffuse mixed by metallic.
struct MetallicRoughness {
    f0: Vec3,
    diffuse: Vec3,
    alpha2: f32,
}

impl MetallicRoughness {
    fn new(base_color: Vec3, metallic: f32, roughness: f32) -> Self {
        let alpha = (roughness * roughness).clamp(1e-3, 1.0);
        MetallicRoughness {
            f0: Vec3::splat(0.04).lerp(base_color, metallic),
            diffuse: base_color * (1.0 - metallic),
            alpha2: alpha * alpha,
        }
    }

    /// BRDF value for normal `n`, view `v` and light `l` (all unit, towards the surface's
    /// outside).
    #[inline]
    fn eval(&self, n: Vec3, v: Vec3, l: Vec3) -> Vec3 {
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
        (Vec3::ONE - fresnel) * self.diffuse / PI + fresnel * (d * vis)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use reyes_importers::scene as desc;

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
        let ci = shade_grid(
            &g,
            &MaterialModel::Matte { color: Vec3::ONE },
            &[sun_from_eye()],
            false,
        );
        assert!((ci[0] - Vec3::splat(2.0 / PI)).length() < 1e-5, "{}", ci[0]);
        // Two-sided: the back face is shaded the same.
        let back = one_vertex_grid(Vec3::Z);
        let cb = shade_grid(
            &back,
            &MaterialModel::Matte { color: Vec3::ONE },
            &[sun_from_eye()],
            false,
        );
        assert_eq!(ci[0], cb[0]);
    }

    #[test]
    fn metallic_roughness_conserves_energy_and_is_reciprocal() {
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
                assert!(
                    albedo.min_element() > 0.3,
                    "albedo {albedo} implausibly low"
                );
                let l = Vec3::new(-0.3, 0.4, 0.866).normalize();
                let a = brdf.eval(n, v, l);
                let b = brdf.eval(n, l, v);
                assert!(
                    (a - b).length() < 1e-4 * a.length().max(1.0),
                    "not reciprocal"
                );
            }
        }
    }
}
