//! Shading: displacement, then surface shading, per grid vertex.
//!
//! Interface: [`displace`] runs an object's [`Displacement`] over a grid before anything else
//! sees it; [`shade_grid`] turns a grid into outgoing radiance per vertex with the object's
//! material under the scene's lights. Both are data-parallel loops over the grid's arrays.
//! Everything is in camera space; lights are moved there once per frame.

mod displacement;
mod lights;
mod materials;

pub use displacement::{displace, Displacement};
pub use lights::Light;
pub use materials::{shade_grid, Material};
