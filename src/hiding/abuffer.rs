//! The A-buffer (Carpenter 1984): per sample, a depth-sorted list of the transparent points in
//! front of its nearest opaque hit, composited front to back once the bucket is sampled.
//!
//! A sample's opaque hit stays where it always was ([`SampleBuffer`]'s `depth` and `values`), so
//! a bucket where nothing is transparent never touches this module's storage: the lists exist
//! only once a transparent point is recorded. A transparent point behind the sample's depth is
//! not inserted; one in front is linked into the sample's list in depth order, and the list is
//! pruned where the opacity accumulated front to back reaches the buffer's opacity threshold
//! (RenderMan's `othreshold`, the scene's `opacity_threshold`, by default
//! [`OPACITY_THRESHOLD`]); a point at least that opaque is an opaque hit. That point's depth becomes the sample's depth, so everything behind it is
//! rejected like anything behind an opaque hit, and hidden-surface culling that reads the
//! depths ([`SampleBuffer::occludes`]) sees the sample as covered.
//!
//! Storage is one pool of points per thread, taken by a bucket's buffer when its first
//! transparent point comes and handed back (cleared, its capacity kept) when the buffer is
//! dropped, so buckets reuse it rather than allocate.

use std::cell::RefCell;

use glam::{Vec3, Vec4};

#[cfg(doc)]
use super::buffer::SampleRun;
use super::buffer::{mean, vertex_value, SampleBuffer};
use super::grid::ShadedGrid;

/// The default accumulated opacity (every channel) past which a sample counts as opaque:
/// points behind are pruned (RenderMan's `othreshold` default, and the scene options').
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
    /// The light the list lets through down to and including this point (per channel).
    through: Vec3,
    /// AOV values (as many as the buffer's stride).
    aov: [f32; 3],
    /// The object hit.
    object: u32,
}

impl VisiblePoint {
    /// Whether `hit` is this point again: the same object at the same depth (within a
    /// millionth), as a sample on the edge two micropolygons share finds it in both.
    #[inline]
    fn is(&self, hit: &Hit) -> bool {
        self.object == hit.object && (self.depth - hit.depth).abs() <= 1e-6 * hit.depth.abs()
    }
}

/// Bytes one visible point takes in the pool.
const POINT_BYTES: usize = std::mem::size_of::<VisiblePoint>();

/// Per sample, the first point of its list, and the pool every list's points live in.
#[derive(Debug, Default)]
pub(super) struct VisibleLists {
    /// First point of each sample's list ([`NONE`] when empty).
    head: Vec<u32>,
    /// Last point of each sample's list: grids come nearest first, so most points are appended
    /// there without walking the list.
    tail: Vec<u32>,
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
        lists.tail.clear();
        lists.tail.resize(samples, NONE);
        lists.points.clear();
        lists
    }

    /// Hands the storage back to the thread's pool for the next bucket.
    pub(super) fn give_back(self) {
        POOL.with(|p| *p.borrow_mut() = self);
    }

    /// Bytes the lists hold (heads and points in use).
    pub(super) fn bytes(&self) -> usize {
        self.head.len() * 8 + self.points.len() * POINT_BYTES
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

/// A transparent surface point as the hider records it: where, what colour and opacity, which
/// AOVs.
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
    /// The object hit.
    pub object: u32,
}

