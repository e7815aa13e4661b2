//! Readers that turn files into a [`scene::SceneDescription`].
//!
//! Every reader returns the same plain-data scene description, so the renderer knows nothing of
//! file formats. Errors name the file and, for structured formats, where in it the problem is.
//!
//! [`load_scene`] is the one entry point: it picks the reader from the file.

#![warn(missing_docs)]

pub mod case;
pub mod defaults;
pub mod error;
pub mod files;
pub mod gltf;
pub mod motion;
pub mod native;
pub mod obj;
pub mod patches;
pub mod sequence;
pub mod subdivision;
pub mod turntable;
pub mod usd;
pub mod usd_cache;

pub use error::ImportError;
/// The scene description every reader produces (the `reyes-scene` crate).
pub use reyes_scene as scene;

use scene::SceneDescription;
use std::path::Path;

/// Loads any supported scene file, choosing the reader from the file: `.json` is the native
/// format ([`native`]), `.gltf`/`.glb` glTF 2.0 ([`gltf`]), `.obj` Wavefront OBJ with its MTL
/// files ([`obj`]), `.bpt` a Bezier patch file and an extension-less file in Newell's teaset
/// index format a teaset file ([`patches`]; both framed by [`patches::patch_scene`]), `.usd`,
/// `.usda`, `.usdc` and `.usdz` a USD stage through the usd-core helper ([`usd`]); anything
/// else is an [`ImportError::Invalid`]. It exists so the
/// renderer and tools need one call whatever the file is.
pub fn load_scene(path: &Path) -> Result<SceneDescription, ImportError> {
    load_scene_with_warnings(path).map(|(scene, _)| scene)
}

/// As [`load_scene`], with the warnings the reader gave about what it skipped or could not use
/// (glTF textures, OBJ maps, a missing MTL file, ...), for the command line to print.
pub fn load_scene_with_warnings(
    path: &Path,
) -> Result<(SceneDescription, Vec<String>), ImportError> {
    load_scene_with(path, &LoadOptions::default())
}

/// Choices an asset file leaves open, as the command line names them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoadOptions {
    /// glTF: the index of the scene to read (`--scene`); default: the file's default scene.
    pub scene: Option<usize>,
    /// glTF: the camera to look through (`--camera`, by name or index); default: the first one.
    pub camera: Option<gltf::CameraChoice>,
    /// glTF: the animation to play, by index or name (`--animation`, a case's `animation`);
    /// default: the first, as Blender's importer plays it (the others become muted tracks).
    pub animation: Option<gltf::AnimationChoice>,
    /// OBJ: the file is Z-up (`--up z`); default: Y-up.
    pub up_z: bool,
    /// OBJ: file units to metres (`--scale`); default 1.
    pub scale: Option<f32>,
    /// glTF: the time in seconds at which animations, skins and morph targets are evaluated
    /// (`--frame`) when no [`shutter`](LoadOptions::shutter) is given; default 0.
    pub time: Option<f32>,
    /// Which meshes are Catmull-Clark cages (`--subdivide`, a case's `subdivision`); default
    /// as the file says.
    pub subdivision: subdivision::Subdivision,
    /// USD: the time code to convert (`--frame` as given); default: the stage's start, or
    /// with a shutter the time code of its open.
    pub frame: Option<f64>,
    /// The shutter, `[open, close]` in seconds on the scene's own time line (open ≤ close),
    /// for motion blur; default: none (the camera's shutter as the file gives it, else
    /// `[0, 0]`). It exists so that every reader samples motion over the interval the renderer
    /// will blur:
    /// - glTF: the scene is evaluated at the shutter's ends, at every key of the played
    ///   animations inside it, and every 1/8 of it while a rotation is animated inside
    ///   ([`motion::shutter_times`]); [`time`](LoadOptions::time) is not used; skins and
    ///   morphs are posed at the ends and at the keys inside of the channels that change
    ///   their shape (deformation samples).
    /// - USD: seconds are time codes / the stage's timeCodesPerSecond; the converter samples
    ///   transforms, and mesh points and normals, at the shutter's ends and their authored
    ///   samples between (`transform_samples` and `point_samples`).
    /// - Native scenes: the camera's shutter when the file gives none (their
    ///   `transform_samples` are the file's).
    /// - OBJ and patch files: the camera's shutter only (nothing moves).
    ///
    /// The loaded camera's `shutter` is this interval in every case.
    pub shutter: Option<[f32; 2]>,
    /// USD: the shutter in frames from the frame (`--shutter`), which the converter takes as
    /// time codes from the frame's time code (the stage's own rate then makes them seconds);
    /// it replaces every frame's `shutter` in seconds, whose 24 frames per second from frame 1
    /// are glTF's time line, not a stage's. Default: none.
    pub usd_shutter_frames: Option<[f32; 2]>,
    /// glTF and OBJ: whether the files an asset names (buffers, images, MTL libraries, texture
    /// maps) may lie outside its folder tree (`--allow-external-files`); default: they may
    /// not ([`files::confine`]).
    pub references: files::References,
    /// The work the scene may expand to: primitives and triangles, checked while includes,
    /// glTF node instances and meshes are expanded (`--max-primitives`, `--max-triangles`).
    pub budget: scene::limits::Budget,
    /// USD: a folder where converted frames are kept and found again (`--usd-cache`,
    /// [`usd_cache`]), so that a stage is converted once for many renders; default: none
    /// (every frame converted in a temporary folder).
    pub usd_cache: Option<std::path::PathBuf>,
}

/// As [`load_scene_with_warnings`], with the choices of `options`. An option that does not
/// apply to the file's format is reported as a warning. It is [`sequence::Sequence::open`]
/// then [`sequence::Sequence::scene_at`] the time `options` give, so a frame of a sequence is
/// the scene this call gives for that frame.
pub fn load_scene_with(
    path: &Path,
    options: &LoadOptions,
) -> Result<(SceneDescription, Vec<String>), ImportError> {
    let (sequence, mut warnings) = sequence::Sequence::open(path, options)?;
    let (scene, more) = sequence.scene_at(&sequence::FrameTime::of(options))?;
    warnings.extend(more);
    Ok((scene, warnings))
}

/// Parses native-format scene text (`"format": "reyes-scene/1"`) as if it had been read from
/// `path`: messages name `path` and relative paths resolve against its folder. It exists for
/// tests and for tools that build scenes in memory.
pub fn load_scene_str(text: &str, path: &Path) -> Result<SceneDescription, ImportError> {
    native::parse(text, path)
}
