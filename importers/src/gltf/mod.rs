//! glTF 2.0 (.gltf, .glb) → scene description.
//!
//! What is read:
//! - **Geometry**: the chosen scene's node hierarchy (each node's `matrix` or TRS, composed
//!   parent · child) gives one [`Object`] per mesh primitive, named `node/mesh/primitive-index`
//!   (a missing name is written `node<i>` or `mesh<i>`). TRIANGLES, TRIANGLE_STRIP and
//!   TRIANGLE_FAN primitives, indexed or not, become triangle [`Primitive::PolygonMesh`]es (strip
//!   winding alternates as the glTF specification says so every triangle keeps the same facing;
//!   triangles that repeat a vertex, as strip stitching makes, are dropped). POINTS and LINES
//!   modes are skipped with a warning.
//! - **Morph targets and skins**, posed at every requested time, or with a shutter at its
//!   ends and the keys inside of the channels that change the shape (the node's morph
//!   weights; a skin's joints' and their ancestors' transforms, every 1/8 of the shutter while
//!   one turns): the morph target weights (an animated "weights" channel, else the node's,
//!   else the mesh's `weights`) add their targets' POSITION and NORMAL offsets; then a skinned
//!   mesh's vertices are blended by `JOINTS_n`/`WEIGHTS_n` over its joints' world matrices
//!   times their inverse bind matrices (normals by the blend's inverse transpose). The first
//!   pose is the primitive's points; when the poses differ, every pose is an
//!   [`Object::deformation`] sample (points and normals in object space), so the renderer
//!   blurs between them. A skinned mesh's vertices are in world space and its
//!   `object_to_world` is the identity (the specification ignores the mesh node's own
//!   transform).
//! - **Animation**: the scene is evaluated at [`GltfOptions::times`] (time 0 by default), or
//!   over [`GltfOptions::shutter`] at its ends, the keys inside and, while a rotation turns,
//!   every 1/8 of it; each object's `object_to_world` and the camera's `camera_to_world` get
//!   one sample per time.
//!   Translation, rotation and scale channels of the chosen animation (the first by default) drive
//!   their nodes with STEP, LINEAR (shortest-path slerp for rotations) or CUBICSPLINE (the
//!   specification's Hermite spline, tangents scaled by the key interval; rotations
//!   normalised) interpolation, holding the first value before the first key and the last
//!   after the last. A node given by a `matrix` cannot be animated (its channels are ignored
//!   with a warning). Lights are placed at the first requested time. A sampler whose input
//!   times are not finite and non-decreasing, or whose output count does not match them, is an
//!   error naming `animations[i].samplers[j]`. [`animation_ranges`] lists the animations;
//!   [`inventory`] counts the rest of the file for `reyes info`.
//! - **Normals**: `NORMAL` when present; otherwise per-vertex area-weighted face normals. For an
//!   indexed primitive that is a smooth normal; a non-indexed TRIANGLES primitive shares no
//!   vertices, so each vertex gets its own triangle's normal (flat shading).
//! - **Texture coordinates and colours**: `TEXCOORD_0` is stored as `st` and `TEXCOORD_1` as
//!   `st1` exactly as glTF gives them, that is `(u, v)` with `v = 0` at the *top* of the image
//!   (glTF's convention, which the scene description keeps); `COLOR_0` (RGB or RGBA, float or
//!   normalised integers; RGB gets alpha 1) as `colors`, whose alpha multiplies the opacity
//!   of MASK and BLEND materials (alpha = factor × texture × vertex, as glTF says). Tangents
//!   are not read: the renderer builds the normal map's frame from the texture coordinates'
//!   derivatives on the grid.
//! - **Materials**: one [`Material`] per glTF material used: metallic-roughness with base colour,
//!   metallic, roughness and emissive (`emissiveFactor` × `KHR_materials_emissive_strength`);
//!   opacity is the base colour factor's alpha under `alphaMode` MASK and BLEND, else 1;
//!   `alphaCutoff` and `doubleSided` are kept. Base colour, metallic-roughness, normal (with
//!   `scale`), occlusion (with `strength`) and emissive textures are kept with their texture
//!   coordinate set, sampler wrap modes and `KHR_texture_transform` (on the textureInfo
//!   slots: base colour, metallic-roughness, emissive). Images may be external files
//!   (percent-decoded URIs, relative to the file and, unless [`GltfOptions::references`]
//!   allows more, inside its folder tree: [`crate::files::confine`]), data: URIs or buffer
//!   views (.glb); they are
//!   decoded by the renderer. An image that cannot be located here is a warning naming the
//!   image and the material, and the slot keeps its factor. A primitive without a material gets
//!   `material: None`.
//! - **Camera**: the first camera met walking the hierarchy depth-first; it keeps its vertical
//!   field of view (its `aspectRatio` is ignored) and an infinite `zfar` becomes [`INFINITE_FAR`].
//!   Without one, [`defaults::auto_camera`] frames the geometry.
//! - **Lights**: `KHR_lights_punctual` lights on nodes, converted as Blender's importer does:
//!   point and spot `power_w = intensity (cd) · 4π / 683`, directional `irradiance = intensity
//!   (lux) / 683`; they shine down the node's −Z. Without any, [`defaults::default_lights`].
//!
//! Required extensions other than `KHR_lights_punctual`, `KHR_materials_emissive_strength`,
//! `KHR_texture_transform` and the shading-only `KHR_materials_*` make the file an error; used
//! extensions that are not implemented give a warning. Every problem in the file (bad container,
//! bad JSON, a buffer that cannot be loaded, an accessor out of range, an index past the vertex
//! count, a position that is not finite) is an [`ImportError`] naming the file and a location.
//! External buffers are confined as images are and read up to their `byteLength`
//! ([`crate::files::read_prefix`]); the hierarchy is walked without recursion, and the meshes
//! placed are held to [`GltfOptions::budget`].

