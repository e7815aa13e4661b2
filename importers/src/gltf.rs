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
//! - **Morph targets and skins**, evaluated at the first requested time only (the scene
//!   description has one set of points per mesh; a warning says so when more times are asked
//!   for): the morph target weights (an animated "weights" channel, else the node's, else the
//!   mesh's `weights`) add their targets' POSITION and NORMAL offsets; then a skinned mesh's
//!   vertices are blended by `JOINTS_n`/`WEIGHTS_n` over its joints' world matrices times
//!   their inverse bind matrices (normals by the blend's inverse transpose). A skinned mesh's
//!   vertices are then in world space and its `object_to_world` is the identity (the
//!   specification ignores the mesh node's own transform).
//! - **Animation**: the scene is evaluated at [`GltfOptions::times`] (time 0 by default), each
//!   object's `object_to_world` and the camera's `camera_to_world` getting one sample per time.
//!   Translation, rotation and scale channels of the chosen animation (all by default) drive
//!   their nodes with STEP, LINEAR (shortest-path slerp for rotations) or CUBICSPLINE (the
//!   specification's Hermite spline, tangents scaled by the key interval; rotations
//!   normalised) interpolation, holding the first value before the first key and the last
//!   after the last. A node given by a `matrix` cannot be animated (its channels are ignored
//!   with a warning). Lights are placed at the first requested time. A sampler whose input
//!   times are not finite and non-decreasing, or whose output count does not match them, is an
//!   error naming `animations[i].samplers[j]`. [`animation_ranges`] lists the animations.
//! - **Normals**: `NORMAL` when present; otherwise per-vertex area-weighted face normals. For an
//!   indexed primitive that is a smooth normal; a non-indexed TRIANGLES primitive shares no
//!   vertices, so each vertex gets its own triangle's normal (flat shading).
//! - **Texture coordinates**: `TEXCOORD_0` is stored as `st` exactly as glTF gives it, that is
//!   `(u, v)` with `v = 0` at the *top* of the image (glTF's convention, not RenderMan's).
//! - **Materials**: one [`Material`] per glTF material used: metallic-roughness with base colour,
//!   metallic, roughness and emissive (`emissiveFactor` × `KHR_materials_emissive_strength`);
//!   opacity is the base colour's alpha under `alphaMode: BLEND`, else 1. Textures are ignored
//!   (one warning per texture kind). A primitive without a material gets `material: None`.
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

use std::collections::HashMap;
use std::path::Path;

