//! The split budget: how many splits a frame, and each object in it, may make.
//!
//! A surface too large for single precision near the camera can split without end, its halves
//! no smaller on screen than the whole. The budget stops that: the frame may make
//! [`SPLIT_BUDGET_LAYERS`] layers of grids' worth of splits, and each object a
//! [`OBJECT_SHARE`]th of that, so one runaway object stops at its share while the others still
//! render whole (unless that many runaways spend the frame's budget). A piece refused is
//! culled and counted against its object, for a warning that names it.

use std::sync::atomic::{AtomicU64, Ordering};

/// Layers of surface, each covering the whole frame in grids of `max_grid_size`, a frame's split
/// budget allows, and at least [`MIN_SPLIT_BUDGET`] splits. A frame needs about two splits per
/// grid it dices or finds hidden, a small fraction of a split per pixel (the teapot at
/// 1920×1080: 5,711, or 0.003 a pixel).
const SPLIT_BUDGET_LAYERS: f64 = 128.0;

/// The least split budget of a frame, however small.
const MIN_SPLIT_BUDGET: u64 = 1 << 20;

/// Each object's share of the frame's split budget: one object that splits without end stops
/// at a quarter of it.
const OBJECT_SHARE: u64 = 4;

/// The splits a frame's objects may still make, shared by the buckets.
#[derive(Debug)]
pub(super) struct SplitBudget {
    /// The frame's whole budget, for the warning.
    frame: u64,
    /// Splits the frame may still make.
    frame_left: AtomicU64,
    /// Per scene object, the splits its surfaces may still make.
    object_left: Vec<AtomicU64>,
    /// Per scene object, its pieces culled because its own share was spent.
    refused: Vec<AtomicU64>,
    /// Per scene object, its pieces culled because the frame's budget was spent.
    refused_by_frame: Vec<AtomicU64>,
}

/// Objects a frame's budget warning names one by one; the rest are counted.
const NAMED_OBJECTS: usize = 8;

impl SplitBudget {
    /// The budget of a frame whose sample region is `pixels` pixels at `shading_rate`, diced
    /// into grids of at most `max_grid_size` micropolygons ([`SPLIT_BUDGET_LAYERS`] layers of
    /// grids, two splits a grid), for `objects` scene objects.
    pub(super) fn new(
        pixels: u64,
        shading_rate: f32,
        max_grid_size: u32,
        objects: usize,
    ) -> SplitBudget {
        let grids =
            pixels as f64 / f64::from(shading_rate.max(1e-3)) / f64::from(max_grid_size.max(1));
        let frame = ((2.0 * SPLIT_BUDGET_LAYERS * grids) as u64).max(MIN_SPLIT_BUDGET);
        SplitBudget {
            frame,
            frame_left: AtomicU64::new(frame),
            object_left: (0..objects)
                .map(|_| AtomicU64::new(frame / OBJECT_SHARE))
                .collect(),
            refused: (0..objects).map(|_| AtomicU64::new(0)).collect(),
            refused_by_frame: (0..objects).map(|_| AtomicU64::new(0)).collect(),
        }
    }