use std::collections::HashMap;
use std::path::Path;

use glam::{Mat4, Vec3};

use crate::defaults;
use crate::files::References;
use crate::scene::limits::{Budget, Cost};
use crate::scene::{Light, Object, Options, SceneDescription, TimeSample, TimeSamples};
#[cfg(doc)]
use crate::scene::{Material, Primitive};
use crate::subdivision;
use crate::ImportError;

mod animation;
mod camera_light;
mod deform;
mod material;
mod mesh;
mod nodes;

use animation::AnimatedPath;
use camera_light::convert_light;
use deform::Rig;
use material::percent_decode;
use nodes::parent_indices;

/// Far clipping distance, in metres, given to a perspective camera whose `zfar` is infinite.
pub const INFINITE_FAR: f32 = 1.0e6;

/// Luminous efficacy used to turn photometric glTF light units into watts (lm/W), as Blender's
/// glTF importer does.
pub const LUMENS_PER_WATT: f32 = 683.0;

/// Which scene, camera, animation and times of a glTF file to read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GltfOptions {
    /// Index into the file's `scenes`; `None`: the default scene, else scene 0.
    pub scene: Option<usize>,
    /// Which of the file's cameras to look through, placed by the first node of the scene that
    /// uses it; `None`: the first camera node met walking the scene depth-first.
    pub camera: Option<CameraChoice>,
    /// The times, in seconds, at which the scene is evaluated: every object's
    /// `object_to_world`, a deforming mesh's `deformation` and the camera's `camera_to_world`
    /// get one sample per time (sorted, repeated times dropped). Empty (the default) means the
    /// single time 0.
    pub times: Vec<f32>,
    /// The animation to play; `None`: the first, as Blender's importer plays it (the others
    /// become muted NLA tracks) and as a case's default `animation` does.
    pub animation: Option<AnimationChoice>,
    /// A shutter, `[open, close]` in seconds (open ≤ close), for motion blur. When set, the
    /// scene is evaluated at [`motion::shutter_times`] of it instead of [`times`]: its ends,
    /// every key time of the played animation inside it, and every 1/8 of it while a rotation
    /// channel is animated inside it, so that a fast spin blurs along its arc rather than its
    /// chord. Skins and morphs are posed at the ends and at the keys inside of the channels
    /// that change their shape (deformation samples); the camera's `shutter` is set to it.
    ///
    /// [`motion::shutter_times`]: crate::motion::shutter_times
    /// [`times`]: GltfOptions::times
    pub shutter: Option<[f32; 2]>,
    /// Whether buffer and image URIs may name files outside the file's folder tree
    /// (`--allow-external-files`); by default they may not.
    pub references: References,
    /// The primitives and triangles the placed meshes may add up to (a mesh used by many
    /// nodes counts once per node), checked as they are placed.
    pub budget: Budget,
}

