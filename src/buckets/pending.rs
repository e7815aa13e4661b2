//! A grid on its way to the buckets that sample it, diced and shaded at most once: diced by the
//! first bucket that finds its primitive's bound (over the shutter, grown by the circle of
//! confusion) not hidden behind what it has already sampled, shaded by the first that finds the
//! diced grid's own bound (likewise over its keys and through the lens) not hidden, or never.
//!
//! Buckets sample their grids nearest first, so a grid wholly behind surfaces already sampled
//! in every bucket it touches is never diced (or, when only its tighter diced bound is hidden,
//! never shaded): the hidden-grid test, before dicing and before shading. A depth already
//! sampled is nearer than anything the grid holds at any time, so the test holds for samples at
//! every time and lens position. Which bucket dices
//! or shades a grid may depend on the threads' timing, but not whether it is diced or shaded,
//! nor what they give: the image stays the same whatever the bucket size and thread count.

use std::sync::{Mutex, OnceLock};

use crate::grid::Grid;
use crate::hiding::{ProjectedKeys, ShadedGrid};
use crate::math::Rect;
use crate::primitives::Primitive;

/// A grid displaced and projected, not yet shaded.
#[derive(Debug)]
pub(super) struct Prepared {
    /// The displaced grid.
    pub grid: Grid,
    /// Its keys projected, and where they reach over the shutter, through the lens: what the
    /// hidden-grid test asks of it before shading, and the hider's bounds once shaded.
    pub projected: ProjectedKeys,
}

impl Prepared {
    /// Its extent for the hidden-grid test.
    pub fn extent(&self) -> Extent {
        Extent {
            bound: self.projected.extent.lens_bound,
            depth_min: self.projected.extent.depth_min,
        }
    }

    /// Bytes held, for the memory statistics.
    pub fn bytes(&self) -> usize {
        self.grid.bytes() + self.projected.bytes()
    }
}

/// What dicing a pending grid gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Diced {
    /// Nothing of it can be seen (it wholly faces away on a single-sided surface): dropped.
    Dropped,
    /// Kept, with the grid's own extent ([`Prepared::extent`]).
    Kept(Extent),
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
    /// Once diced: whether it was kept, and its own extent.
    diced: OnceLock<Diced>,
    shaded: OnceLock<ShadedGrid>,
}

impl PendingGrid {
    /// A primitive to be diced when a bucket first finds `extent` (the primitive's) not
    /// hidden.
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

    /// What dicing gave, dicing it with `dice` if no bucket has yet (`dice` gives `None` for
    /// a grid it drops).
    pub fn get_or_dice(&self, dice: impl FnOnce(Undiced) -> Option<Prepared>) -> Diced {
        *self.diced.get_or_init(|| {
            let mut waiting = self.waiting.lock().expect("pending grid lock");
            let Some(Waiting::Undiced(undiced)) = waiting.take() else {
                unreachable!("a grid not diced holds its primitive");
            };
            let Some(prepared) = dice(undiced) else {
                return Diced::Dropped;
            };
            let extent = prepared.extent();
            *waiting = Some(Waiting::Prepared(prepared));
            Diced::Kept(extent)
        })
    }

    /// The shaded grid, shading it with `shade` if no bucket has yet. Only for a grid diced
    /// and kept ([`PendingGrid::get_or_dice`] gave [`Diced::Kept`]).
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
        matches!(self.diced.get(), Some(Diced::Kept(_)))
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
