//! Hiding: which micropolygon each sample sees.
//!
//! Interface: the hand-off to the hider is its own. [`ShadedGrid::new`] turns a displaced,
//! shaded grid into what the hider needs (raster positions per motion key, back faces culled,
//! AOVs, a tight bound over the shutter and a bound grown for the lens). A bucket makes a
//! [`SampleBuffer`] over its sample region (its pixels plus the filter's reach), each sample
//! carrying its raster position, time and lens position from the deterministic [`pattern`]
//! (made per pixel, stratified in all four together); [`SampleBuffer::insert_grid`] point-samples every micropolygon of a
//! [`ShadedGrid`] against the samples its raster bound covers and keeps, per sample, the nearest
//! opaque hit and, in front of it, a depth-sorted list of transparent hits (the A-buffer);
//! [`SampleBuffer::composite`] composites the lists front to back once the bucket is sampled.
//! Results are per sample, so the pixel filter may reach across bucket edges.
//!
//! A sample's depth (what [`SampleBuffer::occludes`] reads) is that of its nearest opaque hit,
//! or where its transparent points' accumulated opacity reaches [`OPACITY_THRESHOLD`]:
//! transparent surfaces never hide anything below that threshold.
//!
//! Files: `grid.rs` (the shaded grid), `buffer.rs` (the samples and the sampler), `abuffer.rs`
//! (the visible-point lists and compositing),
//! `lanes.rs` (point-in-micropolygon tests for a block of samples at once), `micropolygon.rs`
//! (the same test one sample at a time: the specification the block test is checked against), `motion.rs` (the five-dimensional sampler for
//! grids that move or are seen through a lens), `pattern/` (the samples' coordinates).

mod abuffer;
mod buffer;
mod grid;
mod lanes;
#[cfg(test)]
mod micropolygon;
mod motion;
pub mod pattern;

pub use abuffer::{SeenPoint, VisibleCounts, OPACITY_THRESHOLD};
pub use buffer::{Interpolation, SampleBuffer, SampleCounts, SampleRun};
pub use grid::{project, Aovs, GridKey, KeysExtent, ProjectedKeys, ShadedGrid};
pub use motion::{LensShift, TimeBins, View, MAX_TIME_INTERVALS};
