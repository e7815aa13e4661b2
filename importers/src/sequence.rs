//! A scene file read once and posed at any number of frames: what `reyes render --frames` and
//! `reyes turntable` read through, and what [`crate::load_scene_with`] is for one frame.
//!
//! [`Sequence::open`] reads what does not change from frame to frame (a glTF file's JSON and
//! buffers, a native scene with its buffers and includes, an OBJ or patch file) and
//! [`Sequence::scene_at`] evaluates one frame: a glTF file's animation, skins and morphs at the
//! frame's time or over its shutter; a native scene's shutter moved to the frame (its time
//! samples are on one time line, frame f at (f − 1)/24 s); OBJ and patch files have nothing
//! that moves. A USD stage is converted at each frame by the usd-core helper.
//!
//! [`Sequence::frame_range`] is a file's own range, for `--frames all`: the played glTF
//! animations' keys at 24 frames per second, a USD stage's start and end time codes, a native
//! scene's time samples.

use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};

use crate::gltf::{GltfFile, GltfOptions};
use crate::scene::limits::Cost;
use crate::scene::time::seconds_to_frame;
use crate::scene::SceneDescription;
use crate::usd_cache::{self, Refresh, UsdCache};
use crate::{motion, native, obj, patches, subdivision, usd, ImportError, LoadOptions};

/// When a frame is, as [`LoadOptions`] gives it: the time, the frame number as given and the
/// shutter in seconds (see the fields of [`LoadOptions`] of the same names).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameTime {
    /// The time in seconds at which glTF animation is evaluated without a shutter.
    pub time: Option<f32>,
    /// The frame as given (a USD time code; a native scene's frame).
    pub frame: Option<f64>,
    /// The shutter, `[open, close]` in seconds on the scene's time line.
    pub shutter: Option<[f32; 2]>,
}

impl FrameTime {
    /// The time fields of `options`.
    pub fn of(options: &LoadOptions) -> FrameTime {
        FrameTime {
            time: options.time,
            frame: options.frame,
            shutter: options.shutter,
        }
    }
}

/// What a sequence holds of its file between frames.
enum Source {
    /// A glTF file, parsed once, and the indices of the animations it plays.
    Gltf(Box<GltfFile>, Vec<usize>),
    /// A native scene, read once: every frame is it with the shutter at that frame; whether
    /// the file gives its own shutter.
    Native(SceneDescription, bool),
    /// An OBJ or patch file: the same scene at every frame.
    Still(SceneDescription),
    /// A USD stage, converted a batch of frames at a time.
    Usd(UsdFrames),
}

/// The converter's jobs for `frames`: each one's time code and shutter in seconds (none when
/// `in_frames`: the options give the shutter in frames from each frame).
fn usd_jobs(frames: &[FrameTime], in_frames: bool) -> Vec<usd::UsdJob> {
    frames
        .iter()
        .map(|t| usd::UsdJob {
            frame: t.frame,
            shutter_seconds: t.shutter.filter(|_| !in_frames).map(|s| s.map(f64::from)),
        })
        .collect()
}

/// Most frames of a USD sequence converted in one run of the converter (which opens the stage
/// once per run): bounds the converted scenes held at once.
pub const USD_BATCH: usize = 8;

/// A USD sequence's frames: those [`Sequence::plan`] announced, the converted ones not yet
/// taken, and the stage's playback rate once a frame is converted.
#[derive(Default)]
struct UsdFrames {
    planned: RefCell<Vec<FrameTime>>,
    converted: RefCell<Vec<(FrameTime, SceneDescription, Vec<String>)>>,
    frames_per_second: Cell<Option<f64>>,
}

/// A scene file opened for posing at any frame.
pub struct Sequence {
    path: PathBuf,
    options: LoadOptions,
    source: Source,
}