/// An animation asked for on the command line (`--animation NAME|INDEX`) or by a case.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AnimationChoice {
    /// Index into the file's `animations`.
    Index(usize),
    /// The animation's name (`animation<i>` for one without a name, as `reyes info` lists it).
    Name(String),
    /// Every animation at once (`all`): where two drive the same property the later one wins.
    /// For files that keep each node's motion in an animation of its own.
    All,
}

impl AnimationChoice {
    /// Reads a command-line value: `all`, a number (an index), or a name.
    pub fn parse(value: &str) -> AnimationChoice {
        if value == "all" {
            return AnimationChoice::All;
        }
        match value.parse() {
            Ok(i) => AnimationChoice::Index(i),
            Err(_) => AnimationChoice::Name(value.to_string()),
        }
    }
}

/// A camera asked for on the command line (`--camera NAME|INDEX`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CameraChoice {
    /// Index into the file's `cameras`.
    Index(usize),
    /// The name of the camera, or of a node that carries one (Blender's exporter names the node
    /// after the camera object and the camera after its data, so users know either).
    Name(String),
}

impl CameraChoice {
    /// Reads a command-line value: a number is an index, anything else a name.
    pub fn parse(value: &str) -> CameraChoice {
        match value.parse() {
            Ok(i) => CameraChoice::Index(i),
            Err(_) => CameraChoice::Name(value.to_string()),
        }
    }

    /// Whether the camera `camera` placed by `node` is the one asked for.
    fn matches(&self, node: &gltf::Node, camera: &gltf::Camera) -> bool {
        match self {
            CameraChoice::Index(i) => camera.index() == *i,
            CameraChoice::Name(name) => {
                camera.name() == Some(name.as_str()) || node.name() == Some(name.as_str())
            }
        }
    }

    /// Where the choice points, for messages.
    fn describe(&self) -> String {
        match self {
            CameraChoice::Index(i) => format!("cameras[{i}]"),
            CameraChoice::Name(name) => format!("camera `{name}`"),
        }
    }
}

/// Reads a glTF file (its default scene, else scene 0) into a scene description; warnings are
/// dropped (see [`read_with_warnings`]).
pub fn read(path: &Path) -> Result<SceneDescription, ImportError> {
    read_scene(path, None)
}

/// Reads scene `scene_index` of a glTF file (`None`: the default scene, else scene 0) into a
/// scene description; warnings are dropped.
pub fn read_scene(
    path: &Path,
    scene_index: Option<usize>,
) -> Result<SceneDescription, ImportError> {
    let options = GltfOptions {
        scene: scene_index,
        ..Default::default()
    };
    read_with_options(path, &options).map(|(scene, _)| scene)
}

/// Like [`read`], also returning the warnings: what the file holds that is skipped or ignored
/// (points and lines, empty meshes, textures, unknown extensions).
pub fn read_with_warnings(path: &Path) -> Result<(SceneDescription, Vec<String>), ImportError> {
    read_with_options(path, &GltfOptions::default())
}

/// Reads the scene and camera `options` choose, evaluated at its times with its animation,
/// returning the scene description and the warnings (see [`read_with_warnings`]).
pub fn read_with_options(
    path: &Path,
    options: &GltfOptions,
) -> Result<(SceneDescription, Vec<String>), ImportError> {
    GltfFile::open_with(path, options.references)?.read(options)
}

