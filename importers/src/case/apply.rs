//! [`case_scene`]: a [`Case`] applied to the scene its file names, one concern at a time
//! (loading, framing, camera, shutter and lens, lights, materials).

use super::{
    Case, CaseAnimation, CaseCamera, CaseMaterials, DEFAULT_DIFFUSE_MATERIAL,
    DEFAULT_SENSOR_HEIGHT_MM,
};
use crate::scene::{static_samples, Camera, Material, MaterialModel, Projection, SceneDescription};
use crate::turntable::{self, Timeline};
use crate::{defaults, gltf, subdivision, usd};
use crate::{load_scene_with, ImportError, LoadOptions};
use glam::Vec3;

/// The scene's bounding box, when it has geometry.
type Bound = Option<(Vec3, Vec3)>;

/// Loads the case's scene file and applies the case to it: resolution, pixel filter,
/// background, camera (explicit, the file's, or the auto rule; turned by the turntable; with
/// the case's shutter and lens), lights (the file's dropped unless `file_lights`, then the
/// case's added) and materials (`"diffuse"`).
///
/// Frame and shutter, as the case README says, for every kind of scene: glTF is evaluated at
/// (frame − 1)/24 s, or over the shutter ([`LoadOptions::shutter`]: its ends, the keys
/// inside, eighths while something turns); a USD stage is converted at the frame as its time
/// code, its transforms sampled over the shutter in time codes (one frame is one time code);
/// native scenes keep their own samples, in seconds where frame f is (f − 1)/24; OBJ and
/// patch files have nothing that moves. The camera's shutter is the case's in the scene's
/// seconds, and a turntable's orbit is sampled over it (its ends and every 1/8 between, finer
/// for more than 1° a step), so the camera blurs along the orbit.
///
/// The warnings are the scene reader's and what the case asks for that is not rendered yet
/// (bounces); they do not repeat [`Case::warnings`]. A missing scene file is an error naming
/// the case file.
///
/// Readers make up a camera ([`defaults::auto_camera`] at the default aspect) and lights
/// ([`defaults::default_lights`]) for files that have none (OBJ and patch files always, glTF
/// without cameras or lights). Those are not the file's own: `camera: "file"` then falls back
/// to the `"auto"` rule (with a warning) and `file_lights: true` keeps no lights. A file whose
/// own camera or lights equal those exactly is taken the same way.
pub fn case_scene(case: &Case) -> Result<(SceneDescription, Vec<String>), ImportError> {
    let mut warnings = Vec::new();
    let (mut scene, timeline) = load(case, &mut warnings)?;
    let bound = defaults::world_bound(&scene.objects);
    let lights_are_made_up = scene.lights == defaults::default_lights();

    scene.options.resolution = case.resolution;
    scene.options.background = case.background;
    scene.options.pixel_filter = case.filter.pixel_filter();

    let (mut camera, pivot) = camera_and_pivot(case, &scene.camera, bound, &mut warnings);
    orbit(&mut camera, case, pivot, timeline);
    shutter_and_lens(&mut camera, case, timeline);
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

/// Reads the case's scene file at the case's frame and over its shutter, with the case's
/// subdivision (see [`case_scene`] for each kind of scene), and says where the shutter lies on
/// the scene's time line. The reader's warnings follow.
fn load(
    case: &Case,
    warnings: &mut Vec<String>,
) -> Result<(SceneDescription, Timeline), ImportError> {
    if let Err(e) = crate::files::check_bounded(&case.scene, crate::files::Kind::Scene) {
        return Err(ImportError::Invalid {
            path: case.path.clone(),
            location: "scene".to_string(),
            message: e.to_string(),
        });
    }
    let is_gltf = matches!(
        case.scene
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .as_deref(),
        Some("gltf" | "glb")
    );
    let frames = case.shutter_frames();
    if !is_gltf && case.animation.is_some() {
        warnings.push("`animation` applies to glTF scenes only: ignored".to_string());
    }
    if usd::is_usd(&case.scene) {
        // The frame is the time code and the shutter's offsets are time codes from it: only
        // the stage knows its timeCodesPerSecond, so the converter is given time codes, and
        // its report turns them into the scene's seconds.
        let options = usd::UsdOptions {
            frame: Some(f64::from(case.frame_number())),
            camera: None,
            shutter: Some(case.shutter_offsets().map(f64::from)),
            max_objects: None,
        };
        let (mut scene, report) = usd::read(&case.scene, &options)?;
        let seconds = usd::shutter_seconds(&report).unwrap_or(scene.camera.shutter);
        warnings.extend(report.warnings);
        subdivision::apply(&mut scene, case.subdivision, warnings);
        return Ok((scene, Timeline { frames, seconds }));
    }
    let seconds = case.shutter();
    let animation = if is_gltf {
        gltf_animation(case)?.map(gltf::AnimationChoice::Index)
    } else {
        None
    };
    let options = LoadOptions {
        animation,
        time: is_gltf.then_some(case.time()),
        shutter: Some(seconds),
        subdivision: case.subdivision,
        ..LoadOptions::default()
    };
    let (scene, loader_warnings) = load_scene_with(&case.scene, &options)?;
    warnings.extend(loader_warnings);
    Ok((scene, Timeline { frames, seconds }))
}

/// The index of the glTF animation the case plays: `animation` by index or name, the first
/// by default (`None` for a file without animations). One the file lacks is an error naming
/// the case file.
fn gltf_animation(case: &Case) -> Result<Option<usize>, ImportError> {
    let names: Vec<String> = gltf::animation_ranges(&case.scene)?
        .into_iter()
        .map(|(name, _, _)| name)
        .collect();
    let invalid = |message: String| ImportError::Invalid {
        path: case.path.clone(),
        location: "animation".to_string(),
        message,
    };
    match &case.animation {
        None => Ok((!names.is_empty()).then_some(0)),
        Some(CaseAnimation::Index(i)) if *i < names.len() => Ok(Some(*i)),
        Some(CaseAnimation::Index(i)) => Err(invalid(format!(
            "animation {i} was asked for but the scene has {} animations",
            names.len()
        ))),
        Some(CaseAnimation::Name(name)) => match names.iter().position(|n| n == name) {
            Some(i) => Ok(Some(i)),
            None => Err(invalid(format!(
                "the scene has no animation named `{name}` (it has {names:?})"
            ))),
        },
    }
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

/// Turns the camera about the vertical axis through `pivot` by the turntable's angle over the
/// shutter ([`turntable::orbit_camera`]), so the renderer blurs along the orbit rather than
/// its chord. Without a turntable a still camera's one sample is set to the frame's time, like
/// the rest of the scene.
fn orbit(camera: &mut Camera, case: &Case, pivot: Vec3, timeline: Timeline) {
    if case.turntable.is_none() {
        if camera.camera_to_world.len() == 1 {
            camera.camera_to_world[0].time = timeline.seconds_at(case.frame_number());
        }
        return;
    }
    turntable::orbit_camera(camera, pivot, timeline, |frame| {
        case.turntable_angle_at(frame)
    });
}

/// Carries the case's shutter (in the scene's seconds) and thin lens into the camera (a lens
/// without a focal length gets the one the field of view implies on the default sensor).
fn shutter_and_lens(camera: &mut Camera, case: &Case, timeline: Timeline) {
    camera.shutter = timeline.seconds;
    if let Some(dof) = case.depth_of_field {
        camera.fstop = Some(dof.fstop);
        camera.focus_distance = Some(dof.focus_distance);
        if camera.focal_length_mm.is_none() {
            if let Projection::Perspective { yfov_deg } = camera.projection {
                camera.focal_length_mm =
                    Some(0.5 * DEFAULT_SENSOR_HEIGHT_MM / (0.5 * yfov_deg.to_radians()).tan());
            }
        }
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
