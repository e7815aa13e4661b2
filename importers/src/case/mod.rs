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
//! `frame` and `motion_blur` apply to every kind of scene: the scene is read at the frame (or
//! sampled over the shutter) on its own time line, and the camera's shutter is set to match
//! (see [`case_scene`]); `depth_of_field` becomes the [`Camera`](crate::scene::Camera)'s thin
//! lens. Fields read but not rendered yet: `bounces` above 0 (direct lighting only; a warning
//! from [`case_scene`]), and the base-colour texture of `materials: "diffuse"` (textures are
//! not read).
//!
//! The reader is split by concern: `raw` mirrors the JSON, `parse` checks it into a [`Case`],
//! `apply` applies a case to its scene.

mod apply;
mod parse;
mod raw;

pub use apply::case_scene;
pub use parse::parse_case;

use crate::scene::time::{frame_to_seconds, frames_to_seconds};
use crate::scene::{FilterKind, Light, PixelFilter};
pub use crate::subdivision::Subdivision;
use crate::ImportError;
use glam::Vec3;
use std::path::{Path, PathBuf};

/// The value of `format` this reader accepts.
pub const FORMAT: &str = "reyes-case/1";

/// Film height in millimetres that turns `yfov_deg` into a focal length (and the default of
/// `sensor_height_mm`): the description's own convention.
pub use crate::scene::DEFAULT_FILM_HEIGHT_MM as DEFAULT_SENSOR_HEIGHT_MM;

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
    /// Which glTF animation plays; `None` means the first (index 0).
    pub animation: Option<CaseAnimation>,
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
    ///
    /// [`defaults::auto_camera`]: crate::defaults::auto_camera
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

/// A case's `animation`: which of a glTF file's animations plays (the others move nothing).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CaseAnimation {
    /// Index into the file's `animations`.
    Index(usize),
    /// The animation's `name` (`animation<i>` for one without a name, as `reyes info` lists
    /// them).
    Name(String),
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
    /// When the shutter opens and closes, in frames from the frame's instant (the case's
    /// `shutter` length placed by its `position`: `[0, s]` at the start, `[−s/2, s/2]` centred,
    /// `[−s, 0]` at the end; or any interval `--shutter` gives).
    pub offsets: [f32; 2],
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
        frame_to_seconds(self.frame_number())
    }

    /// Shutter open and close in frames relative to the frame: the `motion_blur` offsets (the
    /// case's length placed by its `position`, or the interval `--shutter` gave), `[0, 0]`
    /// without motion blur. It exists because the
    /// case gives the shutter in frames and each kind of scene turns frames into its own time
    /// (a USD frame is one time code).
    pub fn shutter_offsets(&self) -> [f32; 2] {
        self.motion_blur.map_or([0.0, 0.0], |m| m.offsets)
    }

    /// Shutter open and close as (fractional) frames: the frame plus
    /// [`Case::shutter_offsets`]. The turntable's angle is a function of these.
    pub fn shutter_frames(&self) -> [f32; 2] {
        let f = self.frame_number();
        self.shutter_offsets().map(|o| f + o)
    }

    /// Shutter open and close in seconds around [`Case::time`] at 24 frames per second (the
    /// time of glTF, native, OBJ and patch scenes): `[t, t]` without motion blur.
    pub fn shutter(&self) -> [f32; 2] {
        let t = self.time();
        self.shutter_offsets().map(|o| t + frames_to_seconds(o))
    }

    /// The turntable angle of the frame in radians, 2π·(frame − 1)/frames (0 without a
    /// turntable); positive turns +Z towards +X about +Y.
    pub fn turntable_angle(&self) -> f32 {
        self.turntable_angle_at(self.frame_number())
    }

    /// The turntable angle at a (fractional) frame, 2π·(frame − 1)/frames (0 without a
    /// turntable): the orbit sampled over a shutter turns at the same rate as from frame to
    /// frame.
    pub fn turntable_angle_at(&self, frame: f32) -> f32 {
        match self.turntable {
            None => 0.0,
            Some(Turntable { frames }) => crate::turntable::angle_at(frames, frame),
        }
    }
}

/// Reads and checks a case file. Paths resolve against the file's folder; the scene file need
/// not exist yet ([`case_scene`] checks). Unknown fields are accepted and listed in
/// [`Case::warnings`]. Errors name the case file and the JSON path of what is wrong.
pub fn read_case(path: &Path) -> Result<Case, ImportError> {
    let text = crate::files::read_text_lossy(path, crate::files::Kind::Text)?;
    parse_case(&text, path)
}
