//! The A-buffer (Carpenter 1984): per sample, a depth-sorted list of the transparent points in
//! front of its nearest opaque hit, composited front to back once the bucket is sampled.
//!
//! A sample's opaque hit stays where it always was ([`SampleBuffer`]'s `depth` and `values`), so
//! a bucket where nothing is transparent never touches this module's storage: the lists exist
//! only once a transparent point is recorded. A transparent point behind the sample's depth is
//! not inserted; one in front is linked into the sample's list in depth order, and the list is
//! pruned where the opacity accumulated front to back reaches [`OPACITY_THRESHOLD`] (RenderMan's
//! `othreshold`): that point's depth becomes the sample's depth, so everything behind it is
//! rejected like anything behind an opaque hit, and hidden-surface culling that reads the
//! depths ([`SampleBuffer::occludes`]) sees the sample as covered.
//!
//! Storage is one pool of points per thread, taken by a bucket's buffer when its first
//! transparent point comes and handed back (cleared, its capacity kept) when the buffer is
//! dropped, so buckets reuse it rather than allocate.

use std::cell::RefCell;

use glam::{Vec3, Vec4};

use super::buffer::{mean, SampleBuffer};

/// Accumulated opacity (every channel) past which a sample counts as opaque: points behind
/// are pruned (RenderMan's `othreshold` default).
pub const OPACITY_THRESHOLD: f32 = 0.996;

/// End of a list.
const NONE: u32 = u32::MAX;

/// One transparent point a sample sees.
#[derive(Debug, Clone, Copy)]
struct VisiblePoint {
    /// Camera depth.
    depth: f32,
    /// The next point behind this one in the sample's list, or [`NONE`].
    next: u32,
    /// Outgoing radiance, not premultiplied.
    color: Vec3,
    /// Opacity per channel (each below the threshold).
    opacity: Vec3,
    /// AOV values (as many as the buffer's stride).
    aov: [f32; 3],
}

/// Bytes one visible point takes in the pool.
const POINT_BYTES: usize = std::mem::size_of::<VisiblePoint>();

/// Per sample, the first point of its list, and the pool every list's points live in.
#[derive(Debug, Default)]
pub(super) struct VisibleLists {
    /// First point of each sample's list ([`NONE`] when empty).
    head: Vec<u32>,
    /// Every point recorded in the bucket, pruned ones included (they are reclaimed when the
    /// bucket ends).
    points: Vec<VisiblePoint>,
}

thread_local! {
    /// The thread's list storage between buckets.
    static POOL: RefCell<VisibleLists> = RefCell::new(VisibleLists::default());
}

impl VisibleLists {
    /// The thread's pooled storage, set up for `samples` empty lists.
    pub(super) fn take(samples: usize) -> VisibleLists {
        let mut lists = POOL.with(|p| std::mem::take(&mut *p.borrow_mut()));
        lists.head.clear();
        lists.head.resize(samples, NONE);
        lists.points.clear();
        lists
    }

    /// Hands the storage back to the thread's pool for the next bucket.
    pub(super) fn give_back(self) {
        POOL.with(|p| *p.borrow_mut() = self);
    }

    /// Bytes the lists hold (heads and points in use).
    pub(super) fn bytes(&self) -> usize {
        self.head.len() * 4 + self.points.len() * POINT_BYTES
    }
}

/// What compositing a bucket's samples found, for the statistics.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct VisibleCounts {
    /// Samples of the buffer.
    pub samples: u64,
    /// Points the samples see, summed: list points plus the opaque hit behind them.
    pub points: u64,
    /// Most points one sample sees.
    pub max_points: u64,
    /// Bytes of list storage the bucket held (0 when nothing was transparent).
    pub list_bytes: usize,
}

/// A surface point as the hider records it: where, what colour and opacity, which AOVs.
#[derive(Debug, Clone, Copy)]
pub(super) struct Hit {
    /// Camera depth.
    pub depth: f32,
    /// Outgoing radiance, not premultiplied.
    pub color: Vec3,
    /// Opacity per channel.
    pub opacity: Vec3,
    /// AOV values (the buffer's stride of them), then 1.
    pub extra: Vec4,
}

