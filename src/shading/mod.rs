//! Shading: displacement, then surface shading, per grid vertex.
//!
//! Interface: [`displace`] runs an object's [`Displacement`] over a grid before anything else
//! sees it; [`shade_grid`] runs its [`SurfaceShader`] (the built-in [`StandardSurface`] or a
//! user's) to get outgoing radiance and opacity per vertex under the scene's lights. Both
//! shader traits take the whole grid and write one value per vertex: data-parallel loops over
//! the grid's arrays. Everything is in camera space; lights are moved there once per frame.

mod displacement;
mod lights;
mod materials;
mod surface;

pub use displacement::{displace, Displacement, DisplacementMap};
pub use lights::Light;
pub use materials::StandardSurface;
pub use surface::{shade_grid, ShadingContext, SurfaceOutput, SurfaceShader};
