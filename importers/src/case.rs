//! Reference cases (`reyes-case/1`, see `../shared/cases/README.md`): how to render one scene
//! so that this renderer and Blender can be compared.
//!
//! [`read_case`] reads a case file into a [`Case`]; [`case_scene`] loads the case's scene file
//! and applies the case to it (resolution, camera, lights, materials, background, frame, pixel
//! filter, turntable, shutter and lens). The format may grow, so fields this reader does not
//! know are accepted and reported as warnings; a field it knows with a wrong value is an error.
//!
//! Beyond the shared format, `expect: {"fails_until": [features]}` (this project's
//! `tests/cases/README.md`) marks a case that waits on features: it lands in
//! [`Case::fails_until`].
//!
//! Fields read but not rendered yet (each gives a warning from [`case_scene`]): `motion_blur`
//! and `depth_of_field` (carried into the [`Camera`]'s shutter and lens), `bounces` above 0
//! (direct lighting only), and the
//! base-colour texture of `materials: "diffuse"` (textures are not read).

use crate::defaults;
use crate::scene::{
    static_samples, Camera, FilterKind, Light, Material, MaterialModel, PixelFilter, Projection,
    SceneDescription,
};
pub use crate::subdivision::Subdivision;
use crate::{load_scene_with, ImportError, LoadOptions};
use glam::{Mat4, Vec3};
use serde::de::DeserializeOwned;
use serde::Deserialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The value of `format` this reader accepts.
pub const FORMAT: &str = "reyes-case/1";

/// Frames per second of a case's `frame`, `motion_blur.shutter` and glTF animation time.
pub const FPS: f32 = 24.0;

/// Film height in millimetres that turns `yfov_deg` into a focal length (and the default of
/// `sensor_height_mm`).
pub const DEFAULT_SENSOR_HEIGHT_MM: f32 = 24.0;

/// Name of the material [`case_scene`] adds, with `materials: "diffuse"`, for objects that
/// have none: Lambert 0.8.
pub const DEFAULT_DIFFUSE_MATERIAL: &str = "case-default-diffuse";

/// One reference case as read from its file, with paths resolved and values checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// The case file itself, for messages.
    pub path: PathBuf,
    /// The case's `name`; the file stem when the file gives none.
    pub name: String,
    /// The scene file, resolved against the case file's folder.
    pub scene: PathBuf,
    /// Image width and height in pixels.
    pub resolution: [u32; 2],
    /// How the camera is chosen.
    pub camera: CaseCamera,
    /// The case's own lights, converted (directions normalised); added to the scene.
    pub lights: Vec<Light>,
    /// Whether the scene file's own lights are kept (default `true`).
    pub file_lights: bool,
    /// Whether materials are kept or replaced by Lambert (default `"file"`).
    pub materials: CaseMaterials,
    /// Linear radiance seen where no surface is (default black).
    pub background: [f32; 3],
    /// The frame to render; `None` means frame 1.
    pub frame: Option<f32>,
    /// The shutter, or `None` for no motion blur.
    pub motion_blur: Option<MotionBlur>,
    /// The thin lens, or `None` for a pinhole.
    pub depth_of_field: Option<DepthOfField>,
    /// A camera orbit, or `None`.
    pub turntable: Option<Turntable>,
    /// How meshes are subdivided (default `"auto"`).
    pub subdivision: Subdivision,
    /// The pixel filter (default Blackman-Harris 1.5 px as Cycles', i.e. total width 3).
    pub filter: CaseFilter,
    /// Indirect bounces of the reference render (default 0: direct lighting only).
    pub bounces: u32,
    /// Cycles samples per pixel for the reference image.
    pub reference_samples: Option<u32>,
    /// Thresholds the comparison must meet.
    pub tolerance: Tolerance,
    /// Features this renderer lacks that the case needs (`expect.fails_until`): while it is
    /// not empty the case is expected to fail its comparison.
    pub fails_until: Vec<String>,
    /// What the reader accepted but ignored (unknown fields, unknown filter names).
    pub warnings: Vec<String>,
}

