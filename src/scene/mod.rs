//! The scene stage: a scene description made ready to render.
//!
//! Interface: [`Scene::build`] takes a [`SceneDescription`] (whatever file it came from) and
//! returns the [`Camera`], the lights moved to camera space, the objects' materials and the
//! top-level [`Primitive`]s in camera space, one control net per motion key (the keys are the
//! shutter's ends and the camera's, object's and deformation's samples between them).
//! [`Scene::build_cached`] does the same with a [`SceneCache`] kept across the frames of a
//! sequence, so textures are decoded and patch tables built once.

mod geometry;
mod shape;
pub mod subdivision;

use std::sync::Arc;

use reyes_scene::time::{motion_times, sample_times};
use reyes_scene::{Material as MaterialDesc, Options, SceneDescription};

use crate::camera::Camera;

use crate::primitives::{DiceRate, Primitive};
use crate::shading::{Displacement, DisplacementMap, Light, StandardSurface, SurfaceShader};
use crate::texture::TextureCache;

pub use subdivision::PatchTables;

/// What building a scene keeps for the next one: decoded textures (by image, so an embedded
/// image read again from the same file is found) and OpenSubdiv patch tables (by topology).
/// A sequence renders every frame through one, so a turntable or an animation decodes its
/// textures and refines its cages once; a frame is the same image with or without it.
#[derive(Debug, Default)]
pub struct SceneCache {
    textures: TextureCache,
    patch_tables: PatchTables,
}

impl SceneCache {
    /// Bytes of the decoded textures held.
    pub fn texture_bytes(&self) -> usize {
        self.textures.bytes()
    }
}

/// What an object of the scene brings to shading.
#[derive(Debug, Clone)]
pub struct RenderObject {
    /// The object's name, for messages.
    pub name: String,
    /// Its surface shader (its material's [`StandardSurface`] unless replaced).
    pub surface: Arc<dyn SurfaceShader>,
    /// Its displacement shader, run on every grid before surface shading.
    pub displacement: Option<Arc<dyn Displacement>>,
    /// Its material's opacity per channel (1 opaque): how much it blocks shadow rays.
    pub opacity: glam::Vec3,
    /// The times of its motion keys (the shutter's ends and its camera's, transform's and
    /// deformation's samples between), one per key of its primitives: the shading time first,
    /// then the others in time order (see `shading_key_first`).
    pub key_times: Vec<f32>,
}

/// A scene ready for the buckets.
#[derive(Debug)]
pub struct Scene {
    /// The render options.
    pub options: Options,
    /// The camera.
    pub camera: Camera,
    /// Lights in camera space.
    pub lights: Vec<Light>,
    /// Objects, indexed by the primitives' `object` attribute.
    pub objects: Vec<RenderObject>,
    /// The shading rate as dicing uses it (made once, from the options).
    pub dice_rate: DiceRate,
    /// Top-level primitives in camera space.
    pub primitives: Vec<Primitive>,
    /// What converting subdivision meshes took.
    pub subdivision: subdivision::SubdivisionStats,
    /// Bytes of texture memory the materials' textures take.
    pub texture_bytes: usize,
    /// Distinct texture images loaded.
    pub texture_images: usize,
    /// Problems met preparing the scene that do not stop the render (cage problems OpenSubdiv
    /// works around, textures that could not be read, ...).
    pub warnings: Vec<String>,
}

/// An object's motion keys with the shading key first: `times` (ascending) when nothing moves
/// (one time), else the shading time followed by the others in order. Key 0 is where grids are
/// shaded and shadows cast; the hider orders keys by time itself.
fn shading_key_first(times: Vec<f32>, shading_time: f32) -> Vec<f32> {
    if times.len() < 2 {
        return times;
    }
    let mut keys = vec![shading_time];
    keys.extend(times.into_iter().filter(|&t| t != shading_time));
    keys
}

/// A scene description that cannot be rendered.
#[derive(Debug, thiserror::Error)]
#[error("object '{object}': {message}")]
pub struct SceneError {
    /// The object at fault.
    pub object: String,
    /// What is wrong with it.
    pub message: String,
}

impl Scene {
    /// Prepares `desc` for rendering.
    pub fn build(desc: &SceneDescription) -> Result<Scene, SceneError> {
        Scene::build_cached(desc, &mut SceneCache::default())
    }

