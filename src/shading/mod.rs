//! Shading: displacement, then surface shading, per grid vertex.
//!
//! Interface: [`displace`] runs an object's [`Displacement`] over a grid before anything else
//! sees it; [`shade_grid`] runs its [`SurfaceShader`] (the built-in [`StandardSurface`] or a
//! user's) to get outgoing radiance and opacity per vertex under the scene's lights, which bring
//! their own shadows through the [`Visibility`] interface (which the ray tracer implements). Both shader traits take the whole grid and write one value
//! per vertex: data-parallel loops over the grid's arrays. Everything is in camera space; lights
//! are moved there once per frame.

mod area_lights;
mod displacement;
mod dome;
mod ggx_energy;
mod light_sequence;
mod lights;
mod materials;
mod surface;
mod visibility;

pub use displacement::{displace, Displacement, DisplacementMap};
pub use dome::LatLong;
pub use lights::{Light, DEFAULT_LIGHT_SAMPLES};
pub use materials::StandardSurface;
pub use surface::{shade_grid, CoverageHint, ShadingContext, Side, SurfaceOutput, SurfaceShader};
pub use visibility::Visibility;