/// A case's `camera`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CaseCamera {
    /// `"file"`: the scene file's first camera, as loaded.
    File,
    /// `"auto"`: [`defaults::auto_camera`] over the scene's bounding box, the README's rule.
    Auto,
    /// An explicit perspective camera in the world frame.
    LookAt {
        /// Eye position.
        eye: Vec3,
        /// The point looked at (and orbited by a turntable).
        target: Vec3,
        /// The up direction.
        up: Vec3,
        /// Full vertical field of view in degrees (given, or from `focal_length_mm` and
        /// `sensor_height_mm`: 2·atan(sensor_h / 2 / f)).
        yfov_deg: f32,
        /// The focal length in millimetres when the case gives one.
        focal_length_mm: Option<f32>,
    },
}

/// A case's `materials`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaseMaterials {
    /// `"file"`: as the scene says.
    File,
    /// `"diffuse"`: every material a Lambert of its base colour, opaque; Lambert 0.8 for
    /// objects without one.
    Diffuse,
}

/// A case's `motion_blur`: a box shutter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionBlur {
    /// Shutter length in frames.
    pub shutter_frames: f32,
    /// Where the shutter sits relative to the frame's instant.
    pub position: ShutterPosition,
}

/// Where a shutter interval sits relative to the frame's instant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShutterPosition {
    /// Opens at the frame.
    Start,
    /// Centred on the frame (the default).
    Center,
    /// Closes at the frame.
    End,
}

/// A case's `depth_of_field`: a thin lens with a circular aperture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthOfField {
    /// The f-stop: aperture diameter = focal length / f-stop.
    pub fstop: f32,
    /// Distance in metres, along the view axis, of the plane in focus.
    pub focus_distance: f32,
}

/// A case's `turntable`: the camera orbits its target about +Y.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Turntable {
    /// Frames for one full turn.
    pub frames: u32,
}

/// A case's `filter`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaseFilter {
    /// Blackman-Harris 1.5 px (Cycles' default), total width 3 here.
    BlackmanHarris,
    /// `"box"`: box 1 px.
    Box,
}

impl CaseFilter {
    /// This renderer's pixel filter for the case's filter (widths are total widths: Cycles'
    /// 1.5 px Blackman-Harris reaches ±1.5 px, width 3).
    pub fn pixel_filter(self) -> PixelFilter {
        match self {
            CaseFilter::Box => PixelFilter {
                kind: FilterKind::Box,
                width: [1.0, 1.0],
            },
            CaseFilter::BlackmanHarris => PixelFilter {
                kind: FilterKind::BlackmanHarris,
                width: [3.0, 3.0],
            },
        }
    }
}

/// A case's `tolerance`: thresholds the comparison must meet.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tolerance {
    /// Largest allowed mean LDR FLIP.
    pub flip_mean: Option<f32>,
    /// Smallest allowed PSNR in dB.
    pub psnr_db: Option<f32>,
}

impl Case {
    /// The frame rendered: `frame`, or 1 when it is `null`.
    pub fn frame_number(&self) -> f32 {
        self.frame.unwrap_or(1.0)
    }

    /// The frame's time in seconds: (frame − 1) / 24.
    pub fn time(&self) -> f32 {
        (self.frame_number() - 1.0) / FPS
    }

    /// Shutter open and close in seconds around [`Case::time`]: `[t, t]` without motion blur.
    pub fn shutter(&self) -> [f32; 2] {
        let t = self.time();
        match self.motion_blur {
            None => [t, t],
            Some(MotionBlur {
                shutter_frames,
                position,
            }) => {
                let len = shutter_frames / FPS;
                match position {
                    ShutterPosition::Start => [t, t + len],
                    ShutterPosition::Center => [t - 0.5 * len, t + 0.5 * len],
                    ShutterPosition::End => [t - len, t],
                }
            }
        }
    }