    /// Prepares `desc` for rendering with the textures and patch tables `cache` holds from
    /// earlier frames, adding what this one needs. The warnings of images that fail are given
    /// by the first frame that meets them.
    pub fn build_cached(
        desc: &SceneDescription,
        cache: &mut SceneCache,
    ) -> Result<Scene, SceneError> {
        let warnings_before = cache.textures.warnings.len();
        let options = desc.options.clone();
        let camera = Camera::new(&desc.camera, options.resolution);
        let dice_rate =
            DiceRate::new(options.shading_rate).with_motion_factor(options.motion_factor);
        let lights = desc
            .lights
            .iter()
            .enumerate()
            .map(|(i, l)| {
                Light::new(l, &camera.world_to_camera)
                    .map(|l| l.with_samples(options.light_samples))
                    .map_err(|message| SceneError {
                        object: format!("lights[{i}]"),
                        message,
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let default = MaterialDesc::default_surface();
        // One shader per material, sharing the sequence's textures.
        let textures = &mut cache.textures;
        let shaders: Vec<Arc<dyn SurfaceShader>> = desc
            .materials
            .iter()
            .map(|m| Arc::new(StandardSurface::new(m, textures)) as Arc<dyn SurfaceShader>)
            .collect();
        let default_shader: Arc<dyn SurfaceShader> =
            Arc::new(StandardSurface::new(&default, textures));
        let mut objects = Vec::with_capacity(desc.objects.len());
        let mut primitives = Vec::new();
        let mut subdivision = Default::default();
        for (index, obj) in desc.objects.iter().enumerate() {
            let surface = match obj.material {
                None => default_shader.clone(),
                Some(m) => shaders.get(m).cloned().ok_or_else(|| SceneError {
                    object: obj.name.clone(),
                    message: format!("material index {m} out of range"),
                })?,
            };
            let first = primitives.len();
            let key_times = shading_key_first(
                motion_times(
                    camera.shutter,
                    &[
                        &sample_times(&desc.camera.camera_to_world),
                        &sample_times(&obj.object_to_world),
                        &sample_times(&obj.deformation),
                    ],
                ),
                camera.shading_time,
            );
            let to_camera = geometry::object_to_camera(obj, &camera, &key_times);
            geometry::primitives(
                obj,
                index as u32,
                &key_times,
                &to_camera,
                &camera,
                dice_rate,
                &mut primitives,
                &mut subdivision,
                &mut cache.patch_tables,
            )
            .map_err(|message| SceneError {
                object: obj.name.clone(),
                message,
            })?;
            // The material's displacement, in this object's camera-space units.
            let displacement = obj.material.and_then(|m| {
                let material = &desc.materials[m];
                let d = material.displacement.as_ref()?;
                let units = glam::Mat3::from_mat4(*to_camera.first()?)
                    .to_cols_array_2d()
                    .iter()
                    .map(|c| glam::Vec3::from_array(*c).length())
                    .fold(0.0f32, f32::max);
                let map = DisplacementMap::new(d, units, &mut cache.textures, &material.name);
                Some(Arc::new(map) as Arc<dyn Displacement>)
            });
            if let Some(d) = &displacement {
                for p in &mut primitives[first..] {
                    p.attributes_mut().displacement_bound = d.bound();
                }
            }
            let opacity = obj
                .material
                .map_or(default.opacity, |m| desc.materials[m].opacity);
            objects.push(RenderObject {
                name: obj.name.clone(),
                surface,
                displacement,
                opacity,
                key_times,
            });
        }
        Ok(Scene {
            options,
            camera,
            dice_rate,
            lights,
            objects,
            primitives,
            subdivision: subdivision.0,
            texture_bytes: cache.textures.bytes(),
            texture_images: cache.textures.images(),
            warnings: subdivision
                .1
                .into_iter()
                .chain(cache.textures.warnings[warnings_before..].iter().cloned())
                .collect(),
        })
    }

    /// Gives `object` a surface shader in place of its material's (a custom shader).
    pub fn set_surface(&mut self, object: u32, shader: Arc<dyn SurfaceShader>) {
        self.objects[object as usize].surface = shader;
    }

    /// Gives `object` a displacement shader, growing its primitives' bounds by the shader's
    /// bound (given in camera-space units).
    pub fn set_displacement(&mut self, object: u32, shader: Arc<dyn Displacement>) {
        let bound = shader.bound();
        for p in &mut self.primitives {
            let attr = p.attributes_mut();
            if attr.object == object {
                attr.displacement_bound = bound;
            }
        }
        self.objects[object as usize].displacement = Some(shader);
    }
}
