//! Shading: displacement, then surface shading, per grid vertex.
//!
//! Interface: [`displace`] runs an object's [`Displacement`] over a grid before anything else
//! sees it; [`shade_grid`] turns a grid into outgoing radiance per vertex with the object's
//! material under the scene's lights, which bring their own (ray-traced) shadows. Both are data-parallel loops over the grid's arrays.
//! Everything is in camera space; lights are moved there once per frame.

mod area_lights;
mod displacement;
mod dome;
mod lights;
mod materials;

pub use displacement::{displace, Displacement};
pub use dome::LatLong;
pub use lights::{Light, DEFAULT_LIGHT_SAMPLES};
pub use materials::{shade_grid, Material};