/// A glTF file read and checked once (its JSON, extensions and buffers), to be posed at any
/// number of times: a sequence reads the file once and evaluates only the animation, skins
/// and morphs per frame. [`read_with_options`] is [`GltfFile::open`] then
/// [`GltfFile::read`], so a frame of a sequence is the scene a single read gives.
pub struct GltfFile {
    path: std::path::PathBuf,
    /// Whether its buffer and image URIs may leave its folder.
    references: References,
    document: gltf::Document,
    buffers: Vec<gltf::buffer::Data>,
    /// What opening found (unsupported extensions): repeated with every read.
    warnings: Vec<String>,
}

impl GltfFile {
    /// Reads and checks the file and loads its buffers. Errors name the file and the part.
    pub fn open(path: &Path) -> Result<GltfFile, ImportError> {
        GltfFile::open_with(path, References::Confined)
    }

    /// As [`GltfFile::open`], with its buffer and image URIs confined to its folder tree or
    /// not (`--allow-external-files`); [`GltfFile::read`] uses the same for images.
    pub fn open_with(path: &Path, references: References) -> Result<GltfFile, ImportError> {
        let ((document, buffers), warnings) =
            run(path, references, |reader, bytes| reader.load(bytes))?;
        Ok(GltfFile {
            path: path.to_path_buf(),
            references,
            document,
            buffers,
            warnings,
        })
    }

    /// The scene and camera `options` choose, evaluated at its times (or over its shutter)
    /// with its animation, and the warnings.
    pub fn read(
        &self,
        options: &GltfOptions,
    ) -> Result<(SceneDescription, Vec<String>), ImportError> {
        let (scene, mut warnings) = guarded(&self.path, self.references, |reader| {
            reader.read(&self.document, &self.buffers, options)
        })?;
        warnings.splice(0..0, self.warnings.iter().cloned());
        Ok((scene, warnings))
    }

    /// The indices of the animations `choice` plays, checked against the file's animations:
    /// by default the first (none when the file has none). An index or name the file lacks
    /// is an error listing what it has.
    pub fn played_animations(
        &self,
        choice: Option<&AnimationChoice>,
    ) -> Result<Vec<usize>, ImportError> {
        guarded(&self.path, self.references, |reader| {
            reader.played(&self.document, choice)
        })
        .map(|(played, _)| played)
    }

    /// Each animation with its time range, as [`animation_ranges`] gives them.
    pub fn animation_ranges(&self) -> Result<Vec<(String, f32, f32)>, ImportError> {
        guarded(&self.path, self.references, |reader| {
            reader.animation_ranges(&self.document, &self.buffers)
        })
        .map(|(ranges, _)| ranges)
    }
}

/// Each animation of a glTF file with its time range: its name (`animation<i>` when it has
/// none) and the earliest and latest key time, in seconds, over the inputs of its channels'
/// samplers (an animation without channels gets `[0, 0]`). The samplers are checked as
/// [`read_with_options`] checks them. It exists for `reyes info` and for choosing the times
/// of a turntable.
pub fn animation_ranges(path: &Path) -> Result<Vec<(String, f32, f32)>, ImportError> {
    GltfFile::open(path)?.animation_ranges()
}

/// What a glTF file holds besides the scene it renders, for `reyes info`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Inventory {
    /// Number of nodes in the file (all scenes).
    pub nodes: usize,
    /// Number of meshes.
    pub meshes: usize,
    /// Number of skins.
    pub skins: usize,
    /// Number of images.
    pub images: usize,
    /// Number of textures (image + sampler pairs).
    pub textures: usize,
    /// Each camera as `--camera` may name it: index, name and projection type.
    pub cameras: Vec<String>,
    /// The extensions the file declares it uses.
    pub extensions_used: Vec<String>,
}

/// Counts what `path` holds (nodes, meshes, skins, images, textures, cameras, extensions)
/// without converting its geometry.
/// Its buffers are loaded as `references` allows.
pub fn inventory(path: &Path, references: References) -> Result<Inventory, ImportError> {
    run(path, references, |reader, bytes| {
        let (document, _) = reader.load(bytes)?;
        let cameras = document
            .cameras()
            .map(|c| {
                let kind = match c.projection() {
                    gltf::camera::Projection::Perspective(_) => "perspective",
                    gltf::camera::Projection::Orthographic(_) => "orthographic",
                };
                format!("[{}] {} ({kind})", c.index(), c.name().unwrap_or("unnamed"))
            })
            .collect();
        Ok(Inventory {
            nodes: document.nodes().len(),
            meshes: document.meshes().len(),
            skins: document.skins().len(),
            images: document.images().len(),
            textures: document.textures().len(),
            cameras,
            extensions_used: document.extensions_used().map(str::to_string).collect(),
        })
    })
    .map(|(inventory, _)| inventory)
}