impl Sequence {
    /// Reads `path` with the choices of `options` that hold for every frame (scene, camera,
    /// animation, up axis, scale, subdivision; its time fields are ignored here), choosing the
    /// reader from the file as [`crate::load_scene`] says. The warnings are about options that
    /// do not apply to the format and what the file holds that cannot be used.
    pub fn open(
        path: &Path,
        options: &LoadOptions,
    ) -> Result<(Sequence, Vec<String>), ImportError> {
        crate::files::refuse_folder(path)?;
        if let Some(shutter) = options.shutter {
            motion::check_shutter(shutter, path, "options.shutter")?;
        }
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        let mut warnings = ignored_options(path, ext.as_deref(), options);
        let unrecognised = || ImportError::Invalid {
            path: path.to_path_buf(),
            location: "file format".to_string(),
            message: "the format is not recognised: expected a native scene (.json), a patch \
                      file (.bpt) or a Newell teaset index file (no extension)"
                .to_string(),
        };
        let source = match ext.as_deref() {
            Some("json") => {
                let (scene, own_shutter) =
                    native::read_with_own_shutter(path, options.references, options.budget)?;
                Source::Native(scene, own_shutter)
            }
            Some("bpt") => Source::Still(patches::patch_scene(patches::read_bpt(path)?, path)),
            Some("gltf" | "glb") => {
                let file = GltfFile::open_with(path, options.references)?;
                let played = file.played_animations(options.animation.as_ref())?;
                Source::Gltf(Box::new(file), played)
            }
            Some("obj") => {
                let obj_options = obj::ObjOptions {
                    up_z: options.up_z,
                    scale: options.scale.unwrap_or(1.0),
                    references: options.references,
                };
                let (scene, more) = obj::read_with(path, &obj_options)?;
                warnings.splice(0..0, more);
                Source::Still(scene)
            }
            Some("usd" | "usda" | "usdc" | "usdz") => Source::Usd(UsdFrames::default()),
            Some(_) => return Err(unrecognised()),
            None => {
                let text = match patches::read_text(path) {
                    Ok(text) => text,
                    Err(ImportError::Invalid { .. }) => return Err(unrecognised()),
                    Err(e) => return Err(e),
                };
                if !patches::looks_like_teaset(&text) {
                    return Err(unrecognised());
                }
                Source::Still(patches::patch_scene(
                    patches::parse_teaset(&text, path)?,
                    path,
                ))
            }
        };
        let sequence = Sequence {
            path: path.to_path_buf(),
            options: options.clone(),
            source,
        };
        Ok((sequence, warnings))
    }

    /// The file read.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The scene at `when`, with what posing it found to warn about. glTF: evaluated at
    /// `when.time` or over `when.shutter`. USD: converted at `when.frame` (a time code) over
    /// the shutter. Native scenes: a shutter the file gives is frame 1's (time 0), so at time
    /// t it opens and closes t later; where the file gives none, `when.shutter` is the
    /// camera's (else the instant `when.time`). OBJ and patch files: the camera's
    /// shutter is `when.shutter`. Subdivision is applied as the options say.
    pub fn scene_at(
        &self,
        when: &FrameTime,
    ) -> Result<(SceneDescription, Vec<String>), ImportError> {
        if let Some(shutter) = when.shutter {
            motion::check_shutter(shutter, &self.path, "options.shutter")?;
        }
        let (mut scene, mut warnings) = match &self.source {
            Source::Gltf(file, _) => file.read(&GltfOptions {
                scene: self.options.scene,
                camera: self.options.camera.clone(),
                times: when.time.into_iter().collect(),
                animation: self.options.animation.clone(),
                shutter: when.shutter,
                references: self.options.references,
                budget: self.options.budget,
            })?,
            Source::Native(scene, own_shutter) => {
                let mut scene = scene.clone();
                let shift = when.time.unwrap_or(0.0);
                scene.camera.shutter = match when.shutter {
                    Some(shutter) if !own_shutter => shutter,
                    _ => scene.camera.shutter.map(|t| t + shift),
                };
                (scene, Vec::new())
            }
            Source::Still(scene) => {
                let mut scene = scene.clone();
                if let Some(shutter) = when.shutter {
                    scene.camera.shutter = shutter;
                }
                (scene, Vec::new())
            }
            Source::Usd(frames) => self.usd_frame(frames, when)?,
        };
        subdivision::apply(&mut scene, self.options.subdivision, &mut warnings);
        self.options
            .budget
            .check(Cost::of_scene(&scene))
            .map_err(|message| ImportError::Invalid {
                path: self.path.clone(),
                location: "objects".to_string(),
                message,
            })?;
        Ok((scene, warnings))
    }

