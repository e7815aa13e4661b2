//! A diced grid on its way to the buckets that sample it, shaded at most once: at once when the
//! hider needs its shaded form to bound it (it moves, or is seen through a lens), else by the
//! first bucket that finds it not hidden behind what it has already sampled, or never.
//!
//! Buckets sample their grids nearest first, so a grid wholly behind surfaces already sampled
//! in every bucket it touches is never shaded (the hidden-grid test, before shading). Which
//! bucket shades a grid may depend on the threads' timing, but not whether it is shaded, nor
//! what shading gives: the image stays the same whatever the bucket size and thread count.

use std::sync::{Mutex, OnceLock};

use glam::Vec3;

use crate::grid::Grid;
use crate::hiding::ShadedGrid;
use crate::math::Rect;

/// A grid displaced and projected, not yet shaded.
#[derive(Debug)]
pub(super) struct Prepared {
    /// The displaced grid.
    pub grid: Grid,
    /// Its vertices' raster positions and depths at the shading key.
    pub raster: Vec<Vec3>,
}

impl Prepared {
    /// Bytes held, for the memory statistics.
    pub fn bytes(&self) -> usize {
        self.grid.bytes() + self.raster.len() * 12
    }
}

/// A grid the buckets it touches share, shaded or waiting to be.
#[derive(Debug)]
pub(super) struct PendingGrid {
    /// Raster bound of everything it may cover (through the lens and over the shutter).
    pub bound: Rect,
    /// Nearest depth of any of its vertices.
    pub depth_min: f32,
    /// Whether its shader promises full opacity, so that what it covers hides what is behind.
    pub opaque: bool,
    /// Its micropolygons, for the statistics.
    pub micropolygons: usize,
    unshaded: Mutex<Option<Prepared>>,
    shaded: OnceLock<ShadedGrid>,
}

impl PendingGrid {
    /// A grid shaded already.
    pub fn shaded(grid: ShadedGrid, opaque: bool) -> PendingGrid {
        PendingGrid {
            bound: grid.lens_bound,
            depth_min: grid.depth_min,
            opaque,
            micropolygons: grid.nu * grid.nv,
            unshaded: Mutex::new(None),
            shaded: OnceLock::from(grid),
        }
    }

    /// A grid that neither moves nor is seen through a lens, to be shaded when a bucket first
    /// finds it not hidden: its bound and depth are its shading-key vertices', as its shaded
    /// form's would be.
    pub fn deferred(prepared: Prepared, opaque: bool) -> PendingGrid {
        let bound = prepared
            .raster
            .iter()
            .fold(Rect::EMPTY, |r, p| r.include(p.truncate()));
        let depth_min = prepared
            .raster
            .iter()
            .fold(f32::INFINITY, |m, p| m.min(p.z));
        PendingGrid {
            bound,
            depth_min,
            opaque,
            micropolygons: prepared.grid.micropolygons(),
            unshaded: Mutex::new(Some(prepared)),
            shaded: OnceLock::new(),
        }
    }

    /// The shaded grid, shading it with `shade` if no bucket has yet.
    pub fn get_or_shade(&self, shade: impl FnOnce(Prepared) -> ShadedGrid) -> &ShadedGrid {
        self.shaded.get_or_init(|| {
            let prepared = self
                .unshaded
                .lock()
                .expect("pending grid lock")
                .take()
                .expect("a grid not shaded is still prepared");
            shade(prepared)
        })
    }

    /// Whether it has been shaded.
    pub fn is_shaded(&self) -> bool {
        self.shaded.get().is_some()
    }

    /// Bytes held now: the shaded grid's, or the prepared one's while it waits.
    pub fn bytes(&self) -> usize {
        match self.shaded.get() {
            Some(g) => g.bytes(),
            None => self
                .unshaded
                .lock()
                .expect("pending grid lock")
                .as_ref()
                .map_or(0, Prepared::bytes),
        }
    }
}