    /// The turntable angle of the frame in radians, 2π·(frame − 1)/frames (0 without a
    /// turntable); positive turns +Z towards +X about +Y.
    pub fn turntable_angle(&self) -> f32 {
        match self.turntable {
            None => 0.0,
            Some(Turntable { frames }) => {
                std::f32::consts::TAU * (self.frame_number() - 1.0) / frames as f32
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Raw mirror structs. None denies unknown fields: every struct keeps them in `extra`, which
// becomes a warning.

#[derive(Deserialize)]
struct RawCase {
    #[serde(rename = "format")]
    _format: String,
    #[serde(default)]
    name: Option<String>,
    scene: PathBuf,
    resolution: [u32; 2],
    camera: Value,
    #[serde(default)]
    lights: Vec<Value>,
    #[serde(default)]
    file_lights: Option<bool>,
    #[serde(default)]
    materials: Option<String>,
    #[serde(default)]
    background: Option<[f32; 3]>,
    #[serde(default)]
    frame: Option<f32>,
    #[serde(default)]
    motion_blur: Option<RawMotionBlur>,
    #[serde(default)]
    depth_of_field: Option<RawDepthOfField>,
    #[serde(default)]
    turntable: Option<RawTurntable>,
    #[serde(default)]
    subdivision: Option<String>,
    #[serde(default)]
    filter: Option<String>,
    #[serde(default)]
    bounces: Option<u32>,
    #[serde(default)]
    reference_samples: Option<u32>,
    #[serde(default)]
    tolerance: Option<RawTolerance>,
    #[serde(default)]
    expect: Option<RawExpect>,
    #[serde(flatten)]
    extra: BTreeMap<String, Value>,
}

#[derive(Deserialize)]
struct RawExpect {
    #[serde(default)]
    fails_until: Vec<String>,
    #[serde(flatten)]
    extra: BTreeMap<String, Value>,
}

#[derive(Deserialize)]
struct RawCamera {
    eye: [f32; 3],
    target: [f32; 3],
    up: [f32; 3],
    #[serde(default)]
    yfov_deg: Option<f32>,
    #[serde(default)]
    focal_length_mm: Option<f32>,
    #[serde(default)]
    sensor_height_mm: Option<f32>,
    #[serde(flatten)]
    extra: BTreeMap<String, Value>,
}

#[derive(Deserialize)]
struct RawPoint {
    #[serde(rename = "type")]
    _kind: String,
    position: [f32; 3],
    power_w: f32,
    color: [f32; 3],
    #[serde(default)]
    shadows: Option<bool>,
    #[serde(flatten)]
    extra: BTreeMap<String, Value>,
}

#[derive(Deserialize)]
struct RawDistant {
    #[serde(rename = "type")]
    _kind: String,
    direction: [f32; 3],
    irradiance: f32,
    color: [f32; 3],
    #[serde(default)]
    shadows: Option<bool>,
    #[serde(flatten)]
    extra: BTreeMap<String, Value>,
}

#[derive(Deserialize)]
struct RawSpot {
    #[serde(rename = "type")]
    _kind: String,
    position: [f32; 3],
    direction: [f32; 3],
    power_w: f32,
    outer_deg: f32,
    inner_deg: f32,
    color: [f32; 3],
    #[serde(default)]
    shadows: Option<bool>,
    #[serde(flatten)]
    extra: BTreeMap<String, Value>,
}

#[derive(Deserialize)]
struct RawMotionBlur {
    shutter: f32,
    #[serde(default)]
    position: Option<String>,
    #[serde(flatten)]
    extra: BTreeMap<String, Value>,
}

#[derive(Deserialize)]
struct RawDepthOfField {
    fstop: f32,
    focus_distance: f32,
    #[serde(flatten)]
    extra: BTreeMap<String, Value>,
}

#[derive(Deserialize)]
struct RawTurntable {
    frames: u32,
    #[serde(flatten)]
    extra: BTreeMap<String, Value>,
}

#[derive(Deserialize)]
struct RawTolerance {
    #[serde(default)]
    flip_mean: Option<f32>,
    #[serde(default)]
    psnr_db: Option<f32>,
    #[serde(flatten)]
    extra: BTreeMap<String, Value>,
}

// ---------------------------------------------------------------------------------------------

/// Reads and checks a case file. Paths resolve against the file's folder; the scene file need
/// not exist yet ([`case_scene`] checks). Unknown fields are accepted and listed in
/// [`Case::warnings`]. Errors name the case file and the JSON path of what is wrong.
pub fn read_case(path: &Path) -> Result<Case, ImportError> {
    let text = std::fs::read_to_string(path).map_err(|source| ImportError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_case(&text, path)
}

/// Parses case text as if it had been read from `path` (messages name `path`, the scene
/// resolves against its folder). It exists for tests and tools that build cases in memory.
pub fn parse_case(text: &str, path: &Path) -> Result<Case, ImportError> {
    let invalid = |location: &str, message: String| ImportError::Invalid {
        path: path.to_path_buf(),
        location: location.to_string(),
        message,
    };
    let value: Value =
        serde_json::from_str(text).map_err(|e| invalid("top level", e.to_string()))?;
    let Value::Object(top) = &value else {
        return Err(invalid("top level", "a case is a JSON object".to_string()));
    };
    match top.get("format") {
        Some(Value::String(f)) if f == FORMAT => {}
        Some(other) => {
            return Err(invalid(
                "format",
                format!("expected \"{FORMAT}\", found {other}"),
            ))
        }
        None => return Err(invalid("format", format!("missing: expected \"{FORMAT}\""))),
    }
    let raw: RawCase = from_value(value.clone(), path, "")?;
    let mut warnings = Vec::new();
    let mut unknown = |prefix: &str, extra: &BTreeMap<String, Value>| {
        for key in extra.keys() {
            warnings.push(format!(
                "{}: unknown field `{prefix}{key}` ignored",
                path.display()
            ));
        }
    };
    unknown("", &raw.extra);

    let dir = path.parent().unwrap_or(Path::new(""));
    let scene = dir.join(&raw.scene);
    let name = raw.name.clone().unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    if raw.resolution[0] == 0 || raw.resolution[1] == 0 {
        return Err(invalid(
            "resolution",
            format!(
                "width and height must be positive, found {:?}",
                raw.resolution
            ),
        ));
    }

    let camera = match &raw.camera {
        Value::String(s) if s == "file" => CaseCamera::File,
        Value::String(s) if s == "auto" => CaseCamera::Auto,
        Value::Object(_) => {
            let c: RawCamera = from_value(raw.camera.clone(), path, "camera")?;
            unknown("camera.", &c.extra);
            let eye = vec3(c.eye, path, "camera.eye")?;
            let target = vec3(c.target, path, "camera.target")?;
            let up = vec3(c.up, path, "camera.up")?;
            let view = target - eye;
            if view.length() <= 0.0 {
                return Err(invalid(
                    "camera",
                    "eye and target are the same point".into(),
                ));
            }
            if view.normalize().cross(up).length() < 1e-6 {
                return Err(invalid(
                    "camera.up",
                    "up is zero or parallel to the view direction".into(),
                ));
            }
            if let Some(f) = c.focal_length_mm {
                if !(f.is_finite() && f > 0.0) {
                    return Err(invalid(
                        "camera.focal_length_mm",
                        format!("must be positive, found {f}"),
                    ));
                }
            }
            let sensor = c.sensor_height_mm.unwrap_or(DEFAULT_SENSOR_HEIGHT_MM);
            if !(sensor.is_finite() && sensor > 0.0) {
                return Err(invalid(
                    "camera.sensor_height_mm",
                    format!("must be positive, found {sensor}"),
                ));
            }
            let yfov_deg = match (c.yfov_deg, c.focal_length_mm) {
                (Some(y), _) => {
                    if !(y.is_finite() && y > 0.0 && y < 180.0) {
                        return Err(invalid(
                            "camera.yfov_deg",
                            format!("must lie strictly between 0 and 180, found {y}"),
                        ));
                    }
                    y
                }
                (None, Some(f)) => (2.0 * (0.5 * sensor / f).atan()).to_degrees(),
                (None, None) => {
                    return Err(invalid(
                        "camera",
                        "give `yfov_deg` or `focal_length_mm`".into(),
                    ))
                }
            };
            CaseCamera::LookAt {
                eye,
                target,
                up,
                yfov_deg,
                focal_length_mm: c.focal_length_mm,
            }
        }
        other => {
            return Err(invalid(
                "camera",
                format!("expected \"file\", \"auto\" or a camera object, found {other}"),
            ))
        }
    };

    let mut lights = Vec::new();
    for (i, light) in raw.lights.iter().enumerate() {
        let loc = format!("lights[{i}]");
        let kind = light.get("type").and_then(Value::as_str);
        let converted =
            match kind {
                Some("point") => {
                    let l: RawPoint = from_value(light.clone(), path, &loc)?;
                    unknown(&format!("{loc}."), &l.extra);
                    Light::Point {
                        position: vec3(l.position, path, &format!("{loc}.position"))?,
                        power_w: non_negative(l.power_w, path, &format!("{loc}.power_w"))?,
                        color: vec3(l.color, path, &format!("{loc}.color"))?,
                        radius: 0.0,
                        shadows: l.shadows.unwrap_or(true),
                    }
                }
                Some("distant") => {
                    let l: RawDistant = from_value(light.clone(), path, &loc)?;
                    unknown(&format!("{loc}."), &l.extra);
                    Light::Distant {
                        direction: direction(l.direction, path, &format!("{loc}.direction"))?,
                        irradiance: non_negative(l.irradiance, path, &format!("{loc}.irradiance"))?,
                        color: vec3(l.color, path, &format!("{loc}.color"))?,
                        shadows: l.shadows.unwrap_or(true),
                    }
                }
                Some("spot") => {
                    let l: RawSpot = from_value(light.clone(), path, &loc)?;
                    unknown(&format!("{loc}."), &l.extra);
                    let outer = l.outer_deg;
                    let inner = l.inner_deg;
                    if !(outer.is_finite() && outer > 0.0 && outer <= 180.0) {
                        return Err(invalid(
                            &format!("{loc}.outer_deg"),
                            format!("must lie in (0, 180], found {outer}"),
                        ));
                    }
                    if !(inner.is_finite() && inner >= 0.0 && inner <= outer) {
                        return Err(invalid(
                            &format!("{loc}.inner_deg"),
                            format!("must lie in [0, outer_deg = {outer}], found {inner}"),
                        ));
                    }
                    Light::Spot {
                        position: vec3(l.position, path, &format!("{loc}.position"))?,
                        direction: direction(l.direction, path, &format!("{loc}.direction"))?,
                        power_w: non_negative(l.power_w, path, &format!("{loc}.power_w"))?,
                        outer_deg: outer,
                        inner_deg: inner,
                        color: vec3(l.color, path, &format!("{loc}.color"))?,
                        radius: 0.0,
                        shadows: l.shadows.unwrap_or(true),
                    }
                }
                // Area and dome lights are written as the scene format writes them.
                Some("sphere" | "rect" | "disk" | "dome") => {
                    crate::native::read_light(light, path, &loc)?
                }
                Some(other) => {
                    return Err(invalid(
                        &format!("{loc}.type"),
                        format!(
                        "unknown light type \"{other}\": expected point, distant, spot, sphere, \
                         rect, disk or dome"
                    ),
                    ))
                }
                None => return Err(invalid(
                    &format!("{loc}.type"),
                    "missing: expected \"point\", \"distant\", \"spot\", \"sphere\", \"rect\", \
                     \"disk\" or \"dome\""
                        .into(),
                )),
            };
        lights.push(converted);
    }

    let materials = match raw.materials.as_deref() {
        None | Some("file") => CaseMaterials::File,
        Some("diffuse") => CaseMaterials::Diffuse,
        Some(other) => {
            return Err(invalid(
                "materials",
                format!("expected \"file\" or \"diffuse\", found \"{other}\""),
            ))
        }
    };
    let background = match raw.background {
        None => [0.0; 3],
        Some(b) => vec3(b, path, "background")?.to_array(),
    };
    if let Some(f) = raw.frame {
        if !f.is_finite() {
            return Err(invalid("frame", format!("must be finite, found {f}")));
        }
    }
    let motion_blur = match &raw.motion_blur {
        None => None,
        Some(m) => {
            unknown("motion_blur.", &m.extra);
            let position = match m.position.as_deref() {
                None | Some("center") => ShutterPosition::Center,
                Some("start") => ShutterPosition::Start,
                Some("end") => ShutterPosition::End,
                Some(other) => {
                    return Err(invalid(
                        "motion_blur.position",
                        format!("expected \"start\", \"center\" or \"end\", found \"{other}\""),
                    ))
                }
            };
            Some(MotionBlur {
                shutter_frames: non_negative(m.shutter, path, "motion_blur.shutter")?,
                position,
            })
        }
    };
    let depth_of_field = match &raw.depth_of_field {
        None => None,
        Some(d) => {
            unknown("depth_of_field.", &d.extra);
            Some(DepthOfField {
                fstop: positive(d.fstop, path, "depth_of_field.fstop")?,
                focus_distance: positive(d.focus_distance, path, "depth_of_field.focus_distance")?,
            })
        }
    };
    let turntable = match &raw.turntable {
        None => None,
        Some(t) => {
            unknown("turntable.", &t.extra);
            if t.frames == 0 {
                return Err(invalid(
                    "turntable.frames",
                    "must be positive, found 0".into(),
                ));
            }
            Some(Turntable { frames: t.frames })
        }
    };
    let subdivision = match raw.subdivision.as_deref() {
        None | Some("auto") => Subdivision::Auto,
        Some("off") => Subdivision::Off,
        Some("catmullClark") => Subdivision::CatmullClark,
        Some(other) => {
            return Err(invalid(
                "subdivision",
                format!("expected \"auto\", \"off\" or \"catmullClark\", found \"{other}\""),
            ))
        }
    };
    let filter = match raw.filter.as_deref() {
        Some("box") => CaseFilter::Box,
        None | Some("blackman-harris") | Some("blackman_harris") | Some("blackmanHarris") => {
            CaseFilter::BlackmanHarris
        }
        Some(other) => {
            warnings.push(format!(
                "{}: filter \"{other}\" is not known: Blackman-Harris 1.5 px is used",
                path.display()
            ));
            CaseFilter::BlackmanHarris
        }
    };
    let tolerance = match &raw.tolerance {
        None => Tolerance::default(),
        Some(t) => {
            let mut unknown_here = Vec::new();
            for key in t.extra.keys() {
                unknown_here.push(format!(
                    "{}: unknown field `tolerance.{key}` ignored",
                    path.display()
                ));
            }
            warnings.extend(unknown_here);
            Tolerance {
                flip_mean: t
                    .flip_mean
                    .map(|v| non_negative(v, path, "tolerance.flip_mean"))
                    .transpose()?,
                psnr_db: t
                    .psnr_db
                    .map(|v| finite(v, path, "tolerance.psnr_db"))
                    .transpose()?,
            }
        }
    };

    let fails_until = match &raw.expect {
        None => Vec::new(),
        Some(e) => {
            for key in e.extra.keys() {
                warnings.push(format!(
                    "{}: unknown field `expect.{key}` ignored",
                    path.display()
                ));
            }
            if let Some(i) = e.fails_until.iter().position(|f| f.trim().is_empty()) {
                return Err(invalid(
                    &format!("expect.fails_until[{i}]"),
                    "a feature name must not be empty".into(),
                ));
            }
            e.fails_until.clone()
        }
    };

    Ok(Case {
        path: path.to_path_buf(),
        name,
        scene,
        resolution: raw.resolution,
        camera,
        lights,
        file_lights: raw.file_lights.unwrap_or(true),
        materials,
        background,
        frame: raw.frame,
        motion_blur,
        depth_of_field,
        turntable,
        subdivision,
        filter,
        bounces: raw.bounces.unwrap_or(0),
        reference_samples: raw.reference_samples,
        tolerance,
        fails_until,
        warnings,
    })
}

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
    let invalid = |location: &str, message: String| ImportError::Invalid {
        path: case.path.clone(),
        location: location.to_string(),
        message,
    };
    if !case.scene.is_file() {
        return Err(invalid(
            "scene",
            format!("{}: no such file", case.scene.display()),
        ));
    }
    let is_gltf = matches!(
        case.scene
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .as_deref(),
        Some("gltf" | "glb")
    );
    let time = case.time();
    let mut warnings = Vec::new();
    let options = LoadOptions {
        time: is_gltf.then_some(time),
        subdivision: case.subdivision,
        ..LoadOptions::default()
    };
    if !is_gltf && case.frame.is_some_and(|f| f != 1.0) {
        warnings.push(format!(
            "{}: frame {} applies to glTF scenes only: the scene is read as it is",
            case.path.display(),
            case.frame_number()
        ));
    }
    let (mut scene, loader_warnings) = load_scene_with(&case.scene, &options)?;
    warnings.extend(loader_warnings);

    // Whether the reader made up the camera and lights because the file has none (OBJ and
    // patch files always; glTF without cameras or lights).
    let bound = defaults::world_bound(&scene.objects);
    let default_aspect_camera = {
        let (min, max) = bound.unwrap_or((Vec3::ZERO, Vec3::ZERO));
        defaults::auto_camera(min, max, defaults::DEFAULT_ASPECT)
    };
    let camera_is_made_up = scene.camera.projection == default_aspect_camera.projection
        && scene.camera.camera_to_world.first().map(|s| s.value)
            == default_aspect_camera
                .camera_to_world
                .first()
                .map(|s| s.value);
    let lights_are_made_up = scene.lights == defaults::default_lights();

    scene.options.resolution = case.resolution;
    scene.options.background = case.background;
    scene.options.pixel_filter = case.filter.pixel_filter();
    let aspect = case.resolution[0] as f32 / case.resolution[1] as f32;

    // The camera, and the point a turntable orbits.
    let (mut camera, pivot) = match case.camera {
        CaseCamera::LookAt {
            eye,
            target,
            up,
            yfov_deg,
            focal_length_mm,
        } => {
            let distance = (eye - target).length();
            let mut far = 1e4 * distance;
            if let Some((min, max)) = bound {
                // Far enough for the whole bounding sphere from any turntable position.
                let c = 0.5 * (min + max);
                let r = 0.5 * (max - min).length();
                let reach = 2.0 * (distance + (target - c).length() + r);
                if reach.is_finite() {
                    far = far.max(reach);
                }
            }
            let camera = Camera {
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
            };
            (camera, target)
        }
        CaseCamera::Auto => {
            if bound.is_none() {
                warnings.push(format!(
                    "{}: camera \"auto\": the scene has no geometry to frame",
                    case.path.display()
                ));
            }
            let (min, max) = bound.unwrap_or((Vec3::ZERO, Vec3::ZERO));
            (defaults::auto_camera(min, max, aspect), 0.5 * (min + max))
        }
        CaseCamera::File => {
            let (min, max) = bound.unwrap_or((Vec3::ZERO, Vec3::ZERO));
            if camera_is_made_up {
                warnings.push(format!(
                    "{}: camera \"file\": the scene has no camera, so it is framed by the \
                     \"auto\" rule",
                    case.path.display()
                ));
                (defaults::auto_camera(min, max, aspect), 0.5 * (min + max))
            } else {
                if case.turntable.is_some() {
                    warnings.push(format!(
                        "{}: turntable with camera \"file\": the camera orbits the vertical \
                         axis through the centre of the scene's bounding box",
                        case.path.display()
                    ));
                }
                (scene.camera.clone(), 0.5 * (min + max))
            }
        }
    };

    if case.turntable.is_some() {
        let angle = case.turntable_angle();
        let orbit = Mat4::from_translation(pivot)
            * Mat4::from_rotation_y(angle)
            * Mat4::from_translation(-pivot);
        for sample in &mut camera.camera_to_world {
            sample.value = orbit * sample.value;
        }
    }
    // One still sample sits at the frame's time, like the rest of the scene.
    if camera.camera_to_world.len() == 1 {
        camera.camera_to_world[0].time = time;
    }

    camera.shutter = case.shutter();
    if let Some(m) = case.motion_blur {
        warnings.push(format!(
            "{}: motion blur (shutter {} frames, {:?}) is carried into the camera but not \
             rendered yet",
            case.path.display(),
            m.shutter_frames,
            m.position
        ));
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
        warnings.push(format!(
            "{}: depth of field (f/{}, focus {} m) is carried into the camera but not rendered \
             yet",
            case.path.display(),
            dof.fstop,
            dof.focus_distance
        ));
    }
    scene.camera = camera;

    if !case.file_lights || lights_are_made_up {
        scene.lights.clear();
    }
    scene.lights.extend(case.lights.iter().cloned());

    if case.materials == CaseMaterials::Diffuse {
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

    if case.bounces > 0 {
        warnings.push(format!(
            "{}: bounces {}: this renderer lights directly only",
            case.path.display(),
            case.bounces
        ));
    }
    Ok((scene, warnings))
}

/// Deserialises a JSON value, naming `prefix` + the JSON path of an error.
fn from_value<T: DeserializeOwned>(
    value: Value,
    path: &Path,
    prefix: &str,
) -> Result<T, ImportError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let inner = e.path().to_string();
        let location = match (prefix.is_empty(), inner == ".") {
            (true, true) => "top level".to_string(),
            (true, false) => inner,
            (false, true) => prefix.to_string(),
            (false, false) if inner.starts_with('[') => format!("{prefix}{inner}"),
            (false, false) => format!("{prefix}.{inner}"),
        };
        ImportError::Invalid {
            path: path.to_path_buf(),
            location,
            message: e.into_inner().to_string(),
        }
    })
}

fn vec3(v: [f32; 3], path: &Path, location: &str) -> Result<Vec3, ImportError> {
    let v = Vec3::from_array(v);
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ImportError::Invalid {
            path: path.to_path_buf(),
            location: location.to_string(),
            message: format!("must be finite, found {v}"),
        })
    }
}

fn direction(v: [f32; 3], path: &Path, location: &str) -> Result<Vec3, ImportError> {
    let v = vec3(v, path, location)?;
    v.try_normalize().ok_or_else(|| ImportError::Invalid {
        path: path.to_path_buf(),
        location: location.to_string(),
        message: "a direction must not be zero".to_string(),
    })
}

fn finite(v: f32, path: &Path, location: &str) -> Result<f32, ImportError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ImportError::Invalid {
            path: path.to_path_buf(),
            location: location.to_string(),
            message: format!("must be finite, found {v}"),
        })
    }
}

fn non_negative(v: f32, path: &Path, location: &str) -> Result<f32, ImportError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(ImportError::Invalid {
            path: path.to_path_buf(),
            location: location.to_string(),
            message: format!("must be finite and not negative, found {v}"),
        })
    }
}

fn positive(v: f32, path: &Path, location: &str) -> Result<f32, ImportError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ImportError::Invalid {
            path: path.to_path_buf(),
            location: location.to_string(),
            message: format!("must be finite and positive, found {v}"),
        })
    }
}
