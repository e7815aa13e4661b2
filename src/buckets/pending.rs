//! A grid on its way to the buckets that sample it, diced and shaded at most once: at once when
//! the hider needs its shaded form to bound it (it moves, or is seen through a lens), else diced
//! by the first bucket that finds its primitive's bound not hidden behind what it has already
//! sampled, shaded by the first that finds the diced grid's own bound not hidden, or never.
//!
//! Buckets sample their grids nearest first, so a grid wholly behind surfaces already sampled
//! in every bucket it touches is never diced (or, when only its tighter diced bound is hidden,
//! never shaded): the hidden-grid test, before dicing and before shading. Which bucket dices
//! or shades a grid may depend on the threads' timing, but not whether it is diced or shaded,
//! nor what they give: the image stays the same whatever the bucket size and thread count.

use std::sync::{Mutex, OnceLock};

use glam::Vec3;

use crate::grid::Grid;
use crate::hiding::ShadedGrid;
use crate::math::Rect;
use crate::primitives::Primitive;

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

    /// The raster bound of its vertices and their nearest depth: what the hidden-grid test
    /// needs of it.
    fn extent(&self) -> Extent {
        let bound = self
            .raster
            .iter()
            .fold(Rect::EMPTY, |r, p| r.include(p.truncate()));
        let depth_min = self.raster.iter().fold(f32::INFINITY, |m, p| m.min(p.z));
        Extent { bound, depth_min }
    }
}

/// Where a grid may be seen: its raster bound and its nearest depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Extent {
    /// Raster bound of everything it may cover.
    pub bound: Rect,
    /// Nearest depth of any of it.
    pub depth_min: f32,
}

/// A primitive to be diced into `nu` × `nv` micropolygons when a bucket first needs it.
#[derive(Debug)]
pub(super) struct Undiced {
    /// The primitive, split to its final size.
    pub primitive: Primitive,
    /// Micropolygons along u.
    pub nu: usize,
    /// Micropolygons along v.
    pub nv: usize,
}

/// What a grid not yet shaded holds.
#[derive(Debug)]
enum Waiting {
    /// The primitive, not diced yet.
    Undiced(Undiced),
    /// The grid, diced, displaced and projected.
    Prepared(Prepared),
}

/// A grid the buckets it touches share: to be diced, to be shaded, or shaded.
#[derive(Debug)]
pub(super) struct PendingGrid {
    /// Raster bound of everything it may cover (through the lens and over the shutter) and its
    /// nearest depth: the primitive's until it is diced, its own after.
    pub extent: Extent,
    /// Whether its shader promises full opacity, so that what it covers hides what is behind.
    pub opaque: bool,
    /// Its micropolygons, for the statistics.
    pub micropolygons: usize,
    waiting: Mutex<Option<Waiting>>,
    /// Once diced: the grid's own extent, or `None` when it was dropped (wholly facing away).
    diced: OnceLock<Option<Extent>>,
    shaded: OnceLock<ShadedGrid>,
}

impl PendingGrid {
    /// A grid shaded already.
    pub fn shaded(grid: ShadedGrid, opaque: bool) -> PendingGrid {
        let extent = Extent {
            bound: grid.lens_bound,
            depth_min: grid.depth_min,
        };
        PendingGrid {
            extent,
            opaque,
            micropolygons: grid.nu * grid.nv,
            waiting: Mutex::new(None),
            diced: OnceLock::from(Some(extent)),
            shaded: OnceLock::from(grid),
        }
    }

    /// A primitive that neither moves nor is seen through a lens, to be diced when a bucket
    /// first finds `extent` (the primitive's) not hidden.
    pub fn undiced(undiced: Undiced, extent: Extent, opaque: bool) -> PendingGrid {
        PendingGrid {
            extent,
            opaque,
            micropolygons: undiced.nu * undiced.nv,
            waiting: Mutex::new(Some(Waiting::Undiced(undiced))),
            diced: OnceLock::new(),
            shaded: OnceLock::new(),
        }
    }

    /// The diced grid's extent, dicing it with `dice` if no bucket has yet; `None` when `dice`
    /// dropped it (nothing of it can be seen).
    pub fn get_or_dice(&self, dice: impl FnOnce(Undiced) -> Option<Prepared>) -> Option<Extent> {
        *self.diced.get_or_init(|| {
            let mut waiting = self.waiting.lock().expect("pending grid lock");
            let Some(Waiting::Undiced(undiced)) = waiting.take() else {
                unreachable!("a grid not diced holds its primitive");
            };
            let prepared = dice(undiced)?;
            let extent = prepared.extent();
            *waiting = Some(Waiting::Prepared(prepared));
            Some(extent)
        })
    }

    /// The shaded grid, shading it with `shade` if no bucket has yet. Only for a grid diced
    /// and not dropped ([`PendingGrid::get_or_dice`] gave an extent).
    pub fn get_or_shade(&self, shade: impl FnOnce(Prepared) -> ShadedGrid) -> &ShadedGrid {
        self.shaded.get_or_init(|| {
            let waiting = self.waiting.lock().expect("pending grid lock").take();
            let Some(Waiting::Prepared(prepared)) = waiting else {
                unreachable!("a grid diced and not shaded is still prepared");
            };
            shade(prepared)
        })
    }

    /// Whether it has been diced (whether or not it was then dropped).
    pub fn is_diced(&self) -> bool {
        self.diced.get().is_some()
    }

    /// Whether it was diced and kept: neither dropped nor left undiced.
    pub fn is_kept(&self) -> bool {
        matches!(self.diced.get(), Some(Some(_)))
    }

    /// Whether it has been shaded.
    pub fn is_shaded(&self) -> bool {
        self.shaded.get().is_some()
    }

    /// Bytes of grid data held now: the shaded grid's, or the prepared one's while it waits (a
    /// primitive waiting to be diced counts as none).
    pub fn bytes(&self) -> usize {
        match self.shaded.get() {
            Some(g) => g.bytes(),
            None => match &*self.waiting.lock().expect("pending grid lock") {
                Some(Waiting::Prepared(p)) => p.bytes(),
                _ => 0,
            },
        }
    }
}