/// Reads the file and runs `f` on its bytes, turning a panic inside the gltf crate into an
/// error; returns `f`'s result and the warnings.
fn run<T>(
    path: &Path,
    references: References,
    f: impl FnOnce(&mut Reader, &[u8]) -> Result<T, ImportError>,
) -> Result<(T, Vec<String>), ImportError> {
    let bytes = crate::files::read_bounded(path, crate::files::Kind::Scene)?;
    guarded(path, references, |reader| f(reader, &bytes))
}

/// Runs `f` with a reader of `path`, turning a panic inside the gltf crate into an error;
/// returns `f`'s result and the warnings.
fn guarded<T>(
    path: &Path,
    references: References,
    f: impl FnOnce(&mut Reader) -> Result<T, ImportError>,
) -> Result<(T, Vec<String>), ImportError> {
    let mut reader = Reader {
        path,
        warnings: Vec::new(),
        references,
    };
    // The gltf crate checks its accessors but may still panic on data it does not expect; the
    // reader checks everything it uses first, and this turns anything left into an error.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(&mut reader)));
    match result {
        Ok(Ok(value)) => Ok((value, reader.warnings)),
        Ok(Err(e)) => Err(e),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unexpected data".to_string());
            Err(ImportError::Invalid {
                path: path.to_path_buf(),
                location: "file".to_string(),
                message: format!("the glTF data could not be read: {what}"),
            })
        }
    }
}

/// Extensions this reader implements.
const IMPLEMENTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_texture_transform",
];

/// Whether a required extension can be ignored without changing the geometry or placement.
fn tolerated_extension(name: &str) -> bool {
    IMPLEMENTED_EXTENSIONS.contains(&name)
        || name == "KHR_texture_transform"
        || name.starts_with("KHR_materials_")
}

/// The state of one file being read.
struct Reader<'p> {
    path: &'p Path,
    warnings: Vec<String>,
    /// Whether buffer and image URIs may leave the file's folder.
    references: References,
}