impl SampleBuffer<'_> {
    /// Sets the accumulated opacity at which a sample counts as opaque (the scene's
    /// `opacity_threshold`, in (0, 1]); before anything is recorded.
    pub fn set_opacity_threshold(&mut self, threshold: f32) {
        self.opacity_threshold = threshold;
    }

    /// Records a hit of a transparent grid (see [`SampleBuffer::record`]; on its other side
    /// when `back`) in sample `s`'s list
    /// when it is transparent there, and says whether it was; an opaque one is left to the
    /// caller.
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record_transparent(
        &mut self,
        grid: &ShadedGrid,
        back: bool,
        s: usize,
        z: f32,
        v: &[usize; 3],
        bary: [f32; 3],
        flat: Option<usize>,
    ) -> bool {
        let opacity = vertex_value(&grid.opacity, v, bary, flat);
        if opacity.min_element() >= self.opacity_threshold {
            return false;
        }
        let (colors, aov) = grid.side(back);
        let hit = Hit {
            depth: z,
            color: vertex_value(colors, v, bary, flat),
            opacity,
            extra: self.aovs_at(aov, v, bary, flat),
            object: grid.object,
        };
        self.insert_transparent(s, hit);
        true
    }

    /// Links a transparent hit (in front of sample `s`'s depth) into the sample's list in depth
    /// order, then prunes the list where accumulated opacity reaches the threshold.
    pub(super) fn insert_transparent(&mut self, s: usize, hit: Hit) {
        let opaque_through = 1.0 - self.opacity_threshold;
        let samples = self.depth.len();
        let lists = self
            .lists
            .get_or_insert_with(|| VisibleLists::take(samples));
        let tail = lists.tail[s];
        if tail != NONE && lists.points[tail as usize].is(&hit) {
            return;
        }
        let new = lists.points.len() as u32;
        let opacity = hit.opacity.clamp(Vec3::ZERO, Vec3::ONE);
        lists.points.push(VisiblePoint {
            depth: hit.depth,
            next: NONE,
            color: hit.color,
            opacity,
            through: Vec3::ONE - opacity,
            aov: [hit.extra.x, hit.extra.y, hit.extra.z],
            object: hit.object,
        });
        if tail == NONE {
            lists.head[s] = new;
        } else if lists.points[tail as usize].depth <= hit.depth {
            // Behind the whole list (the usual case): appended.
            let before = lists.points[tail as usize].through;
            lists.points[tail as usize].next = new;
            lists.points[new as usize].through *= before;
        } else {
            // The link to rewrite: the head or the last point nearer than the hit.
            let (mut prev, mut at) = (NONE, lists.head[s]);
            while at != NONE && lists.points[at as usize].depth <= hit.depth {
                prev = at;
                at = lists.points[at as usize].next;
            }
            let twin = |p: u32| p != NONE && lists.points[p as usize].is(&hit);
            if twin(prev) || twin(at) {
                lists.points.pop();
                return;
            }
            lists.points[new as usize].next = at;
            if prev == NONE {
                lists.head[s] = new;
            } else {
                lists.points[prev as usize].next = new;
            }
            // The points from the new one on let less through; the first where the sample
            // becomes opaque ends the list. (The tail stays: the hit is in front of it.)
            let mut through = match prev {
                NONE => Vec3::ONE,
                p => lists.points[p as usize].through,
            };
            let mut at = new;
            while at != NONE {
                let p = &mut lists.points[at as usize];
                through *= Vec3::ONE - p.opacity;
                p.through = through;
                if through.max_element() <= opaque_through {
                    self.saturate(s, at);
                    return;
                }
                at = p.next;
            }
            return;
        }
        lists.tail[s] = new;
        if lists.points[new as usize].through.max_element() <= opaque_through {
            self.saturate(s, new);
        }
    }

    /// Ends sample `s`'s list at point `last`, where its accumulated opacity reached the
    /// threshold: the sample's depth becomes the point's, and what shows through the last
    /// sliver is the point itself, fully covered.
    fn saturate(&mut self, s: usize, last: u32) {
        let Some(lists) = &mut self.lists else {
            return;
        };
        let p = &mut lists.points[last as usize];
        p.next = NONE;
        lists.tail[s] = last;
        self.depth[s] = p.depth;
        self.values[s] = [
            p.color.extend(1.0),
            Vec4::new(p.aov[0], p.aov[1], p.aov[2], 1.0),
        ];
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
            counts.max_points = u64::from(counts.points > 0);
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
            let mut color = Vec3::ZERO;
            let (mut seen, mut last) = (0, front.depth);
            let through = lists.walk(first, |p, added, _| {
                color += added;
                seen += 1;
                last = p.depth;
            });
            // A list ended by the threshold has its last point at the sample's depth: that
            // point stands for what is behind, and is counted once.
            seen += behind * u64::from(last != self.depth[s]);
            let [back, _] = self.value(s);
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

/// What one point a sample sees adds to the sample's composite, for deep output: the sums over
/// a sample's points are its composited colour and alpha.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeenPoint {
    /// Camera depth.
    pub depth: f32,
    /// Radiance the point adds, premultiplied by its opacity and by what lets it through.
    pub color: Vec3,
    /// Coverage the point adds (the mean over the channels, as the composite's alpha).
    pub alpha: f32,
}

