//! [`case_scene`]: a [`Case`] applied to the scene its file names, one concern at a time
//! (loading, framing, camera, shutter and lens, lights, materials).

use super::{Case, CaseCamera, CaseMaterials, DEFAULT_DIFFUSE_MATERIAL, DEFAULT_SENSOR_HEIGHT_MM};
use crate::defaults;
use crate::scene::{static_samples, Camera, Material, MaterialModel, Projection, SceneDescription};
use crate::{load_scene_with, ImportError, LoadOptions};
use glam::{Mat4, Vec3};

/// The scene's bounding box, when it has geometry.
type Bound = Option<(Vec3, Vec3)>;

/// Loads the case's scene file and applies the case to it: resolution, pixel filter,
/// background, camera (explicit, the file's, or the auto rule; turned by the turntable; with
/// the case's shutter and lens), lights (the file's dropped unless `file_lights`, then the
/// case's added), materials (`"diffuse"`), and glTF time (frame − 1)/24 s.
///
/// The warnings are the scene reader's and what the case asks for that is not rendered yet
/// (motion blur, depth of field, Catmull-Clark subdivision, bounces); they do not repeat
/// [`Case::warnings`]. A missing scene file is an error naming the case file.
///
/// Readers make up a camera ([`defaults::auto_camera`] at the default aspect) and lights
/// ([`defaults::default_lights`]) for files that have none (OBJ and patch files always, glTF
/// without cameras or lights). Those are not the file's own: `camera: "file"` then falls back
/// to the `"auto"` rule (with a warning) and `file_lights: true` keeps no lights. A file whose
/// own camera or lights equal those exactly is taken the same way.
pub fn case_scene(case: &Case) -> Result<(SceneDescription, Vec<String>), ImportError> {
    let mut warnings = Vec::new();
    let mut scene = load(case, &mut warnings)?;
    let bound = defaults::world_bound(&scene.objects);
    let lights_are_made_up = scene.lights == defaults::default_lights();

    scene.options.resolution = case.resolution;
    scene.options.background = case.background;
    scene.options.pixel_filter = case.filter.pixel_filter();

    let (mut camera, pivot) = camera_and_pivot(case, &scene.camera, bound, &mut warnings);
    orbit(&mut camera, case, pivot);
    shutter_and_lens(&mut camera, case, &mut warnings);
    scene.camera = camera;

    if !case.file_lights || lights_are_made_up {
        scene.lights.clear();
    }
    scene.lights.extend(case.lights.iter().cloned());

    if case.materials == CaseMaterials::Diffuse {
        make_diffuse(&mut scene);
    }
    if case.bounces > 0 {
        let message = format!(
            "bounces {}: this renderer lights directly only",
            case.bounces
        );
        warn(&mut warnings, case, message);
    }
    Ok((scene, warnings))
}

/// Adds a warning about `case`, naming its file.
fn warn(warnings: &mut Vec<String>, case: &Case, message: String) {
    warnings.push(format!("{}: {message}", case.path.display()));
}

/// Reads the case's scene file with the case's subdivision and, for glTF, its frame's time;
/// a frame other than 1 for another format is a warning. The reader's warnings follow.
fn load(case: &Case, warnings: &mut Vec<String>) -> Result<SceneDescription, ImportError> {
    if !case.scene.is_file() {
        return Err(ImportError::Invalid {
            path: case.path.clone(),
            location: "scene".to_string(),
            message: format!("{}: no such file", case.scene.display()),
        });
    }
    let is_gltf = matches!(
        case.scene
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .as_deref(),
        Some("gltf" | "glb")
    );
    let options = LoadOptions {
        time: is_gltf.then_some(case.time()),
        subdivision: case.subdivision,
        ..LoadOptions::default()
    };
    if !is_gltf && case.frame.is_some_and(|f| f != 1.0) {
        let message = format!(
            "frame {} applies to glTF scenes only: the scene is read as it is",
            case.frame_number()
        );
        warn(warnings, case, message);
    }
    let (scene, loader_warnings) = load_scene_with(&case.scene, &options)?;
    warnings.extend(loader_warnings);
    Ok(scene)
}

/// Whether `camera` is the one readers make up for a file without a camera (OBJ and patch
/// files always; glTF without cameras): the auto rule at the default aspect.
fn is_made_up(camera: &Camera, bound: Bound) -> bool {
    let (min, max) = bound.unwrap_or((Vec3::ZERO, Vec3::ZERO));
    let made_up = defaults::auto_camera(min, max, defaults::DEFAULT_ASPECT);
    let first = |c: &Camera| c.camera_to_world.first().map(|s| s.value);
    camera.projection == made_up.projection && first(camera) == first(&made_up)
}