impl SampleBuffer<'_> {
    /// Records `hit` at sample `s`, which it is in front of: opaque (every channel at least the
    /// threshold) it becomes the sample's nearest hit and cuts the list behind it; transparent
    /// it joins the list.
    #[inline]
    pub(super) fn keep(&mut self, s: usize, hit: Hit) {
        if hit.opacity.min_element() >= OPACITY_THRESHOLD {
            self.depth[s] = hit.depth;
            self.values[s] = [hit.color.extend(1.0), hit.extra];
            if let Some(lists) = &mut self.lists {
                lists.cut_behind(s, hit.depth);
            }
        } else {
            self.insert_transparent(s, hit);
        }
    }

    /// Links a transparent hit into sample `s`'s list in depth order, then prunes the list
    /// where accumulated opacity reaches the threshold.
    fn insert_transparent(&mut self, s: usize, hit: Hit) {
        let samples = self.depth.len();
        let lists = self
            .lists
            .get_or_insert_with(|| VisibleLists::take(samples));
        let new = lists.points.len() as u32;
        let mut point = VisiblePoint {
            depth: hit.depth,
            next: NONE,
            color: hit.color,
            opacity: hit.opacity.clamp(Vec3::ZERO, Vec3::ONE),
            aov: [hit.extra.x, hit.extra.y, hit.extra.z],
        };
        // Find the link to rewrite: the head or the last point nearer than the hit.
        let mut prev = NONE;
        let mut at = lists.head[s];
        while at != NONE && lists.points[at as usize].depth <= hit.depth {
            prev = at;
            at = lists.points[at as usize].next;
        }
        point.next = at;
        lists.points.push(point);
        if prev == NONE {
            lists.head[s] = new;
        } else {
            lists.points[prev as usize].next = new;
        }
        // Front to back: the first point where the sample becomes opaque ends the list.
        let mut through = Vec3::ONE;
        let mut at = lists.head[s];
        while at != NONE {
            let p = lists.points[at as usize];
            through *= Vec3::ONE - p.opacity;
            if through.max_element() <= 1.0 - OPACITY_THRESHOLD {
                lists.points[at as usize].next = NONE;
                // What shows through the last sliver is the point itself, fully covered.
                self.depth[s] = p.depth;
                self.values[s] = [
                    p.color.extend(1.0),
                    Vec4::new(p.aov[0], p.aov[1], p.aov[2], 1.0),
                ];
                return;
            }
            at = p.next;
        }
    }

    /// Composites every sample's list front to back over what is behind it (the opaque hit, or
    /// the background with no coverage), into the values the film reads; a sample's depth
    /// becomes its nearest point's, and its AOVs that point's. Samples without a list keep
    /// their values. Returns what the samples see, and gives the list storage back to the pool.
    pub fn composite(&mut self) -> VisibleCounts {
        let hits = |z: &f32| u64::from(z.is_finite());
        let mut counts = VisibleCounts {
            samples: self.depth.len() as u64,
            ..VisibleCounts::default()
        };
        let Some(lists) = self.lists.take() else {
            counts.points = self.depth.iter().map(hits).sum();
            counts.max_points = self.depth.iter().map(hits).max().unwrap_or(0);
            return counts;
        };
        counts.list_bytes = lists.bytes();
        for (s, &first) in lists.head.iter().enumerate() {
            let behind = hits(&self.depth[s]);
            if first == NONE {
                counts.points += behind;
                counts.max_points = counts.max_points.max(behind);
                continue;
            }
            let front = lists.points[first as usize];
            let mut through = Vec3::ONE;
            let mut color = Vec3::ZERO;
            let (mut seen, mut last) = (0, front.depth);
            let mut at = first;
            while at != NONE {
                let p = &lists.points[at as usize];
                color += through * p.opacity * p.color;
                through *= Vec3::ONE - p.opacity;
                seen += 1;
                last = p.depth;
                at = p.next;
            }
            // A list ended by the threshold has its last point at the sample's depth: that
            // point stands for what is behind, and is counted once.
            seen += behind * u64::from(last != self.depth[s]);
            let [back, _] = self.values[s];
            let t = mean(through);
            let rgb = color + through * back.truncate();
            let alpha = (1.0 - t) + t * back.w;
            self.values[s] = [
                rgb.extend(alpha),
                Vec4::new(front.aov[0], front.aov[1], front.aov[2], 1.0),
            ];
            self.depth[s] = front.depth;
            counts.points += seen;
            counts.max_points = counts.max_points.max(seen);
        }
        lists.give_back();
        counts
    }
}

impl VisibleLists {
    /// Cuts sample `s`'s list at the first point at or behind `depth` (an opaque hit there).
    fn cut_behind(&mut self, s: usize, depth: f32) {
        let mut prev = NONE;
        let mut at = self.head[s];
        while at != NONE && self.points[at as usize].depth < depth {
            prev = at;
            at = self.points[at as usize].next;
        }
        if at == NONE {
            return;
        }
        if prev == NONE {
            self.head[s] = NONE;
        } else {
            self.points[prev as usize].next = NONE;
        }
    }
}

impl Drop for SampleBuffer<'_> {
    /// A buffer dropped before compositing still hands its lists back to the pool.
    fn drop(&mut self) {
        if let Some(lists) = self.lists.take() {
            lists.give_back();
        }
    }
}