use glam::{Mat4, Quat, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;

use crate::defaults;
use crate::scene::{
    Camera, Light, Material, MaterialModel, Object, Options, Primitive, Projection,
    SceneDescription, TimeSample, TimeSamples,
};
use crate::ImportError;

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
    /// Index into the file's `cameras`, placed by the first node of the scene that uses it;
    /// `None`: the first camera node met walking the scene depth-first.
    pub camera: Option<usize>,
    /// The times, in seconds, at which the scene is evaluated: every object's
    /// `object_to_world` and the camera's `camera_to_world` get one sample per time (sorted,
    /// repeated times dropped). Empty (the default) means the single time 0.
    pub times: Vec<f32>,
    /// Index into the file's `animations` of the one to play; `None`: all of them together
    /// (as Blender plays them; where two drive the same property the later one wins).
    pub animation: Option<usize>,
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
/// (points and lines, empty meshes, textures, unknown extensions, shapes frozen at the first
/// time).
pub fn read_with_warnings(path: &Path) -> Result<(SceneDescription, Vec<String>), ImportError> {
    read_with_options(path, &GltfOptions::default())
}

/// Reads the scene and camera `options` choose, evaluated at its times with its animation,
/// returning the scene description and the warnings (see [`read_with_warnings`]).
pub fn read_with_options(
    path: &Path,
    options: &GltfOptions,
) -> Result<(SceneDescription, Vec<String>), ImportError> {
    run(path, |reader, bytes| reader.read(bytes, options))
}

/// Each animation of a glTF file with its time range: its name (`animation<i>` when it has
/// none) and the earliest and latest key time, in seconds, over the inputs of its channels'
/// samplers (an animation without channels gets `[0, 0]`). The samplers are checked as
/// [`read_with_options`] checks them. It exists for `reyes info` and for choosing the times
/// of a turntable.
pub fn animation_ranges(path: &Path) -> Result<Vec<(String, f32, f32)>, ImportError> {
    run(path, |reader, bytes| {
        let (document, buffers) = reader.load(bytes)?;
        let mut ranges = Vec::new();
        for animation in document.animations() {
            let tracks = reader.read_animation(&animation, &buffers)?;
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
    })
    .map(|(ranges, _)| ranges)
}

/// Reads the file and runs `f` on its bytes, turning a panic inside the gltf crate into an
/// error; returns `f`'s result and the warnings.
fn run<T>(
    path: &Path,
    f: impl FnOnce(&mut Reader, &[u8]) -> Result<T, ImportError>,
) -> Result<(T, Vec<String>), ImportError> {
    let bytes = std::fs::read(path).map_err(|source| ImportError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut reader = Reader {
        path,
        warnings: Vec::new(),
    };
    // The gltf crate checks its accessors but may still panic on data it does not expect; the
    // reader checks everything it uses first, and this turns anything left into an error.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(&mut reader, &bytes)));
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
const IMPLEMENTED_EXTENSIONS: &[&str] = &["KHR_lights_punctual", "KHR_materials_emissive_strength"];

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
}

/// A node met walking the hierarchy, with its world matrix at each requested time.
struct Placed<'a> {
    node: gltf::Node<'a>,
    worlds: Vec<Mat4>,
}

impl Placed<'_> {
    /// The world matrix at the first requested time.
    fn world(&self) -> Mat4 {
        self.worlds[0]
    }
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
            let data = gltf::buffer::Data::from_source_and_blob(buffer.source(), base, &mut blob)
                .map_err(|e| {
                self.invalid(location.as_str(), format!("cannot load {what}: {e}"))
            })?;
            if data.len() < buffer.length() {
                return Err(self.invalid(
                    location,
                    format!(
                        "{what} holds {} bytes but the buffer is declared {} bytes long",
                        data.len(),
                        buffer.length()
                    ),
                ));
            }
            buffers.push(data);
        }
        Ok((document, buffers))
    }

    fn read(
        &mut self,
        bytes: &[u8],
        choice: &GltfOptions,
    ) -> Result<SceneDescription, ImportError> {
        let (document, buffers) = self.load(bytes)?;
        let times = self.requested_times(&choice.times)?;
        let tracks = self.read_tracks(&document, &buffers, choice.animation)?;

        // The scene and its nodes.
        let placed = self.walk_scene(&document, choice.scene, &times, &tracks)?;

        // Geometry and materials.
        let mut objects = Vec::new();
        let mut materials = Vec::new();
        let mut material_map: HashMap<usize, usize> = HashMap::new();
        let mut texture_kinds: Vec<&'static str> = Vec::new();
        let mut shape_warned = false;
        let parents = parent_indices(&document);
        let t0 = times[0];
        for p in &placed {
            let Some(mesh) = p.node.mesh() else {
                continue;
            };
            let skin = p.node.skin();
            let morphed = mesh
                .primitives()
                .any(|q| q.morph_targets().next().is_some());
            if (skin.is_some() || morphed) && times.len() > 1 && !shape_warned {
                shape_warned = true;
                self.warnings.push(format!(
                    "skinned and morphed shapes are evaluated at the first requested time \
                     ({t0} s) only; at the other times they keep that shape"
                ));
            }
            let joints = match &skin {
                Some(skin) => {
                    Some(self.joint_matrices(skin, &document, &buffers, &tracks, &parents, t0)?)
                }
                None => None,
            };
            let deform = Deform {
                weights: morph_weights(&p.node, &mesh, &tracks, t0),
                joints,
                rest: p.world(),
            };
            // A skinned mesh is placed by its joints alone; its node's transform is ignored,
            // as the specification says.
            let object_to_world = if deform.joints.is_some() {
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
            for primitive in mesh.primitives() {
                let location =
                    format!("meshes[{}].primitives[{}]", mesh.index(), primitive.index());
                let Some(geometry) =
                    self.read_primitive(&primitive, &buffers, &location, &deform)?
                else {
                    continue;
                };
                let material = primitive.material().index().map(|index| {
                    *material_map.entry(index).or_insert_with(|| {
                        materials.push(convert_material(&primitive.material(), &mut texture_kinds));
                        materials.len() - 1
                    })
                });
                objects.push(Object {
                    name: format!("{node_name}/{mesh_name}/{}", primitive.index()),
                    material,
                    object_to_world: object_to_world.clone(),
                    primitive: geometry,
                });
            }
        }
        for kind in texture_kinds {
            self.warnings
                .push(format!("{kind} textures are ignored; the factors are used"));
        }

        let options = Options::default();
        let bound = defaults::world_bound(&objects);
        let camera_node = match choice.camera {
            None => placed.iter().find(|p| p.node.camera().is_some()),
            Some(i) => Some(
                placed
                    .iter()
                    .find(|p| p.node.camera().is_some_and(|c| c.index() == i))
                    .ok_or_else(|| {
                        self.invalid(
                            format!("cameras[{i}]"),
                            "the camera asked for is not used by any node of the scene",
                        )
                    })?,
            ),
        };
        let camera = match camera_node {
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

    /// The nodes of the chosen scene in depth-first order, each with its world matrix.
    fn walk_scene<'a>(
        &mut self,
        document: &'a gltf::Document,
        scene_index: Option<usize>,
        times: &[f32],
        tracks: &[Track],
    ) -> Result<Vec<Placed<'a>>, ImportError> {
        let roots: Vec<gltf::Node<'a>> = match scene_index {
            Some(i) => match document.scenes().nth(i) {
                Some(scene) => scene.nodes().collect(),
                None => {
                    return Err(self.invalid(
                        "scenes",
                        format!(
                            "scene {i} was asked for but the file has {} scenes",
                            document.scenes().len()
                        ),
                    ))
                }
            },
            None => match document
                .default_scene()
                .or_else(|| document.scenes().next())
            {
                Some(scene) => scene.nodes().collect(),
                None => {
                    // No scene: every node that is nobody's child.
                    let mut is_child = vec![false; document.nodes().len()];
                    for node in document.nodes() {
                        for child in node.children() {
                            is_child[child.index()] = true;
                        }
                    }
                    if document.nodes().len() > 0 {
                        self.warnings
                            .push("the file has no scene: all root nodes are read".into());
                    }
                    document.nodes().filter(|n| !is_child[n.index()]).collect()
                }
            },
        };
        let mut placed = Vec::new();
        let mut ancestors = Vec::new();
        for root in roots {
            let parents = vec![Mat4::IDENTITY; times.len()];
            let mut walk = Walk {
                times,
                tracks,
                ancestors: &mut ancestors,
                placed: &mut placed,
            };
            self.walk_node(root, &parents, &mut walk)?;
        }
        Ok(placed)
    }

    fn walk_node<'a>(
        &mut self,
        node: gltf::Node<'a>,
        parents: &[Mat4],
        walk: &mut Walk<'a, '_>,
    ) -> Result<(), ImportError> {
        let index = node.index();
        if walk.ancestors.contains(&index) {
            return Err(self.invalid(
                format!("nodes[{index}]"),
                "the node hierarchy has a cycle: the node is its own ancestor",
            ));
        }
        let mut worlds = Vec::with_capacity(parents.len());
        for (&parent, &time) in parents.iter().zip(walk.times) {
            let local = local_matrix(&node, walk.tracks, time);
            if !local.is_finite() {
                return Err(self.invalid(
                    format!("nodes[{index}]"),
                    format!("the node's transform is not finite at time {time}"),
                ));
            }
            worlds.push(parent * local);
        }
        walk.ancestors.push(index);
        let children: Vec<gltf::Node<'a>> = node.children().collect();
        walk.placed.push(Placed {
            node,
            worlds: worlds.clone(),
        });
        for child in children {
            self.walk_node(child, &worlds, walk)?;
        }
        walk.ancestors.pop();
        Ok(())
    }

    /// The requested times, sorted and without repeats; `[0]` when none are given.
    fn requested_times(&self, times: &[f32]) -> Result<Vec<f32>, ImportError> {
        if let Some(t) = times.iter().find(|t| !t.is_finite()) {
            return Err(self.invalid(
                "options.times",
                format!("the requested time {t} is not finite"),
            ));
        }
        let mut sorted = if times.is_empty() {
            vec![0.0]
        } else {
            times.to_vec()
        };
        sorted.sort_by(f32::total_cmp);
        sorted.dedup();
        Ok(sorted)
    }

    /// The channels of the animation `choice` names, or of every animation, in file order.
    fn read_tracks(
        &mut self,
        document: &gltf::Document,
        buffers: &[gltf::buffer::Data],
        choice: Option<usize>,
    ) -> Result<Vec<Track>, ImportError> {
        let mut tracks = Vec::new();
        match choice {
            Some(i) => {
                let Some(animation) = document.animations().nth(i) else {
                    return Err(self.invalid(
                        format!("animations[{i}]"),
                        format!(
                            "animation {i} was asked for but the file has {} animations",
                            document.animations().len()
                        ),
                    ));
                };
                tracks = self.read_animation(&animation, buffers)?;
            }
            None => {
                for animation in document.animations() {
                    tracks.extend(self.read_animation(&animation, buffers)?);
                }
            }
        }
        Ok(tracks)
    }

    /// The channels of one animation, each with its sampler's keys read and checked.
    fn read_animation(
        &mut self,
        animation: &gltf::Animation,
        buffers: &[gltf::buffer::Data],
    ) -> Result<Vec<Track>, ImportError> {
        let mut tracks = Vec::new();
        for channel in animation.channels() {
            let node = channel.target().node();
            let here = format!(
                "animations[{}].samplers[{}]",
                animation.index(),
                channel.sampler().index()
            );
            let curve = self.read_sampler(&channel, buffers, &here)?;
            if matches!(node.transform(), gltf::scene::Transform::Matrix { .. })
                && curve.path != AnimatedPath::Weights
            {
                self.warnings.push(format!(
                    "animations[{}].channels[{}]: node {} has a matrix, which cannot be \
                     animated; the channel is ignored",
                    animation.index(),
                    channel.index(),
                    node.index()
                ));
                continue;
            }
            tracks.push(Track {
                node: node.index(),
                curve,
            });
        }
        Ok(tracks)
    }

    /// One channel's sampler: its input times (finite, non-decreasing) and output values
    /// (one per key, three for CUBICSPLINE: in-tangent, value, out-tangent).
    fn read_sampler(
        &self,
        channel: &gltf::animation::Channel,
        buffers: &[gltf::buffer::Data],
        here: &str,
    ) -> Result<Curve, ImportError> {
        use gltf::animation::util::ReadOutputs;
        use gltf::animation::{Interpolation, Property};
        let sampler = channel.sampler();
        let interpolation = match sampler.interpolation() {
            Interpolation::Step => Interp::Step,
            Interpolation::Linear => Interp::Linear,
            Interpolation::CubicSpline => Interp::CubicSpline,
        };
        let path = match channel.target().property() {
            Property::Translation => AnimatedPath::Translation,
            Property::Rotation => AnimatedPath::Rotation,
            Property::Scale => AnimatedPath::Scale,
            Property::MorphTargetWeights => AnimatedPath::Weights,
        };
        let ints = [
            DataType::F32,
            DataType::I8,
            DataType::U8,
            DataType::I16,
            DataType::U16,
        ];
        let (dimensions, types): (Dimensions, &[DataType]) = match path {
            AnimatedPath::Translation | AnimatedPath::Scale => (Dimensions::Vec3, &[DataType::F32]),
            AnimatedPath::Rotation => (Dimensions::Vec4, &ints),
            AnimatedPath::Weights => (Dimensions::Scalar, &ints),
        };
        let input = sampler.input();
        let output = sampler.output();
        self.check_accessor(
            &input,
            &format!("{here}.input"),
            Dimensions::Scalar,
            &[DataType::F32],
            None,
        )?;
        self.check_accessor(&output, &format!("{here}.output"), dimensions, types, None)?;
        let reader = channel.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
        let out_of_range = |what: &str, accessor: &gltf::Accessor| {
            self.invalid(
                format!("{here}.{what} (accessors[{}])", accessor.index()),
                "the accessor reaches past the end of its buffer view or buffer",
            )
        };
        let times: Vec<f32> = reader
            .read_inputs()
            .ok_or_else(|| out_of_range("input", &input))?
            .collect();
        if times.len() != input.count() {
            return Err(out_of_range("input", &input));
        }
        if let Some(k) = times.iter().position(|t| !t.is_finite()) {
            return Err(self.invalid(here, format!("input time {k} is not finite: {}", times[k])));
        }
        if let Some(k) = times.windows(2).position(|w| w[1] < w[0]) {
            return Err(self.invalid(
                here,
                format!(
                    "the input times decrease: key {} is at {} s, after key {k} at {} s",
                    k + 1,
                    times[k + 1],
                    times[k]
                ),
            ));
        }
        let values: Vec<f32> = match reader
            .read_outputs()
            .ok_or_else(|| out_of_range("output", &output))?
        {
            ReadOutputs::Translations(it) | ReadOutputs::Scales(it) => it.flatten().collect(),
            ReadOutputs::Rotations(it) => it.into_f32().flatten().collect(),
            ReadOutputs::MorphTargetWeights(it) => it.into_f32().collect(),
        };
        let per_element = match path {
            AnimatedPath::Translation | AnimatedPath::Scale => 3,
            AnimatedPath::Rotation => 4,
            AnimatedPath::Weights => 1,
        };
        if values.len() != output.count() * per_element {
            return Err(out_of_range("output", &output));
        }
        let per_key = if interpolation == Interp::CubicSpline {
            3
        } else {
            1
        };
        let keys = times.len();
        let width = match path {
            AnimatedPath::Weights => {
                let targets = channel
                    .target()
                    .node()
                    .mesh()
                    .and_then(|m| m.primitives().next())
                    .map(|p| p.morph_targets().len());
                match targets {
                    Some(n) if n > 0 => n,
                    _ => (output.count() / (keys * per_key)).max(1),
                }
            }
            _ => per_element,
        };
        let elements_per_key = per_key * width / per_element;
        if output.count() != keys * elements_per_key {
            return Err(self.invalid(
                here,
                format!(
                    "the output has {} elements but {keys} {:?} keys need {}",
                    output.count(),
                    interpolation,
                    keys * elements_per_key
                ),
            ));
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(self.invalid(here, "an output value is not finite"));
        }
        Ok(Curve {
            interpolation,
            path,
            times,
            values,
            width,
        })
    }

    /// Checks that an accessor has one of the allowed shapes and can be read safely.
    fn check_accessor(
        &self,
        accessor: &gltf::Accessor,
        location: &str,
        dimensions: Dimensions,
        types: &[DataType],
        expected_count: Option<usize>,
    ) -> Result<(), ImportError> {
        let here = format!("{location} (accessors[{}])", accessor.index());
        if accessor.dimensions() != dimensions || !types.contains(&accessor.data_type()) {
            return Err(self.invalid(
                here,
                format!(
                    "expected a {dimensions:?} of {types:?}, found a {:?} of {:?}",
                    accessor.dimensions(),
                    accessor.data_type()
                ),
            ));
        }
        if accessor.count() == 0 {
            return Err(self.invalid(here, "the accessor has no elements"));
        }
        if let Some(n) = expected_count {
            if accessor.count() != n {
                return Err(self.invalid(
                    here,
                    format!(
                        "the accessor has {} elements but the primitive has {n} vertices",
                        accessor.count()
                    ),
                ));
            }
        }
        if accessor.view().is_none() && accessor.sparse().is_none() {
            // All zeros by the specification; the gltf crate cannot read that.
            return Err(self.invalid(here, "accessors without a buffer view are not supported"));
        }
        if let Some(view) = accessor.view() {
            if let Some(stride) = view.stride() {
                if stride < accessor.size() {
                    return Err(self.invalid(
                        here,
                        format!(
                            "the buffer view's stride {stride} is smaller than an element ({} bytes)",
                            accessor.size()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// One primitive as a triangle mesh, `None` (with a warning) when it is skipped.
    fn read_primitive(
        &mut self,
        primitive: &gltf::Primitive,
        buffers: &[gltf::buffer::Data],
        location: &str,
        deform: &Deform,
    ) -> Result<Option<Primitive>, ImportError> {
        let mode = primitive.mode();
        match mode {
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => {}
            Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip => {
                self.warnings.push(format!(
                    "{location}: {mode:?} primitives are not rendered and are skipped"
                ));
                return Ok(None);
            }
        }
        let Some(position_accessor) = primitive.get(&gltf::Semantic::Positions) else {
            self.warnings.push(format!(
                "{location}: the primitive has no POSITION and is skipped"
            ));
            return Ok(None);
        };
        if position_accessor.count() == 0 {
            self.warnings
                .push(format!("{location}: the primitive is empty and is skipped"));
            return Ok(None);
        }
        let path = self.path;
        let out_of_range = |what: &str, accessor: &gltf::Accessor| ImportError::Invalid {
            path: path.to_path_buf(),
            location: format!("{location}.{what} (accessors[{}])", accessor.index()),
            message: "the accessor reaches past the end of its buffer view or buffer".to_string(),
        };
        let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));

        let positions_at = format!("{location}.attributes.POSITION");
        self.check_accessor(
            &position_accessor,
            &positions_at,
            Dimensions::Vec3,
            &[DataType::F32],
            None,
        )?;
        let points: Vec<Vec3> = reader
            .read_positions()
            .ok_or_else(|| out_of_range("attributes.POSITION", &position_accessor))?
            .map(Vec3::from)
            .collect();
        let n = position_accessor.count();
        if points.len() != n {
            return Err(out_of_range("attributes.POSITION", &position_accessor));
        }
        if let Some(i) = points.iter().position(|p| !p.is_finite()) {
            return Err(self.invalid(
                positions_at,
                format!("position {i} is not finite: {}", points[i]),
            ));
        }
        let mut points = points;
        let morph = self.morph_deltas(primitive, buffers, location, &deform.weights, n)?;
        for (p, d) in points.iter_mut().zip(&morph.positions) {
            *p += *d;
        }
        let skinning = match &deform.joints {
            Some(joints) => {
                Some(self.skinning(primitive, buffers, location, joints, deform.rest, n)?)
            }
            None => None,
        };
        if let Some(blend) = &skinning {
            for (p, m) in points.iter_mut().zip(blend) {
                *p = m.transform_point3(*p);
            }
        }
        if let Some(i) = points.iter().position(|p| !p.is_finite()) {
            return Err(self.invalid(
                positions_at,
                format!("deformed position {i} is not finite: {}", points[i]),
            ));
        }

        let vertex_list: Vec<u32> = match primitive.indices() {
            Some(accessor) => {
                self.check_accessor(
                    &accessor,
                    &format!("{location}.indices"),
                    Dimensions::Scalar,
                    &[DataType::U8, DataType::U16, DataType::U32],
                    None,
                )?;
                let indices: Vec<u32> = reader
                    .read_indices()
                    .ok_or_else(|| out_of_range("indices", &accessor))?
                    .into_u32()
                    .collect();
                if indices.len() != accessor.count() {
                    return Err(out_of_range("indices", &accessor));
                }
                if let Some(k) = indices.iter().position(|&i| i as usize >= n) {
                    return Err(self.invalid(
                        format!("{location}.indices (accessors[{}])", accessor.index()),
                        format!(
                            "index {k} is {} but the primitive has only {n} vertices",
                            indices[k]
                        ),
                    ));
                }
                indices
            }
            None => (0..n as u32).collect(),
        };
        let face_vertex_indices = triangulate(mode, &vertex_list);
        if mode == Mode::Triangles && vertex_list.len() % 3 != 0 {
            self.warnings.push(format!(
                "{location}: {} vertices do not make whole triangles; the last {} are ignored",
                vertex_list.len(),
                vertex_list.len() % 3
            ));
        }
        if face_vertex_indices.is_empty() {
            self.warnings.push(format!(
                "{location}: the primitive has no triangles and is skipped"
            ));
            return Ok(None);
        }

        let normals = match primitive.get(&gltf::Semantic::Normals) {
            Some(accessor) => {
                self.check_accessor(
                    &accessor,
                    &format!("{location}.attributes.NORMAL"),
                    Dimensions::Vec3,
                    &[DataType::F32],
                    Some(n),
                )?;
                let normals: Vec<Vec3> = reader
                    .read_normals()
                    .ok_or_else(|| out_of_range("attributes.NORMAL", &accessor))?
                    .map(Vec3::from)
                    .collect();
                if normals.len() != n {
                    return Err(out_of_range("attributes.NORMAL", &accessor));
                }
                if let Some(i) = normals.iter().position(|v| !v.is_finite()) {
                    return Err(self.invalid(
                        format!("{location}.attributes.NORMAL"),
                        format!("normal {i} is not finite"),
                    ));
                }
                let mut normals = normals;
                if !morph.normals.is_empty() || skinning.is_some() {
                    for (i, nrm) in normals.iter_mut().enumerate() {
                        let mut v = *nrm + morph.normals.get(i).copied().unwrap_or(Vec3::ZERO);
                        if let Some(blend) = &skinning {
                            v = normal_matrix(blend[i]) * v;
                        }
                        *nrm = v.try_normalize().unwrap_or(*nrm);
                    }
                }
                normals
            }
            None => vertex_normals(&points, &face_vertex_indices),
        };

        let st = match primitive.get(&gltf::Semantic::TexCoords(0)) {
            Some(accessor) => {
                self.check_accessor(
                    &accessor,
                    &format!("{location}.attributes.TEXCOORD_0"),
                    Dimensions::Vec2,
                    &[DataType::F32, DataType::U8, DataType::U16],
                    Some(n),
                )?;
                let st: Vec<[f32; 2]> = reader
                    .read_tex_coords(0)
                    .ok_or_else(|| out_of_range("attributes.TEXCOORD_0", &accessor))?
                    .into_f32()
                    .collect();
                if st.len() != n {
                    return Err(out_of_range("attributes.TEXCOORD_0", &accessor));
                }
                Some(st)
            }
            None => None,
        };

        Ok(Some(Primitive::PolygonMesh {
            face_vertex_counts: vec![3; face_vertex_indices.len() / 3],
            points,
            face_vertex_indices,
            normals: Some(normals),
            st,
        }))
    }

    /// The summed, weighted morph target offsets of a primitive's positions and normals (empty
    /// lists when no target has a non-zero weight).
    fn morph_deltas(
        &self,
        primitive: &gltf::Primitive,
        buffers: &[gltf::buffer::Data],
        location: &str,
        weights: &[f32],
        n: usize,
    ) -> Result<MorphDeltas, ImportError> {
        let mut deltas = MorphDeltas::default();
        let targets: Vec<gltf::mesh::MorphTarget> = primitive.morph_targets().collect();
        if targets.is_empty() || weights.iter().all(|&w| w == 0.0) {
            return Ok(deltas);
        }
        let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
        let mut read_targets = reader.read_morph_targets();
        for (k, target) in targets.iter().enumerate() {
            let read = read_targets.next();
            let w = weights.get(k).copied().unwrap_or(0.0);
            if w == 0.0 {
                continue;
            }
            let (positions, normals, _) = read.unwrap_or((None, None, None));
            for (what, accessor, values, out) in [
                (
                    "POSITION",
                    target.positions(),
                    positions,
                    &mut deltas.positions,
                ),
                ("NORMAL", target.normals(), normals, &mut deltas.normals),
            ] {
                let Some(accessor) = accessor else {
                    continue;
                };
                let here = format!("{location}.targets[{k}].{what}");
                self.check_accessor(
                    &accessor,
                    &here,
                    Dimensions::Vec3,
                    &[DataType::F32],
                    Some(n),
                )?;
                let values: Vec<Vec3> = values
                    .ok_or_else(|| {
                        self.invalid(
                            format!("{here} (accessors[{}])", accessor.index()),
                            "the accessor reaches past the end of its buffer view or buffer",
                        )
                    })?
                    .map(Vec3::from)
                    .collect();
                if values.len() != n || values.iter().any(|v| !v.is_finite()) {
                    return Err(self.invalid(
                        format!("{here} (accessors[{}])", accessor.index()),
                        "the morph target's offsets are short or not finite",
                    ));
                }
                if out.is_empty() {
                    *out = vec![Vec3::ZERO; n];
                }
                for (o, v) in out.iter_mut().zip(values) {
                    *o += w * v;
                }
            }
        }
        Ok(deltas)
    }

    /// Each vertex's skinning matrix: its joints' matrices blended by its weights (sets
    /// `JOINTS_n`/`WEIGHTS_n` from 0 on); a vertex without weight keeps `rest`.
    fn skinning(
        &self,
        primitive: &gltf::Primitive,
        buffers: &[gltf::buffer::Data],
        location: &str,
        joints: &[Mat4],
        rest: Mat4,
        n: usize,
    ) -> Result<Vec<Mat4>, ImportError> {
        let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
        let mut blend = vec![Mat4::ZERO; n];
        let mut total = vec![0.0f32; n];
        for set in 0u32.. {
            let (Some(ja), Some(wa)) = (
                primitive.get(&gltf::Semantic::Joints(set)),
                primitive.get(&gltf::Semantic::Weights(set)),
            ) else {
                break;
            };
            let joints_at = format!("{location}.attributes.JOINTS_{set}");
            let weights_at = format!("{location}.attributes.WEIGHTS_{set}");
            self.check_accessor(
                &ja,
                &joints_at,
                Dimensions::Vec4,
                &[DataType::U8, DataType::U16],
                Some(n),
            )?;
            self.check_accessor(
                &wa,
                &weights_at,
                Dimensions::Vec4,
                &[DataType::F32, DataType::U8, DataType::U16],
                Some(n),
            )?;
            let short = |at: &str, a: &gltf::Accessor| {
                self.invalid(
                    format!("{at} (accessors[{}])", a.index()),
                    "the accessor reaches past the end of its buffer view or buffer",
                )
            };
            let js: Vec<[u16; 4]> = reader
                .read_joints(set)
                .ok_or_else(|| short(&joints_at, &ja))?
                .into_u16()
                .collect();
            let ws: Vec<[f32; 4]> = reader
                .read_weights(set)
                .ok_or_else(|| short(&weights_at, &wa))?
                .into_f32()
                .collect();
            if js.len() != n {
                return Err(short(&joints_at, &ja));
            }
            if ws.len() != n {
                return Err(short(&weights_at, &wa));
            }
            for v in 0..n {
                for c in 0..4 {
                    let w = ws[v][c];
                    if !w.is_finite() {
                        return Err(self.invalid(weights_at, format!("weight {v} is not finite")));
                    }
                    if w == 0.0 {
                        continue;
                    }
                    let j = js[v][c] as usize;
                    let Some(m) = joints.get(j) else {
                        return Err(self.invalid(
                            joints_at,
                            format!(
                                "vertex {v} uses joint {j} but the skin has {} joints",
                                joints.len()
                            ),
                        ));
                    };
                    blend[v] += *m * w;
                    total[v] += w;
                }
            }
        }
        Ok(blend
            .into_iter()
            .zip(total)
            .map(|(m, t)| if t > 0.0 { m * (1.0 / t) } else { rest })
            .collect())
    }

    /// A skin's joint matrices at time `t`: each joint's world matrix times its inverse bind
    /// matrix.
    fn joint_matrices(
        &self,
        skin: &gltf::Skin,
        document: &gltf::Document,
        buffers: &[gltf::buffer::Data],
        tracks: &[Track],
        parents: &[Option<usize>],
        t: f32,
    ) -> Result<Vec<Mat4>, ImportError> {
        let here = format!("skins[{}]", skin.index());
        let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
        let inverse_binds: Vec<Mat4> = match skin.inverse_bind_matrices() {
            Some(accessor) => {
                let at = format!("{here}.inverseBindMatrices");
                self.check_accessor(&accessor, &at, Dimensions::Mat4, &[DataType::F32], None)?;
                let reader = skin.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
                let matrices: Vec<Mat4> = reader
                    .read_inverse_bind_matrices()
                    .map(|it| it.map(|m| Mat4::from_cols_array_2d(&m)).collect())
                    .unwrap_or_default();
                if matrices.len() != joints.len() || matrices.iter().any(|m| !m.is_finite()) {
                    return Err(self.invalid(
                        format!("{at} (accessors[{}])", accessor.index()),
                        format!(
                            "expected {} finite matrices, one per joint, found {}",
                            joints.len(),
                            matrices.len()
                        ),
                    ));
                }
                matrices
            }
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        let nodes: Vec<gltf::Node> = document.nodes().collect();
        let mut out = Vec::with_capacity(joints.len());
        for (&joint, inverse_bind) in joints.iter().zip(inverse_binds) {
            let mut world = Mat4::IDENTITY;
            let mut current = Some(joint);
            let mut steps = 0;
            while let Some(i) = current {
                steps += 1;
                if steps > nodes.len() {
                    return Err(self.invalid(
                        format!("nodes[{joint}]"),
                        "the node hierarchy has a cycle above this joint",
                    ));
                }
                world = local_matrix(&nodes[i], tracks, t) * world;
                current = parents[i];
            }
            out.push(world * inverse_bind);
        }
        Ok(out)
    }

    fn convert_camera(&mut self, placed: &Placed, times: &[f32]) -> Result<Camera, ImportError> {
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

/// What a walk down the node hierarchy carries along.
struct Walk<'a, 'w> {
    times: &'w [f32],
    tracks: &'w [Track],
    ancestors: &'w mut Vec<usize>,
    placed: &'w mut Vec<Placed<'a>>,
}

/// One value per time as time samples.
fn samples<T: Copy>(times: &[f32], values: &[T]) -> TimeSamples<T> {
    times
        .iter()
        .zip(values)
        .map(|(&time, &value)| TimeSample { time, value })
        .collect()
}

/// How a primitive's shape is deformed at the first requested time.
struct Deform {
    /// Morph target weights (missing ones are 0).
    weights: Vec<f32>,
    /// The skin's joint matrices, for a skinned mesh.
    joints: Option<Vec<Mat4>>,
    /// The mesh node's world matrix, for skinned vertices without weights.
    rest: Mat4,
}

/// Weighted morph target offsets per vertex; empty when none apply.
#[derive(Default)]
struct MorphDeltas {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
}

/// Each node's parent, if any.
fn parent_indices(document: &gltf::Document) -> Vec<Option<usize>> {
    let mut parents = vec![None; document.nodes().len()];
    for node in document.nodes() {
        for child in node.children() {
            parents[child.index()] = Some(node.index());
        }
    }
    parents
}

/// The morph target weights of a node's mesh at time `t`: a "weights" channel's value, else
/// the node's `weights`, else the mesh's, else zeros.
fn morph_weights(node: &gltf::Node, mesh: &gltf::Mesh, tracks: &[Track], t: f32) -> Vec<f32> {
    let mut weights: Vec<f32> = node
        .weights()
        .or_else(|| mesh.weights())
        .map(<[f32]>::to_vec)
        .unwrap_or_default();
    for track in tracks {
        if track.node == node.index() && track.curve.path == AnimatedPath::Weights {
            weights = track.curve.sample(t);
        }
    }
    weights
}

/// The matrix that carries normals through `m`: the inverse transpose of its linear part (the
/// linear part itself when that is singular).
fn normal_matrix(m: Mat4) -> glam::Mat3 {
    let linear = glam::Mat3::from_mat4(m);
    if linear.determinant().abs() > 1e-12 {
        linear.inverse().transpose()
    } else {
        linear
    }
}

/// How a sampler interpolates between its keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Interp {
    Step,
    Linear,
    CubicSpline,
}

/// The node property an animation channel drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum AnimatedPath {
    Translation,
    Rotation,
    Scale,
    Weights,
}

/// An animation channel: the node it drives and its keys.
struct Track {
    node: usize,
    curve: Curve,
}

/// A sampler's keys: `times`, and `width` floats per output element in `values` (one element
/// per key, three for CUBICSPLINE: in-tangent, value, out-tangent).
struct Curve {
    interpolation: Interp,
    path: AnimatedPath,
    times: Vec<f32>,
    values: Vec<f32>,
    width: usize,
}

impl Curve {
    /// Output element `e`.
    fn element(&self, e: usize) -> &[f32] {
        &self.values[e * self.width..(e + 1) * self.width]
    }

    /// The value of key `k` (the middle element of a CUBICSPLINE key).
    fn key(&self, k: usize) -> &[f32] {
        match self.interpolation {
            Interp::CubicSpline => self.element(3 * k + 1),
            _ => self.element(k),
        }
    }

    /// The value at time `t`: the first key's before it, the last key's after the end, else
    /// interpolated; rotations are normalised.
    fn sample(&self, t: f32) -> Vec<f32> {
        let times = &self.times;
        let n = times.len();
        let mut out: Vec<f32> = if t <= times[0] {
            self.key(0).to_vec()
        } else if t >= times[n - 1] {
            self.key(n - 1).to_vec()
        } else {
            // times[k] <= t < times[k + 1], so the interval is not empty.
            let k = times.partition_point(|&x| x <= t) - 1;
            let dt = times[k + 1] - times[k];
            let s = (t - times[k]) / dt;
            match self.interpolation {
                Interp::Step => self.key(k).to_vec(),
                Interp::Linear if self.path == AnimatedPath::Rotation => {
                    let a = Quat::from_slice(self.key(k));
                    let b = Quat::from_slice(self.key(k + 1));
                    slerp(a, b, s).to_array().to_vec()
                }
                Interp::Linear => self
                    .key(k)
                    .iter()
                    .zip(self.key(k + 1))
                    .map(|(a, b)| a + (b - a) * s)
                    .collect(),
                Interp::CubicSpline => {
                    // The glTF specification's Hermite spline: value v, out-tangent b of key k,
                    // in-tangent a and value of key k + 1, tangents scaled by the interval.
                    let (s2, s3) = (s * s, s * s * s);
                    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                    let h10 = s3 - 2.0 * s2 + s;
                    let h01 = -2.0 * s3 + 3.0 * s2;
                    let h11 = s3 - s2;
                    let v0 = self.element(3 * k + 1);
                    let b0 = self.element(3 * k + 2);
                    let a1 = self.element(3 * (k + 1));
                    let v1 = self.element(3 * (k + 1) + 1);
                    (0..self.width)
                        .map(|i| h00 * v0[i] + h10 * dt * b0[i] + h01 * v1[i] + h11 * dt * a1[i])
                        .collect()
                }
            }
        };
        if self.path == AnimatedPath::Rotation {
            let q = Quat::from_slice(&out);
            out = q.try_normalize_quat().to_array().to_vec();
        }
        out
    }
}

/// Normalisation that keeps a degenerate quaternion as the identity.
trait TryNormalizeQuat {
    fn try_normalize_quat(self) -> Quat;
}

impl TryNormalizeQuat for Quat {
    fn try_normalize_quat(self) -> Quat {
        let len = self.length();
        if len > 1e-12 && len.is_finite() {
            self / len
        } else {
            Quat::IDENTITY
        }
    }
}

/// Spherical linear interpolation along the shorter arc, normalised.
fn slerp(a: Quat, b: Quat, s: f32) -> Quat {
    let (a, mut b) = (a.try_normalize_quat(), b.try_normalize_quat());
    let mut d = a.dot(b);
    if d < 0.0 {
        b = -b;
        d = -d;
    }
    if d > 0.9995 {
        return (a + (b - a) * s).try_normalize_quat();
    }
    let theta = d.min(1.0).acos();
    let sin = theta.sin();
    (a * (((1.0 - s) * theta).sin() / sin) + b * ((s * theta).sin() / sin)).try_normalize_quat()
}

/// A node's local matrix at time `t`, its translation, rotation and scale driven by the
/// tracks aimed at it (a node given by a `matrix` is never animated).
fn local_matrix(node: &gltf::Node, tracks: &[Track], t: f32) -> Mat4 {
    let mine = || {
        tracks
            .iter()
            .filter(|k| k.node == node.index() && k.curve.path != AnimatedPath::Weights)
    };
    match node.transform() {
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } if mine().next().is_some() => {
            let (mut tr, mut rot, mut sc) = (
                Vec3::from(translation),
                Quat::from_array(rotation),
                Vec3::from(scale),
            );
            for track in mine() {
                let v = track.curve.sample(t);
                match track.curve.path {
                    AnimatedPath::Translation => tr = Vec3::from_slice(&v),
                    AnimatedPath::Rotation => rot = Quat::from_slice(&v),
                    AnimatedPath::Scale => sc = Vec3::from_slice(&v),
                    AnimatedPath::Weights => {}
                }
            }
            Mat4::from_scale_rotation_translation(sc, rot.try_normalize_quat(), tr)
        }
        other => Mat4::from_cols_array_2d(&other.matrix()),
    }
}

/// Triangles (3 vertex indices each) of a triangle-list, -strip or -fan vertex sequence, in the
/// winding the glTF specification gives; triangles repeating a vertex are dropped.
fn triangulate(mode: Mode, v: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(v.len() * 3);
    let mut push = |a: u32, b: u32, c: u32| {
        if a != b && b != c && a != c {
            out.extend_from_slice(&[a, b, c]);
        }
    };
    match mode {
        Mode::TriangleStrip => {
            for i in 0..v.len().saturating_sub(2) {
                if i % 2 == 0 {
                    push(v[i], v[i + 1], v[i + 2]);
                } else {
                    push(v[i], v[i + 2], v[i + 1]);
                }
            }
        }
        Mode::TriangleFan => {
            for i in 0..v.len().saturating_sub(2) {
                push(v[i + 1], v[i + 2], v[0]);
            }
        }
        _ => {
            for t in v.chunks_exact(3) {
                push(t[0], t[1], t[2]);
            }
        }
    }
    out
}

/// Per-vertex normals: the area-weighted sum of the normals of the triangles using each vertex.
/// A vertex no triangle gives a direction gets +Y.
fn vertex_normals(points: &[Vec3], triangles: &[u32]) -> Vec<Vec3> {
    let mut normals = vec![Vec3::ZERO; points.len()];
    for t in triangles.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        // Twice the triangle's area times its unit normal.
        let n = (points[b] - points[a]).cross(points[c] - points[a]);
        normals[a] += n;
        normals[b] += n;
        normals[c] += n;
    }
    normals
        .into_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Y))
        .collect()
}

/// A glTF material as a metallic-roughness material; the texture kinds it uses are added to
/// `texture_kinds` (once each).
fn convert_material(m: &gltf::Material, texture_kinds: &mut Vec<&'static str>) -> Material {
    let pbr = m.pbr_metallic_roughness();
    let mut note = |kind: &'static str, used: bool| {
        if used && !texture_kinds.contains(&kind) {
            texture_kinds.push(kind);
        }
    };
    note("baseColorTexture", pbr.base_color_texture().is_some());
    note(
        "metallicRoughnessTexture",
        pbr.metallic_roughness_texture().is_some(),
    );
    note("normalTexture", m.normal_texture().is_some());
    note("occlusionTexture", m.occlusion_texture().is_some());
    note("emissiveTexture", m.emissive_texture().is_some());
    let [r, g, b, a] = pbr.base_color_factor();
    let strength = m.emissive_strength().unwrap_or(1.0);
    let opacity = match m.alpha_mode() {
        gltf::material::AlphaMode::Blend => a,
        _ => 1.0,
    };
    Material {
        name: m.name().map_or_else(
            || format!("material{}", m.index().unwrap_or(0)),
            str::to_string,
        ),
        model: MaterialModel::MetallicRoughness {
            base_color: Vec3::new(r, g, b),
            metallic: pbr.metallic_factor(),
            roughness: pbr.roughness_factor(),
            emissive: Vec3::from(m.emissive_factor()) * strength,
        },
        opacity: Vec3::splat(opacity),
    }
}

/// A `KHR_lights_punctual` light placed by the world matrix of its node.
fn convert_light(light: &gltf::khr_lights_punctual::Light, world: Mat4) -> Light {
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
        },
        gltf::khr_lights_punctual::Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => Light::Spot {
            position,
            direction,
            power_w,
            outer_deg: outer_cone_angle.to_degrees(),
            inner_deg: inner_cone_angle.to_degrees(),
            color,
        },
        gltf::khr_lights_punctual::Kind::Directional => Light::Distant {
            direction,
            irradiance: intensity / LUMENS_PER_WATT,
            color,
        },
    }
}