    /// Announces the frames about to be asked for, in order, so that a USD stage is converted
    /// [`USD_BATCH`] frames per run of the converter rather than one (other formats need no
    /// notice). Frames asked for without notice are converted alone.
    pub fn plan(&self, frames: &[FrameTime]) {
        if let Source::Usd(usd) = &self.source {
            *usd.planned.borrow_mut() = frames.to_vec();
        }
    }

    /// A USD frame: converted earlier in its batch, else converted now with the planned frames
    /// that follow it.
    fn usd_frame(
        &self,
        frames: &UsdFrames,
        when: &FrameTime,
    ) -> Result<(SceneDescription, Vec<String>), ImportError> {
        let mut converted = frames.converted.borrow_mut();
        if let Some(i) = converted.iter().position(|(t, _, _)| t == when) {
            let (_, scene, warnings) = converted.swap_remove(i);
            return Ok((scene, warnings));
        }
        let planned = frames.planned.borrow();
        let next = planned.iter().position(|t| t == when).map_or(0, |i| i + 1);
        let batch: Vec<FrameTime> = std::iter::once(*when)
            .chain(planned.iter().skip(next).take(USD_BATCH - 1).copied())
            .collect();
        let options = self.usd_options();
        let jobs = usd_jobs(&batch, self.options.usd_shutter_frames.is_some());
        let cache = self.options.usd_cache.as_deref();
        let mut scenes = usd_cache::read_batch(cache, &self.path, &options, &jobs)?.into_iter();
        let (scene, report) = scenes.next().expect("one scene per job");
        frames.frames_per_second.set(Some(report.frames_per_second));
        *converted = batch[1..]
            .iter()
            .zip(scenes)
            .map(|(t, (scene, report))| (*t, scene, report.warnings))
            .collect();
        Ok((scene, report.warnings))
    }

    /// The playback rate the file gives, once a frame has been posed: a USD stage's
    /// framesPerSecond (USD's 24 where it is not authored), when it is above 0 and at most
    /// 1000 as `--video-fps` must be. `None` for the other formats, which have none, and
    /// before any frame.
    pub fn frames_per_second(&self) -> Option<f64> {
        match &self.source {
            Source::Usd(frames) => frames
                .frames_per_second
                .get()
                .filter(|fps| *fps > 0.0 && *fps <= 1000.0),
            _ => None,
        }
    }

    /// The converter's options for this sequence's USD stage.
    fn usd_options(&self) -> usd::UsdOptions {
        usd::UsdOptions {
            frame: None,
            camera: self.options.camera.as_ref().map(usd::camera_arg),
            shutter: self.options.usd_shutter_frames.map(|s| s.map(f64::from)),
            max_objects: Some(self.options.budget.max_objects),
        }
    }

    /// Converts the USD stage afresh at every one of `frames` into the folder
    /// [`LoadOptions::usd_cache`] names, [`USD_BATCH`] frames per run of the converter, and
    /// renders nothing (`reyes render --convert-only`): later renders of these frames with the
    /// same cache read them without converting. `converted` is told how many frames are done
    /// after each batch. The frames' warnings are returned, each once.
    pub fn convert_frames(
        &self,
        frames: &[FrameTime],
        converted: &mut dyn FnMut(usize),
    ) -> Result<Vec<String>, ImportError> {
        let refuse = |message: &str| ImportError::Invalid {
            path: self.path.clone(),
            location: "options".to_string(),
            message: message.to_string(),
        };
        if !matches!(self.source, Source::Usd(_)) {
            return Err(refuse("converting frames ahead applies to USD stages only"));
        }
        let Some(dir) = &self.options.usd_cache else {
            return Err(refuse(
                "converting frames ahead needs a folder to keep them in",
            ));
        };
        let cache = UsdCache::new(dir);
        let options = self.usd_options();
        let mut warnings: Vec<String> = Vec::new();
        let mut done = 0;
        for batch in frames.chunks(USD_BATCH) {
            let scenes = cache.read_batch(
                &self.path,
                &options,
                &usd_jobs(batch, self.options.usd_shutter_frames.is_some()),
                Refresh::All,
            )?;
            for (_, report) in scenes {
                for w in report.warnings {
                    if !warnings.contains(&w) {
                        warnings.push(w);
                    }
                }
            }
            done += batch.len();
            converted(done);
        }
        Ok(warnings)
    }