    /// Whether the budgets of `object` and of the frame allow one more split (and spend it);
    /// a piece refused is counted against `object` for [`SplitBudget::warnings`].
    pub(super) fn may_split(&self, object: u32) -> bool {
        let spend = |left: &AtomicU64| {
            left.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| n.checked_sub(1))
                .is_ok()
        };
        let object = object as usize;
        if !spend(&self.object_left[object]) {
            self.refused[object].fetch_add(1, Ordering::Relaxed);
            return false;
        }
        if !spend(&self.frame_left) {
            self.refused_by_frame[object].fetch_add(1, Ordering::Relaxed);
            return false;
        }
        true
    }

    /// The warnings for the objects some of whose pieces were not rendered, named by `names`
    /// (the scene objects' names, in order): one for each object that spent its share, then
    /// one for those the frame's budget stopped, naming the first [`NAMED_OBJECTS`].
    pub(super) fn warnings<'a>(&self, names: impl Iterator<Item = &'a str>) -> Vec<String> {
        let cause = "a surface too large for single precision near the camera? points far from \
                     the rest, or in the wrong units?";
        let mut warnings = Vec::new();
        let (mut late, mut late_pieces) = (Vec::new(), 0);
        for ((name, own), frame) in names.zip(&self.refused).zip(&self.refused_by_frame) {
            let (own, frame) = (own.load(Ordering::Relaxed), frame.load(Ordering::Relaxed));
            if own > 0 {
                warnings.push(format!(
                    "{name}: {own} pieces were not rendered: splitting stopped at the object's \
                     budget of {} splits ({cause})",
                    self.frame / OBJECT_SHARE
                ));
            }
            if frame > 0 {
                late.push(name);
                late_pieces += frame;
            }
        }
        if !late.is_empty() {
            let more = late.len().saturating_sub(NAMED_OBJECTS);
            let more = if more > 0 {
                format!(" and {more} more objects")
            } else {
                String::new()
            };
            warnings.push(format!(
                "{late_pieces} pieces of {}{more} were not rendered: the frame's budget of {} \
                 splits was spent by the objects above",
                late[..late.len().min(NAMED_OBJECTS)].join(", "),
                self.frame
            ));
        }
        warnings
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_runaway_object_stops_at_its_share_and_the_others_go_on() {
        // The least budget: 2^20 splits for the frame, 2^18 for each object.
        let budget = SplitBudget::new(100, 1.0, 256, 6);
        let share = MIN_SPLIT_BUDGET / OBJECT_SHARE;
        let spent = |object: u32, n: u64| (0..n).filter(|_| budget.may_split(object)).count();
        // Object 0 runs away: it gets its share and no more.
        assert_eq!(spent(0, share + 10) as u64, share);
        // The others are not touched by it.
        assert_eq!(spent(1, 1000), 1000);
        // Three more runaways spend the rest of the frame's budget between them...
        for object in 2..5 {
            spent(object, share);
        }
        // ...and a sixth object then gets nothing.
        assert_eq!(spent(5, 10), 0);
        let names = ["runaway", "fine", "two", "three", "four", "late"];
        let warnings = budget.warnings(names.into_iter());
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        let own = "runaway: 10 pieces were not rendered: splitting stopped at the object's budget";
        assert!(warnings[0].starts_with(own), "{warnings:?}");
        let frame = "1010 pieces of four, late were not rendered: the frame's budget";
        assert!(warnings[1].starts_with(frame), "{warnings:?}");
        // Past the objects named, the rest are counted.
        let many = SplitBudget::new(100, 1.0, 256, 20);
        for object in 0..4 {
            (0..share).for_each(|_| assert!(many.may_split(object)));
        }
        (4..20).for_each(|object| assert!(!many.may_split(object)));
        let names: Vec<String> = (0..20).map(|i| format!("o{i}")).collect();
        let warnings = many.warnings(names.iter().map(String::as_str));
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        let counted = "16 pieces of o4, o5, o6, o7, o8, o9, o10, o11 and 8 more objects";
        assert!(warnings[0].starts_with(counted), "{warnings:?}");
    }

    #[test]
    fn the_budget_grows_with_the_frame_and_finer_dicing() {
        let frame = |pixels, rate, grid| SplitBudget::new(pixels, rate, grid, 1).frame;
        assert_eq!(frame(100, 1.0, 256), MIN_SPLIT_BUDGET);
        // 1920×1080 at rate 1 in grids of 256: 8,100 grids, 128 layers of them, two splits each.
        let hd = frame(1920 * 1080, 1.0, 256);
        assert_eq!(hd, (2.0 * 128.0 * 1920.0 * 1080.0 / 256.0) as u64);
        assert_eq!(frame(1920 * 1080, 0.25, 256), 4 * hd);
        assert_eq!(frame(1920 * 1080, 1.0, 64), 4 * hd);
    }
}
