//! Hiding: which micropolygon each sample sees.
//!
//! Interface: a bucket makes a [`SampleBuffer`] over its sample region (its pixels plus the
//! filter's reach), each sample already carrying its raster position, time and lens position
//! from the deterministic [`pattern`]; [`SampleBuffer::insert_grid`] point-samples every
//! micropolygon of a [`ShadedGrid`] against the samples its raster bound covers and keeps, per
//! sample, the nearest opaque hit. Results are per sample, so the pixel filter may reach across
//! bucket edges and one sample's list can later hold several transparent hits.

pub mod pattern;
mod sampler;

pub use sampler::{Interpolation, SampleBuffer, SampleCounts, ShadedGrid};
