//! What a scene gets when its file says nothing: a camera that frames the geometry, a light rig,
//! and the Z-up to Y-up turn for Newell's patch data.
//!
//! Formats that carry only geometry (`.bpt` and teaset patch files, and later OBJ, or a glTF file
//! without a camera or lights) share these so that every such file renders the same way, and the
//! same way as a reference case with `"camera": "auto"` (see `../shared/cases/README.md`).

use crate::scene::{static_samples, Camera, Light, Object, Projection};
use glam::{Mat4, Vec3};

/// Vertical field of view, in degrees, of [`default_camera`] and [`auto_camera`].
pub const DEFAULT_YFOV_DEG: f32 = 40.0;

/// Near clipping distance of [`default_camera`], in metres.
pub const DEFAULT_NEAR: f32 = 0.01;

/// Far clipping distance of [`default_camera`], in metres.
pub const DEFAULT_FAR: f32 = 10000.0;

/// Width over height of the default 640×480 image, used to frame scenes that give no resolution.
pub const DEFAULT_ASPECT: f32 = 640.0 / 480.0;

/// The camera a native scene gets when it has no `camera`: a 40° pinhole at the origin looking
/// down −Z with +Y up, no motion blur. It exists so that an absent camera has one documented
/// meaning.
pub fn default_camera() -> Camera {
    Camera {
        projection: Projection::Perspective {
            yfov_deg: DEFAULT_YFOV_DEG,
        },
        near: DEFAULT_NEAR,
        far: DEFAULT_FAR,
        camera_to_world: static_samples(Mat4::IDENTITY),
        fstop: None,
        focus_distance: None,
        focal_length_mm: None,
        shutter: [0.0, 0.0],
    }
}

/// A camera that frames the box `min`..`max` for an image of the given width/height `aspect`,
/// by the rule of `"camera": "auto"` in `../shared/cases/README.md`: centre c and radius r of the
/// box, eye at c + r/sin(fov/2)·(sin45°·cos30°, sin30°, cos45°·cos30°), target c, up +Y, where
/// fov is the smaller of 40° vertical and the horizontal field that 40° vertical gives at this
/// aspect. The projection keeps its 40° vertical field.
///
/// It exists so that files without a camera (patch files, OBJ, camera-less glTF) are framed the
/// same way by every importer and by the reference cases. A box that is empty or not finite is
/// treated as the unit cube around the origin; a box of zero size gets radius 1. Near and far
/// planes are set from the distance so the whole bounding sphere lies between them.
pub fn auto_camera(min: Vec3, max: Vec3, aspect: f32) -> Camera {
    auto_camera_at(min, max, aspect, AUTO_ELEVATION_DEG)
}

/// The elevation of [`auto_camera`]'s eye above the centre, in degrees.
pub const AUTO_ELEVATION_DEG: f32 = 30.0;

/// As [`auto_camera`], with the eye `elevation_deg` degrees above the centre's horizontal
/// plane instead of 30: c + r/sin(fov/2)·(sin45°·cos e, sin e, cos45°·cos e). It exists for
/// `reyes turntable --elevation`; the bounding sphere stays wholly in view from any elevation
/// and any turn about the vertical axis.
pub fn auto_camera_at(min: Vec3, max: Vec3, aspect: f32, elevation_deg: f32) -> Camera {
    let (min, max) = if min.is_finite() && max.is_finite() && min.cmple(max).all() {
        (min, max)
    } else {
        (Vec3::splat(-0.5), Vec3::splat(0.5))
    };
    let centre = 0.5 * (min + max);
    let mut radius = 0.5 * (max - min).length();
    if !(radius > 0.0 && radius.is_finite()) {
        radius = 1.0;
    }
    let aspect = if aspect.is_finite() && aspect > 0.0 {
        aspect
    } else {
        DEFAULT_ASPECT
    };
    let half_v = (0.5 * DEFAULT_YFOV_DEG).to_radians();
    let half_h = (half_v.tan() * aspect).atan();
    let half_fov = half_v.min(half_h);
    let distance = radius / half_fov.sin();
    let (s45, c45) = 45f32.to_radians().sin_cos();
    let (se, ce) = elevation_deg.to_radians().sin_cos();
    let direction = Vec3::new(s45 * ce, se, c45 * ce);
    let eye = centre + distance * direction;
    Camera {
        near: 0.5 * (distance - radius),
        far: 2.0 * (distance + radius),
        camera_to_world: static_samples(
            glam::camera::rh::view::look_at_mat4(eye, centre, Vec3::Y).inverse(),
        ),
        ..default_camera()
    }
}