impl Reader<'_> {
    fn invalid(&self, location: impl Into<String>, message: impl Into<String>) -> ImportError {
        ImportError::Invalid {
            path: self.path.to_path_buf(),
            location: location.into(),
            message: message.into(),
        }
    }

    fn map_gltf_error(&self, error: gltf::Error) -> ImportError {
        match error {
            gltf::Error::Io(source) => ImportError::Io {
                path: self.path.to_path_buf(),
                source,
            },
            gltf::Error::Binary(e) => self.invalid("GLB container", e.to_string()),
            gltf::Error::Deserialize(e) => self.invalid("JSON", e.to_string()),
            gltf::Error::Validation(errors) => {
                let location = errors
                    .first()
                    .map_or_else(|| "JSON".to_string(), |(p, _)| p.to_string());
                let message = errors
                    .iter()
                    .map(|(p, e)| format!("{p}: {e}"))
                    .collect::<Vec<_>>()
                    .join("; ");
                self.invalid(location, format!("invalid glTF: {message}"))
            }
            other => self.invalid("file", other.to_string()),
        }
    }

    /// Parses the file, checks its extensions and loads its buffers.
    fn load(
        &mut self,
        bytes: &[u8],
    ) -> Result<(gltf::Document, Vec<gltf::buffer::Data>), ImportError> {
        let gltf::Gltf { document, mut blob } =
            gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| self.map_gltf_error(e))?;
        let mut root = document.into_json();

        // Extensions: refuse what would change the geometry, warn about what is ignored.
        let unsupported: Vec<&String> = root
            .extensions_required
            .iter()
            .filter(|e| !tolerated_extension(e))
            .collect();
        if !unsupported.is_empty() {
            let names: Vec<&str> = unsupported.iter().map(|s| s.as_str()).collect();
            return Err(self.invalid(
                "extensionsRequired",
                format!(
                    "the file requires unsupported glTF extensions: {}",
                    names.join(", ")
                ),
            ));
        }
        for name in &root.extensions_used {
            if !IMPLEMENTED_EXTENSIONS.contains(&name.as_str()) {
                self.warnings.push(format!(
                    "glTF extension {name} is not supported and is ignored"
                ));
            }
        }
        // The tolerated extensions are accepted here; the gltf crate would refuse some of them.
        root.extensions_required.clear();
        let document = gltf::Document::from_json(root).map_err(|e| self.map_gltf_error(e))?;

        // Buffers, one by one so that a failure names the buffer and its file.
        let base = self.path.parent();
        let mut buffers = Vec::new();
        for buffer in document.buffers() {
            let location = format!("buffers[{}]", buffer.index());
            let what = match buffer.source() {
                gltf::buffer::Source::Bin => "the GLB binary chunk".to_string(),
                gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                    "its data: URI".to_string()
                }
                gltf::buffer::Source::Uri(uri) => format!("\"{uri}\""),
            };
            let data = match buffer.source() {
                // A file: confined to the asset's folder, read up to its declared length.
                gltf::buffer::Source::Uri(uri) if !uri.starts_with("data:") => {
                    let dir = base.unwrap_or(Path::new(""));
                    let file =
                        crate::files::confine(dir, dir, &percent_decode(uri), self.references)
                            .map_err(|e| self.invalid(location.as_str(), e))?;
                    let bytes = crate::files::read_prefix(&file, buffer.length() as u64)
                        .map_err(|e| self.invalid(location.as_str(), e.to_string()))?;
                    gltf::buffer::Data(bytes)
                }
                source => gltf::buffer::Data::from_source_and_blob(source, base, &mut blob)
                    .map_err(|e| {
                        self.invalid(location.as_str(), format!("cannot load {what}: {e}"))
                    })?,
            };
            if data.len() < buffer.length() {
                return Err(self.invalid(
                    location,
                    format!(
                        "{what} is shorter than the buffer's declared {} bytes",
                        buffer.length()
                    ),
                ));
            }
            buffers.push(data);
        }
        Ok((document, buffers))
    }

    /// Each animation of the file with the range of its key times (see [`animation_ranges`]).
    fn animation_ranges(
        &mut self,
        document: &gltf::Document,
        buffers: &[gltf::buffer::Data],
    ) -> Result<Vec<(String, f32, f32)>, ImportError> {
        let mut ranges = Vec::new();
        for animation in document.animations() {
            let tracks = self.read_animation(&animation, buffers)?;
            let (start, end) = tracks
                .iter()
                .flat_map(|t| t.curve.times.iter().copied())
                .fold(None, |range: Option<(f32, f32)>, t| match range {
                    None => Some((t, t)),
                    Some((a, b)) => Some((a.min(t), b.max(t))),
                })
                .unwrap_or((0.0, 0.0));
            let name = animation
                .name()
                .map_or_else(|| format!("animation{}", animation.index()), str::to_string);
            ranges.push((name, start, end));
        }
        Ok(ranges)
    }

    fn read(
        &mut self,
        document: &gltf::Document,
        buffers: &[gltf::buffer::Data],
        choice: &GltfOptions,
    ) -> Result<SceneDescription, ImportError> {
        let played = self.played(document, choice.animation.as_ref())?;
        let tracks = self.read_tracks(document, buffers, &played)?;
        let times = match choice.shutter {
            Some(shutter) => self.shutter_times(
                shutter,
                tracks
                    .iter()
                    .filter(|t| t.curve.path != AnimatedPath::Weights),
            )?,
            None => self.requested_times(&choice.times)?,
        };

        // The scene and its nodes.
        let placed = self.walk_scene(document, choice.scene, &times, &tracks)?;
        let rig = Rig {
            nodes: document.nodes().collect(),
            parents: parent_indices(document),
            tracks: &tracks,
            buffers,
        };

        // Geometry and materials.
        let mut objects = Vec::new();
        let mut materials = Vec::new();
        let mut material_map: HashMap<usize, usize> = HashMap::new();
        let mut cost = Cost::default();
        for p in &placed {
            let Some(mesh) = p.node.mesh() else {
                continue;
            };
            let poses = self.poses(p, &mesh, &rig, choice.shutter, &times)?;
            // A skinned mesh is placed by its joints alone; its node's transform is ignored,
            // as the specification says.
            let object_to_world = if p.node.skin().is_some() {
                samples(&times, &vec![Mat4::IDENTITY; times.len()])
            } else {
                samples(&times, &p.worlds)
            };
            let node_name = p
                .node
                .name()
                .map_or_else(|| format!("node{}", p.node.index()), str::to_string);
            let mesh_name = mesh
                .name()
                .map_or_else(|| format!("mesh{}", mesh.index()), str::to_string);
            let extras =
                |e: &gltf::json::Extras| subdivision::extras_ask(e.as_deref().map(|r| r.get()));
            let subdivide = extras(mesh.extras()) || extras(p.node.extras());
            for primitive in mesh.primitives() {
                let location =
                    format!("meshes[{}].primitives[{}]", mesh.index(), primitive.index());
                let Some((geometry, deformation)) =
                    self.read_primitive(&primitive, buffers, &location, &poses)?
                else {
                    continue;
                };
                cost = cost + Cost::of_primitive(&geometry);
                choice.budget.check(cost).map_err(|e| {
                    self.invalid(format!("nodes[{}] ({location})", p.node.index()), e)
                })?;
                let material = primitive.material().index().map(|index| {
                    if let Some(&m) = material_map.get(&index) {
                        return m;
                    }
                    materials.push(self.convert_material(&primitive.material(), buffers));
                    material_map.insert(index, materials.len() - 1);
                    materials.len() - 1
                });
                let object = Object {
                    name: format!("{node_name}/{mesh_name}/{}", primitive.index()),
                    material,
                    object_to_world: object_to_world.clone(),
                    primitive: geometry,
                    deformation,
                };
                let object = if subdivide {
                    subdivision::to_cage(object, &mut self.warnings)
                } else {
                    Some(object)
                };
                objects.extend(object);
            }
        }

        let options = Options::default();
        let bound = defaults::world_bound(&objects);
        let camera_node = match &choice.camera {
            None => placed.iter().find(|p| p.node.camera().is_some()),
            Some(wanted) => Some(
                placed
                    .iter()
                    .find(|p| p.node.camera().is_some_and(|c| wanted.matches(&p.node, &c)))
                    .ok_or_else(|| {
                        self.invalid(
                            wanted.describe(),
                            "the camera asked for is not used by any node of the scene",
                        )
                    })?,
            ),
        };
        let mut camera = match camera_node {
            Some(p) => self.convert_camera(p, &times)?,
            None => {
                let (min, max) = bound.unwrap_or((Vec3::ZERO, Vec3::ZERO));
                let aspect = options.resolution[0] as f32 / options.resolution[1] as f32;
                let mut camera = defaults::auto_camera(min, max, aspect);
                // A still camera, sampled at the same times as everything else.
                let frame = camera.camera_to_world[0].value;
                camera.camera_to_world = samples(&times, &vec![frame; times.len()]);
                camera
            }
        };
        if let Some(shutter) = choice.shutter {
            camera.shutter = shutter;
        }
        let mut lights: Vec<Light> = placed
            .iter()
            .filter_map(|p| p.node.light().map(|l| convert_light(&l, p.world())))
            .collect();
        if lights.is_empty() {
            lights = defaults::default_lights();
        }
        Ok(SceneDescription {
            options,
            camera,
            lights,
            materials,
            objects,
        })
    }
}

/// One value per time as time samples.
fn samples<T: Copy>(times: &[f32], values: &[T]) -> TimeSamples<T> {
    times
        .iter()
        .zip(values)
        .map(|(&time, &value)| TimeSample { time, value })
        .collect()
}
