//! reyes: a Reyes (micropolygon) renderer.
//!
//! The library takes a [`reyes_scene::SceneDescription`] (whatever file it came from; the file
//! readers are the `reyes-importers` crate, which only the `reyes` binary uses) and renders it.
//! One module per stage, each with its interface documented at its top; a stage names only the
//! stages below it (`docs/architecture.md`, checked by `tests/architecture.rs`):
//!
//! - ground types: [`math`], [`grid`] (the structure-of-arrays [`grid::Grid`]), [`camera`]
//!   (motion keys, projection, shutter, lens) and [`texture`] (mip-mapped, filtered textures);
//! - [`primitives`]: the closed set of surface types (bicubic and bilinear patches) behind one
//!   interface: bound, split, dice;
//! - [`dicing`]: the split-or-dice decision from projected size against the shading rate, kept
//!   apart from doing it;
//! - [`shading`]: displacement and per-vertex shading of grids, lights, and the
//!   [`shading::Visibility`] interface lights ask for shadows;
//! - [`raytrace`]: the shadow BVH, which implements [`shading::Visibility`];
//! - [`hiding`]: the shaded grid as the hider needs it, and point-sampling micropolygons at
//!   stratified (x, y, time, lens) samples;
//! - [`film`]: pixel filters, [`film::Image`], EXR and PNG;
//! - [`scene`]: a description made ready (camera-space primitives, lights, shaders);
//! - [`buckets`]: primitives sorted into screen buckets and rendered in parallel;
//! - [`render::render`] runs them all; [`stats::Stats`] reports what they did.

#![warn(missing_docs)]

pub mod buckets;
pub mod camera;
pub mod dicing;
pub mod film;
pub mod grid;
pub mod hiding;
pub mod math;
pub mod primitives;
pub mod raytrace;
pub mod render;
pub mod scene;
pub mod shading;
pub mod stats;
pub mod texture;