/// The case's camera before the turntable, and the point a turntable orbits.
fn camera_and_pivot(
    case: &Case,
    file_camera: &Camera,
    bound: Bound,
    warnings: &mut Vec<String>,
) -> (Camera, Vec3) {
    let (min, max) = bound.unwrap_or((Vec3::ZERO, Vec3::ZERO));
    let aspect = case.resolution[0] as f32 / case.resolution[1] as f32;
    let auto = || (defaults::auto_camera(min, max, aspect), 0.5 * (min + max));
    match case.camera {
        CaseCamera::LookAt {
            eye,
            target,
            up,
            yfov_deg,
            focal_length_mm,
        } => {
            let lens = (yfov_deg, focal_length_mm);
            (look_at([eye, target, up], lens, bound), target)
        }
        CaseCamera::Auto => {
            if bound.is_none() {
                let message = "camera \"auto\": the scene has no geometry to frame".to_string();
                warn(warnings, case, message);
            }
            auto()
        }
        CaseCamera::File if is_made_up(file_camera, bound) => {
            let message = "camera \"file\": the scene has no camera, so it is framed by the \
                           \"auto\" rule";
            warn(warnings, case, message.to_string());
            auto()
        }
        CaseCamera::File => {
            if case.turntable.is_some() {
                let message = "turntable with camera \"file\": the camera orbits the vertical \
                               axis through the centre of the scene's bounding box";
                warn(warnings, case, message.to_string());
            }
            (file_camera.clone(), 0.5 * (min + max))
        }
    }
}

/// A perspective camera at `eye` looking at `target` with the lens `(yfov_deg,
/// focal_length_mm)`, its clipping planes scaled by the distance and far enough for the whole
/// bounding sphere from any turntable position.
fn look_at(
    [eye, target, up]: [Vec3; 3],
    (yfov_deg, focal_length_mm): (f32, Option<f32>),
    bound: Bound,
) -> Camera {
    let distance = (eye - target).length();
    let mut far = 1e4 * distance;
    if let Some((min, max)) = bound {
        let c = 0.5 * (min + max);
        let r = 0.5 * (max - min).length();
        let reach = 2.0 * (distance + (target - c).length() + r);
        if reach.is_finite() {
            far = far.max(reach);
        }
    }
    Camera {
        projection: Projection::Perspective { yfov_deg },
        near: 1e-3 * distance,
        far,
        camera_to_world: static_samples(
            glam::camera::rh::view::look_at_mat4(eye, target, up).inverse(),
        ),
        fstop: None,
        focus_distance: None,
        focal_length_mm,
        shutter: [0.0, 0.0],
    }
}

/// Turns the camera about the vertical axis through `pivot` by the turntable's angle, and
/// sets a still camera's one sample to the frame's time, like the rest of the scene.
fn orbit(camera: &mut Camera, case: &Case, pivot: Vec3) {
    if case.turntable.is_some() {
        let angle = case.turntable_angle();
        let orbit = Mat4::from_translation(pivot)
            * Mat4::from_rotation_y(angle)
            * Mat4::from_translation(-pivot);
        for sample in &mut camera.camera_to_world {
            sample.value = orbit * sample.value;
        }
    }
    if camera.camera_to_world.len() == 1 {
        camera.camera_to_world[0].time = case.time();
    }
}

/// Carries the case's shutter and thin lens into the camera (a lens without a focal length
/// gets the one the field of view implies on the default sensor), warning that neither is
/// rendered yet.
fn shutter_and_lens(camera: &mut Camera, case: &Case, warnings: &mut Vec<String>) {
    camera.shutter = case.shutter();
    if let Some(m) = case.motion_blur {
        let message = format!(
            "motion blur (shutter {} frames, {:?}) is carried into the camera but not \
             rendered yet",
            m.shutter_frames, m.position
        );
        warn(warnings, case, message);
    }
    if let Some(dof) = case.depth_of_field {
        camera.fstop = Some(dof.fstop);
        camera.focus_distance = Some(dof.focus_distance);
        if camera.focal_length_mm.is_none() {
            if let Projection::Perspective { yfov_deg } = camera.projection {
                camera.focal_length_mm =
                    Some(0.5 * DEFAULT_SENSOR_HEIGHT_MM / (0.5 * yfov_deg.to_radians()).tan());
            }
        }
        let message = format!(
            "depth of field (f/{}, focus {} m) is carried into the camera but not rendered \
             yet",
            dof.fstop, dof.focus_distance
        );
        warn(warnings, case, message);
    }
}

/// `materials: "diffuse"`: every material an opaque Lambert of its base colour, and
/// [`DEFAULT_DIFFUSE_MATERIAL`] for the objects that have none.
fn make_diffuse(scene: &mut SceneDescription) {
    for material in &mut scene.materials {
        let color = match material.model {
            MaterialModel::MetallicRoughness { base_color, .. } => base_color,
            MaterialModel::Matte { color }
            | MaterialModel::Plastic { color, .. }
            | MaterialModel::Constant { color } => color,
        };
        material.model = MaterialModel::Matte { color };
        material.opacity = Vec3::ONE;
    }
    if scene.objects.iter().any(|o| o.material.is_none()) {
        let index = scene.materials.len();
        scene.materials.push(Material::new(
            DEFAULT_DIFFUSE_MATERIAL,
            MaterialModel::Matte {
                color: Vec3::splat(0.8),
            },
        ));
        for object in &mut scene.objects {
            if object.material.is_none() {
                object.material = Some(index);
            }
        }
    }
}
