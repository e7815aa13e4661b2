//! reyes: a Reyes (micropolygon) renderer.
//!
//! The pipeline, one module per stage, each with its interface documented at its top:
//!
//! 1. [`scene`] turns a [`reyes_scene::SceneDescription`] into camera-space
//!    primitives, a camera that projects to raster space, lights and materials.
//! 2. [`primitives`] is the closed set of surface types (bicubic and bilinear patches) behind one
//!    interface: bound, split, dice.
//! 3. [`dicing`] decides split-or-dice from projected size against the shading rate (kept apart
//!    from doing it) and holds the structure-of-arrays [`dicing::Grid`].
//! 4. [`shading`] displaces and shades grids per vertex; lights trace shadow rays through
//!    [`raytrace`], a BVH over the scene tessellated once per frame.
//! 5. [`hiding`] point-samples micropolygons at stratified (x, y, time, lens) samples.
//! 6. [`buckets`] sorts primitives into screen buckets and renders them in parallel, handing the
//!    pieces of split primitives and diced grids on to the later buckets they touch.
//! 7. [`film`] filters samples into pixels and writes EXR and PNG.
//!
//! [`texture`] holds the mip-mapped, filtered textures shaders read.
//!
//! [`render::render`] runs them all; [`stats::Stats`] reports what they did.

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
