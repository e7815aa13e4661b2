//! The scene stage: a scene description made ready to render.
//!
//! Interface: [`Scene::build`] takes a [`SceneDescription`] (whatever file it came from) and
//! returns the [`Camera`], the lights moved to camera space, the objects' materials and the
//! top-level [`Primitive`]s in camera space, one control net per motion key.

pub mod camera;
mod geometry;
pub mod subdivision;

use std::sync::Arc;

use reyes_importers::scene::{Material as MaterialDesc, Options, SceneDescription};

pub use camera::Camera;

use crate::primitives::Primitive;
use crate::shading::{Displacement, Light, Material};

/// What an object of the scene brings to shading.
#[derive(Debug, Clone)]
pub struct RenderObject {
    /// The object's name, for messages.
    pub name: String,
    /// Its surface material.
    pub material: Material,
    /// Its displacement shader, run on every grid before surface shading.
    pub displacement: Option<Arc<dyn Displacement>>,
    /// Its material's opacity per channel (1 opaque): how much it blocks shadow rays.
    pub opacity: glam::Vec3,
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
    /// Top-level primitives in camera space.
    pub primitives: Vec<Primitive>,
    /// What converting subdivision meshes took.
    pub subdivision: subdivision::SubdivisionStats,
    /// What building the primitives warned about (cage problems OpenSubdiv works around).
    pub warnings: Vec<String>,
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
        let options = desc.options.clone();
        let camera = Camera::new(&desc.camera, options.resolution);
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
        let mut objects = Vec::with_capacity(desc.objects.len());
        let mut primitives = Vec::new();
        let mut subdivision = Default::default();
        for (index, obj) in desc.objects.iter().enumerate() {
            let material = match obj.material {
                None => &default,
                Some(m) => desc.materials.get(m).ok_or_else(|| SceneError {
                    object: obj.name.clone(),
                    message: format!("material index {m} out of range"),
                })?,
            };
            objects.push(RenderObject {
                name: obj.name.clone(),
                material: material.model,
                displacement: None,
                opacity: material.opacity,
            });
            geometry::primitives(
                obj,
                index as u32,
                &camera,
                options.shading_rate,
                &mut primitives,
                &mut subdivision,
            )
            .map_err(|message| SceneError {
                object: obj.name.clone(),
                message,
            })?;
        }
        Ok(Scene {
            options,
            camera,
            lights,
            objects,
            primitives,
            subdivision: subdivision.0,
            warnings: subdivision.1,
        })
    }

    /// Gives `object` a displacement shader, growing its primitives' bounds by the shader's
    /// bound (given in camera-space units).
    pub fn set_displacement(&mut self, object: u32, shader: Arc<dyn Displacement>) {
        let bound = shader.bound();
        for p in &mut self.primitives {
            let attr = match p {
                Primitive::Bicubic(b) => &mut b.attr,
                Primitive::Bilinear(b) => &mut b.attr,
            };
            if attr.object == object {
                attr.displacement_bound = bound;
            }
        }
        self.objects[object as usize].displacement = Some(shader);
    }
}
