//! Cameras and `KHR_lights_punctual` lights, placed by their nodes.

use glam::{Mat4, Vec3};

use super::nodes::Placed;
use super::{samples, Reader, INFINITE_FAR, LUMENS_PER_WATT};
use crate::defaults;
use crate::scene::{spot_blend_from_cone, Camera, Light, Projection};
use crate::ImportError;

impl Reader<'_> {
    pub(super) fn convert_camera(
        &mut self,
        placed: &Placed,
        times: &[f32],
    ) -> Result<Camera, ImportError> {
        let Some(camera) = placed.node.camera() else {
            unreachable!("only camera nodes are converted");
        };
        let location = format!("cameras[{}]", camera.index());
        let (projection, near, far) = match camera.projection() {
            gltf::camera::Projection::Perspective(p) => (
                Projection::Perspective {
                    yfov_deg: p.yfov().to_degrees(),
                },
                p.znear(),
                p.zfar().unwrap_or(INFINITE_FAR),
            ),
            gltf::camera::Projection::Orthographic(o) => (
                Projection::Orthographic { ymag: o.ymag() },
                o.znear(),
                o.zfar(),
            ),
        };
        let valid_projection = match projection {
            Projection::Perspective { yfov_deg } => yfov_deg > 0.0 && yfov_deg < 180.0,
            Projection::Orthographic { ymag } => ymag.is_finite() && ymag != 0.0,
        };
        if !valid_projection {
            return Err(self.invalid(location, format!("invalid projection {projection:?}")));
        }
        if !(near.is_finite() && near >= 0.0 && far.is_finite() && far > near) {
            return Err(self.invalid(
                location,
                format!("invalid clipping range: znear {near}, zfar {far}"),
            ));
        }
        // The camera keeps its node's position and orientation; a scale would change the
        // clipping distances and the view, which glTF's camera model does not allow.
        let (scale, _, _) = placed.world().to_scale_rotation_translation();
        if (scale - Vec3::ONE).abs().max_element() > 1e-4 {
            self.warnings.push(format!(
                "{location}: the camera node's scale {scale} is ignored"
            ));
        }
        let frames: Vec<Mat4> = placed
            .worlds
            .iter()
            .map(|world| {
                let (_, rotation, translation) = world.to_scale_rotation_translation();
                Mat4::from_rotation_translation(rotation.normalize(), translation)
            })
            .collect();
        Ok(Camera {
            projection,
            near,
            far,
            camera_to_world: samples(times, &frames),
            ..defaults::default_camera()
        })
    }
}

/// A `KHR_lights_punctual` light placed by the world matrix of its node.
pub(super) fn convert_light(light: &gltf::khr_lights_punctual::Light, world: Mat4) -> Light {
    let color = Vec3::from(light.color());
    let intensity = light.intensity();
    let position = world.transform_point3(Vec3::ZERO);
    let direction = world
        .transform_vector3(Vec3::NEG_Z)
        .try_normalize()
        .unwrap_or(Vec3::NEG_Z);
    let power_w = intensity * 4.0 * std::f32::consts::PI / LUMENS_PER_WATT;
    match light.kind() {
        gltf::khr_lights_punctual::Kind::Point => Light::Point {
            position,
            power_w,
            color,
            radius: 0.0,
            shadows: true,
        },
        gltf::khr_lights_punctual::Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => Light::Spot {
            position,
            direction,
            power_w,
            outer_deg: outer_cone_angle.to_degrees(),
            // Blender's importer: spot_size = 2 · outer, spot_blend = 1 − inner / outer.
            blend: spot_blend_from_cone(inner_cone_angle, outer_cone_angle),
            color,
            radius: 0.0,
            shadows: true,
        },
        gltf::khr_lights_punctual::Kind::Directional => Light::Distant {
            direction,
            irradiance: intensity / LUMENS_PER_WATT,
            color,
            shadows: true,
        },
    }
}