impl SampleBuffer<'_> {
    /// Calls `f` with every point sample `s` (its buffer index, as [`SampleRun::first`] counts
    /// them) sees, front to back: its transparent points, then its opaque hit (or the point
    /// that ended its list at the threshold, at that point's depth again), each with what it
    /// adds to the composite. The background adds nothing. Must come before
    /// [`SampleBuffer::composite`], which consumes the lists.
    pub fn seen_points(&self, s: usize, mut f: impl FnMut(SeenPoint)) {
        let mut through = Vec3::ONE;
        if let Some(lists) = &self.lists {
            if lists.head[s] != NONE {
                through = lists.walk(lists.head[s], |p, color, alpha| {
                    f(SeenPoint {
                        depth: p.depth,
                        color,
                        alpha,
                    })
                });
            }
        }
        if self.depth[s].is_finite() {
            let [back, _] = self.values[s];
            f(SeenPoint {
                depth: self.depth[s],
                color: through * back.truncate(),
                alpha: mean(through) * back.w,
            });
        }
    }
}

impl VisibleLists {
    /// Walks the list from point `first` front to back, calling `f` with each point, the
    /// radiance it adds to the composite and the coverage it adds (mean over channels); returns
    /// the light the whole list lets through.
    fn walk(&self, first: u32, mut f: impl FnMut(&VisiblePoint, Vec3, f32)) -> Vec3 {
        let mut through = Vec3::ONE;
        let mut at = first;
        while at != NONE {
            let p = &self.points[at as usize];
            let added = through * p.opacity * p.color;
            let before = mean(through);
            through *= Vec3::ONE - p.opacity;
            f(p, added, before - mean(through));
            at = p.next;
        }
        through
    }

    /// Cuts sample `s`'s list at the first point at or behind `depth` (an opaque hit there).
    #[inline]
    pub(super) fn cut_behind(&mut self, s: usize, depth: f32) {
        let tail = self.tail[s];
        if tail == NONE || self.points[tail as usize].depth < depth {
            return;
        }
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
        self.tail[s] = prev;
    }
}