/// The light rig for files that bring no lights: a key sun travelling along (−0.5, −1, −0.6)
/// with irradiance 3 W/m² and a dim fill sun along (0.6, −0.3, 0.7) with 0.5 W/m², both white.
/// It exists so geometry-only files render lit, the same way from every importer.
pub fn default_lights() -> Vec<Light> {
    vec![
        Light::Distant {
            direction: Vec3::new(-0.5, -1.0, -0.6).normalize(),
            irradiance: 3.0,
            color: Vec3::ONE,
            shadows: true,
        },
        Light::Distant {
            direction: Vec3::new(0.6, -0.3, 0.7).normalize(),
            irradiance: 0.5,
            color: Vec3::ONE,
            shadows: true,
        },
    ]
}

/// The rotation taking Z-up data (Newell's teapot, Blender) into the Y-up world:
/// (x, y, z) → (x, z, −y), a −90° turn about +X. It exists because patch files are Z-up and the
/// scene description is Y-up.
pub fn z_up_to_y_up() -> Mat4 {
    Mat4::from_cols(
        glam::Vec4::X,
        glam::Vec4::NEG_Z,
        glam::Vec4::Y,
        glam::Vec4::W,
    )
}

/// The world-space box around the points of `objects` (their primitives' and every
/// deformation sample's), over every time sample of their transforms; `None` when there are no
/// points. It exists to feed [`auto_camera`].
pub fn world_bound(objects: &[Object]) -> Option<(Vec3, Vec3)> {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    let mut any = false;
    for object in objects {
        let shapes = std::iter::once(object.primitive.points())
            .chain(object.deformation.iter().map(|d| d.value.points.as_slice()));
        for points in shapes {
            for sample in &object.object_to_world {
                for &p in points {
                    let w = sample.value.transform_point3(p);
                    min = min.min(w);
                    max = max.max(w);
                    any = true;
                }
            }
        }
    }
    any.then_some((min, max))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_up_to_y_up_maps_axes() {
        let m = z_up_to_y_up();
        assert_eq!(
            m.transform_point3(Vec3::new(1.0, 2.0, 3.0)),
            Vec3::new(1.0, 3.0, -2.0)
        );
        assert!((m.determinant() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn auto_camera_follows_the_rule() {
        let min = Vec3::new(-1.0, 0.0, -2.0);
        let max = Vec3::new(3.0, 2.0, 2.0);
        let cam = auto_camera(min, max, 4.0 / 3.0);
        let c = Vec3::new(1.0, 1.0, 0.0);
        let r = 0.5 * (max - min).length();
        let d = r / 20f32.to_radians().sin();
        let dir = Vec3::new(
            45f32.to_radians().sin() * 30f32.to_radians().cos(),
            0.5,
            45f32.to_radians().cos() * 30f32.to_radians().cos(),
        );
        let m = cam.camera_to_world[0].value;
        let eye = m.transform_point3(Vec3::ZERO);
        assert!((eye - (c + d * dir)).length() < 1e-4, "{eye}");
        // The centre lies straight ahead, on −Z of camera space.
        let in_cam = m.inverse().transform_point3(c);
        assert!(in_cam.x.abs() < 1e-4 && in_cam.y.abs() < 1e-4 && in_cam.z < 0.0);
        assert!((in_cam.z + d).abs() < 1e-3);
        // Up stays up: camera +Y has a positive world Y component.
        assert!(m.transform_vector3(Vec3::Y).y > 0.0);
        assert!(cam.near > 0.0 && cam.near < d - r && cam.far > d + r);
        assert_eq!(cam.projection, Projection::Perspective { yfov_deg: 40.0 });
    }

    #[test]
    fn auto_camera_uses_horizontal_field_when_portrait() {
        let cam = auto_camera(Vec3::splat(-1.0), Vec3::splat(1.0), 0.5);
        let eye = cam.camera_to_world[0].value.transform_point3(Vec3::ZERO);
        let half_h = (20f32.to_radians().tan() * 0.5).atan();
        let want = 3f32.sqrt() / half_h.sin();
        assert!(
            (eye.length() - want).abs() < 1e-3,
            "{} vs {want}",
            eye.length()
        );
    }

    #[test]
    fn auto_camera_survives_empty_and_degenerate_boxes() {
        for (min, max) in [
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            (Vec3::ONE, Vec3::ONE),
            (Vec3::splat(f32::NAN), Vec3::ONE),
        ] {
            let cam = auto_camera(min, max, 0.0);
            assert!(cam.camera_to_world[0].value.is_finite());
            assert!(cam.near > 0.0 && cam.far > cam.near);
        }
    }

    #[test]
    fn default_lights_are_normalised_suns() {
        let lights = default_lights();
        assert_eq!(lights.len(), 2);
        match lights[0] {
            Light::Distant {
                direction,
                irradiance,
                ..
            } => {
                assert!((direction.length() - 1.0).abs() < 1e-6);
                assert!(direction.y < 0.0);
                assert_eq!(irradiance, 3.0);
            }
            _ => panic!("key is not distant"),
        }
        match lights[1] {
            Light::Distant { irradiance, .. } => assert_eq!(irradiance, 0.5),
            _ => panic!("fill is not distant"),
        }
    }
}