    /// The file's own frame range, first and last, for `--frames all`: glTF, the played
    /// animations' key times at 24 frames per second (frame 1 at 0 s), rounded outwards; USD,
    /// the stage's start and end time codes; native scenes, the times of their camera's,
    /// objects' and deformations' samples. `None` when the file has no time line (OBJ, patch
    /// files, a scene where nothing is sampled in time).
    pub fn frame_range(&self) -> Result<Option<(i32, i32)>, ImportError> {
        let to_frames = |first: f32, last: f32| {
            let f = |t: f32, round: fn(f32) -> f32| round(seconds_to_frame(t)) as i32;
            (f(first, f32::floor), f(last, f32::ceil))
        };
        Ok(match &self.source {
            Source::Gltf(file, played) => {
                let ranges = file.animation_ranges()?;
                played
                    .iter()
                    .filter_map(|&i| ranges.get(i))
                    .map(|(_, start, end)| (*start, *end))
                    .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
                    .map(|(a, b)| to_frames(a, b))
            }
            Source::Native(scene, _) => {
                let times: Vec<f32> = scene
                    .camera
                    .camera_to_world
                    .iter()
                    .map(|s| s.time)
                    .chain(scene.objects.iter().flat_map(|o| {
                        let rigid = o.object_to_world.iter().map(|s| s.time);
                        rigid.chain(o.deformation.iter().map(|s| s.time))
                    }))
                    .collect();
                let first = times.iter().copied().reduce(f32::min);
                let last = times.iter().copied().reduce(f32::max);
                match (first, last) {
                    (Some(a), Some(b)) if b > a => Some(to_frames(a, b)),
                    _ => None,
                }
            }
            Source::Still(_) => None,
            Source::Usd(_) => {
                let report = usd::stage_range(&self.path)?;
                report.map(|(a, b)| (a.ceil() as i32, b.floor() as i32))
            }
        })
    }
}

/// The warnings for options that do not apply to the file's format (`ext`, lower case).
fn ignored_options(path: &Path, ext: Option<&str>, options: &LoadOptions) -> Vec<String> {
    let is_gltf = matches!(ext, Some("gltf" | "glb"));
    let is_usd = usd::is_usd(path);
    let is_native = ext == Some("json");
    let mut ignored = Vec::new();
    if !is_gltf && options.scene.is_some() {
        ignored.push("--scene applies to glTF files only: ignored".to_string());
    }
    if !is_gltf && options.animation.is_some() {
        ignored.push("--animation applies to glTF files only: ignored".to_string());
    }
    if !is_usd && options.usd_cache.is_some() {
        ignored.push("--usd-cache applies to USD stages only: ignored".to_string());
    }
    if !is_gltf && !is_usd && options.camera.is_some() {
        ignored.push("--camera applies to glTF and USD files only: ignored".to_string());
    }
    if !is_gltf && !is_usd && !is_native && options.time.is_some() {
        ignored.push(
            "--frame applies to glTF, USD and native scenes only (nothing in this file moves): \
             ignored"
                .to_string(),
        );
    }
    if ext != Some("obj") && (options.up_z || options.scale.is_some()) {
        ignored.push("--up and --scale apply to OBJ files only: ignored".to_string());
    }
    ignored
}