impl Drop for SampleBuffer<'_> {
    /// A buffer hands its arrays back to the thread for the next bucket, and its lists too
    /// when dropped before compositing.
    fn drop(&mut self) {
        if let Some(lists) = self.lists.take() {
            lists.give_back();
        }
        super::buffer::Storage::give_back(self);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hiding::pattern::SamplePattern;

    fn hit(depth: f32, color: Vec3, opacity: f32) -> Hit {
        Hit {
            depth,
            color,
            opacity: Vec3::splat(opacity),
            extra: Vec4::new(depth, 0.0, 0.0, 1.0),
            object: 0,
        }
    }

    /// One sample's composite of `hits` recorded in the given order (each only if in front of
    /// the sample's depth, as the samplers do).
    fn composite(hits: &[Hit]) -> ([Vec4; 2], f32, VisibleCounts) {
        composite_at(hits, OPACITY_THRESHOLD)
    }

    /// [`composite`] under opacity threshold `threshold`.
    fn composite_at(hits: &[Hit], threshold: f32) -> ([Vec4; 2], f32, VisibleCounts) {
        let pattern = SamplePattern::new([1, 1], 0);
        let mut buf = SampleBuffer::new(0, 0, 1, 1, &pattern, Vec3::ZERO, 1, 0.01, 100.0);
        buf.set_opacity_threshold(threshold);
        for h in hits {
            if h.depth < buf.depth[0] {
                if h.opacity.min_element() < threshold {
                    buf.insert_transparent(0, *h);
                } else {
                    buf.keep_opaque(0, h.depth, [h.color.extend(1.0), h.extra]);
                }
            }
        }
        let counts = buf.composite();
        (buf.value(0), buf.depth[0], counts)
    }

    #[test]
    fn any_order_of_insertion_composites_alike() {
        let hits = [
            hit(2.0, Vec3::X, 0.5),
            hit(3.0, Vec3::Y, 0.25),
            hit(4.0, Vec3::Z, 1.0),
            hit(5.0, Vec3::ONE, 0.5),
        ];
        let (want, depth, counts) = composite(&hits);
        // Red over a quarter green over opaque blue; the last is hidden.
        let rgb = Vec3::new(0.5, 0.5 * 0.25, 0.5 * 0.75);
        assert!(
            (want[0].truncate() - rgb).abs().max_element() < 1e-6,
            "{}",
            want[0]
        );
        assert!((want[0].w - 1.0).abs() < 1e-6);
        assert_eq!(
            (depth, want[1].x),
            (2.0, 2.0),
            "the nearest point's depth and AOV"
        );
        assert_eq!((counts.points, counts.max_points), (3, 3));
        for order in [[3, 2, 1, 0], [1, 3, 0, 2], [2, 0, 3, 1], [0, 2, 1, 3]] {
            let (got, depth, counts) = composite(&order.map(|k| hits[k]));
            assert!((got[0] - want[0]).abs().max_element() < 1e-6, "{order:?}");
            assert_eq!((depth, got[1].x), (2.0, 2.0), "{order:?}");
            assert_eq!(counts.max_points, 3, "{order:?}");
        }
    }

    #[test]
    fn a_surface_point_hit_twice_on_a_shared_edge_is_kept_once() {
        let once = composite(&[hit(2.0, Vec3::X, 0.5), hit(3.0, Vec3::Y, 0.5)]);
        for twice in [
            [
                hit(2.0, Vec3::X, 0.5),
                hit(2.0, Vec3::X, 0.5),
                hit(3.0, Vec3::Y, 0.5),
            ],
            [
                hit(3.0, Vec3::Y, 0.5),
                hit(2.0, Vec3::X, 0.5),
                hit(2.0, Vec3::X, 0.5),
            ],
        ] {
            let (got, _, counts) = composite(&twice);
            assert_eq!(got, once.0);
            assert_eq!(counts.max_points, 2);
        }
        // Another object at the same depth is another point.
        let mut other = hit(2.0, Vec3::Z, 0.5);
        other.object = 7;
        let (_, _, counts) = composite(&[hit(2.0, Vec3::X, 0.5), other]);
        assert_eq!(counts.max_points, 2);
    }

    #[test]
    fn a_point_inserted_in_front_ends_the_list_at_the_threshold() {
        // Seven halves behind, then one in front: the eighth point from the front reaches
        // 1 − 0.5⁸ > 0.996 and ends the list, and the sample's depth becomes its depth.
        let mut hits: Vec<Hit> = (0..7)
            .map(|k| hit(3.0 + k as f32, Vec3::ONE, 0.5))
            .collect();
        hits.push(hit(2.0, Vec3::ONE, 0.5));
        hits.push(hit(20.0, Vec3::X, 1.0));
        let (got, depth, counts) = composite(&hits);
        assert_eq!(counts.max_points, 8);
        assert_eq!(depth, 2.0);
        assert!(
            (got[0] - Vec4::ONE).abs().max_element() < 1e-6,
            "{}",
            got[0]
        );
    }

    #[test]
    fn a_lower_threshold_ends_lists_sooner() {
        // Under 0.7, two halves reach 0.75: the second ends the list and hides the opaque
        // green behind; under the default all three are seen.
        let hits = [
            hit(2.0, Vec3::X, 0.5),
            hit(3.0, Vec3::Z, 0.5),
            hit(4.0, Vec3::Y, 1.0),
        ];
        let (got, depth, counts) = composite_at(&hits, 0.7);
        assert_eq!((depth, counts.max_points), (2.0, 2));
        let want = Vec3::new(0.5, 0.0, 0.5);
        assert!(
            (got[0].truncate() - want).abs().max_element() < 1e-6,
            "{}",
            got[0]
        );
        assert_eq!(got[0].w, 1.0);
        let (got, _, counts) = composite(&hits);
        assert_eq!(counts.max_points, 3);
        assert!((got[0].y - 0.25).abs() < 1e-6);
        // A point as opaque as the threshold is an opaque hit.
        let (_, depth, counts) = composite_at(&[hit(2.0, Vec3::X, 0.8), hits[2]], 0.7);
        assert_eq!((depth, counts.max_points), (2.0, 1));
    }
}
