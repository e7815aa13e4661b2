//! Lights in camera space, in the units of the scene description (Blender's).

use std::f32::consts::PI;

use glam::{Mat4, Vec3};
use reyes_importers::scene as desc;

/// A light moved to camera space, ready to illuminate points.
#[derive(Debug, Clone, Copy)]
pub enum Light {
    /// Radiant intensity `intensity` (W/sr per channel) from `position`.
    Point {
        /// Camera-space position.
        position: Vec3,
        /// Radiant intensity: power / 4π, times colour.
        intensity: Vec3,
    },
    /// A point light masked by a cone.
    Spot {
        /// Camera-space position.
        position: Vec3,
        /// Unit direction the cone points.
        axis: Vec3,
        /// Radiant intensity on the axis.
        intensity: Vec3,
        /// Cosine of the outer half-angle (zero light beyond).
        cos_outer: f32,
        /// Cosine of the inner half-angle (full light within).
        cos_inner: f32,
    },
    /// Parallel light.
    Distant {
        /// Unit direction towards the light.
        to_light: Vec3,
        /// Irradiance on a surface facing the light, times colour.
        irradiance: Vec3,
    },
}

impl Light {
    /// Moves a described light into camera space.
    pub fn new(light: &desc::Light, world_to_camera: &Mat4) -> Light {
        let point = |p: Vec3| world_to_camera.transform_point3(p);
        let dir = |d: Vec3| world_to_camera.transform_vector3(d).normalize_or_zero();
        match *light {
            desc::Light::Point {
                position,
                power_w,
                color,
            } => Light::Point {
                position: point(position),
                intensity: color * (power_w / (4.0 * PI)),
            },
            desc::Light::Spot {
                position,
                direction,
                power_w,
                outer_deg,
                inner_deg,
                color,
            } => Light::Spot {
                position: point(position),
                axis: dir(direction),
                intensity: color * (power_w / (4.0 * PI)),
                cos_outer: outer_deg.to_radians().cos(),
                cos_inner: inner_deg.min(outer_deg).to_radians().cos(),
            },
            desc::Light::Distant {
                direction,
                irradiance,
                color,
            } => Light::Distant {
                to_light: -dir(direction),
                irradiance: color * irradiance,
            },
        }
    }

    /// Unit direction from `p` towards the light and the irradiance it delivers at `p` on a
    /// surface facing it (no cosine term), or `None` where it delivers nothing.
    #[inline]
    pub fn illuminate(&self, p: Vec3) -> Option<(Vec3, Vec3)> {
        match *self {
            Light::Point {
                position,
                intensity,
            } => {
                let d = position - p;
                let d2 = d.length_squared();
                (d2 > 0.0).then(|| (d / d2.sqrt(), intensity / d2))
            }
            Light::Spot {
                position,
                axis,
                intensity,
                cos_outer,
                cos_inner,
            } => {
                let d = position - p;
                let d2 = d.length_squared();
                if d2 <= 0.0 {
                    return None;
                }
                let l = d / d2.sqrt();
                let cos = -l.dot(axis);
                if cos <= cos_outer {
                    return None;
                }
                let mask = if cos >= cos_inner {
                    1.0
                } else {
                    let x = (cos - cos_outer) / (cos_inner - cos_outer);
                    x * x * (3.0 - 2.0 * x)
                };
                Some((l, intensity * (mask / d2)))
            }
            Light::Distant {
                to_light,
                irradiance,
            } => Some((to_light, irradiance)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_light_follows_the_inverse_square_law_in_watts() {
        let l = Light::new(
            &desc::Light::Point {
                position: Vec3::new(0.0, 2.0, 0.0),
                power_w: 4.0 * PI * 8.0,
                color: Vec3::ONE,
            },
            &Mat4::IDENTITY,
        );
        let (dir, e) = l.illuminate(Vec3::ZERO).unwrap();
        assert!((dir - Vec3::Y).length() < 1e-6);
        // I = P / 4π = 8 W/sr; at 2 m: 2 W/m².
        assert!((e - Vec3::splat(2.0)).length() < 1e-5);
    }

    #[test]
    fn spot_cone_masks_outside_and_is_full_inside() {
        let l = Light::new(
            &desc::Light::Spot {
                position: Vec3::ZERO,
                direction: -Vec3::Y,
                power_w: 4.0 * PI,
                outer_deg: 30.0,
                inner_deg: 20.0,
                color: Vec3::ONE,
            },
            &Mat4::IDENTITY,
        );
        let at = |deg: f32| {
            let r = deg.to_radians();
            l.illuminate(Vec3::new(r.sin(), -r.cos(), 0.0))
                .map(|(_, e)| e.x)
        };
        assert!((at(0.0).unwrap() - 1.0).abs() < 1e-5);
        assert!((at(19.0).unwrap() - 1.0).abs() < 1e-5);
        let mid = at(25.0).unwrap();
        assert!(mid > 0.0 && mid < 1.0);
        assert!(at(31.0).is_none());
    }
}
