//! Shared edges: how neighbouring patches agree on where their boundary vertices go.
//!
//! Every side of a patch refers to an [`EdgeCurve`]: the boundary curve it shares with the patch
//! across it (an original edge of the input, or the line a split cut). The curve is stored in a
//! canonical orientation, so the two patches that share an edge build bit-identical curves from
//! the same control points, and it is given a number of segments (any whole number, so edges are
//! diced to the shading rate rather than to the next power of two) computed from the curve
//! alone. A grid side runs through its [`Anchor`]s — its two ends and every polyline vertex
//! between them — each at a grid vertex of its own, with the grid's other side vertices spaced
//! along the straight polyline pieces between anchors. Both neighbours therefore draw the same
//! boundary and no crack can open between them, whatever rates their interiors are diced at (as
//! DiagSplit's shared edge rates do; Fisher et al. 2009).

use std::sync::Arc;

use glam::Vec3;

use super::DiceRate;
use super::SplitDirection;
use crate::camera::Camera;

/// Most segments an edge may ask for; edges longer than this on screen force splits.
pub const MAX_EDGE_SEGMENTS: u32 = 4096;

/// A boundary curve shared by the patches on either side of it: a line or a cubic Bezier, per
/// motion key, in canonical orientation.
#[derive(Debug)]
pub struct EdgeCurve {
    /// 1 for a straight line (only the first two points used), 3 for a cubic Bezier.
    degree: u8,
    /// Control points per motion key (camera space).
    keys: Vec<[Vec3; 4]>,
    /// Segments of the polyline the grids along this edge share.
    segments: u32,
}

/// One patch side's view of an [`EdgeCurve`]: the side's own parameter 0→1 runs over the
/// curve's canonical parameter `a`→`b` (`a > b` when the side runs against the curve).
#[derive(Debug, Clone)]
pub struct EdgeRef {
    curve: Arc<EdgeCurve>,
    a: f32,
    b: f32,
}

impl EdgeCurve {
    /// Builds the curve through `keys` (control points in the side's own direction) and
    /// returns the side's reference to it. `degree` is 1 or 3. The segment count comes from the
    /// curve's projected length, so both neighbours compute the same one.
    pub fn shared(degree: u8, keys: Vec<[Vec3; 4]>, camera: &Camera, rate: DiceRate) -> EdgeRef {
        let n = if degree == 1 { 2 } else { 4 };
        let forward = &keys[0][..n];
        let reversed = forward
            .iter()
            .rev()
            .map(|p| p.to_array())
            .lt(forward.iter().map(|p| p.to_array()));
        let keys: Vec<[Vec3; 4]> = if reversed {
            keys.iter()
                .map(|k| {
                    let mut r = *k;
                    r[..n].reverse();
                    r
                })
                .collect()
        } else {
            keys
        };
        let length = keys
            .iter()
            .map(|k| camera.raster_polyline_length(&k[..n]))
            .fold(0.0f32, f32::max);
        let segments = rate
            .blurred(camera.blur_px(&keys, n))
            .segments(length, MAX_EDGE_SEGMENTS);
        let curve = Arc::new(EdgeCurve {
            degree,
            keys,
            segments,
        });
        let (a, b) = if reversed { (1.0, 0.0) } else { (0.0, 1.0) };
        EdgeRef { curve, a, b }
    }

    /// The exact curve point at canonical parameter `t` for motion key `key`.
    fn eval(&self, key: usize, t: f32) -> Vec3 {
        let p = &self.keys[key];
        if self.degree == 1 {
            // The end exactly: p₀ + (p₁ − p₀) rounds, and every patch meeting at a corner
            // must put it at the same point.
            if t == 1.0 {
                return p[1];
            }
            return p[0] + (p[1] - p[0]) * t;
        }
        let s = 1.0 - t;
        p[0] * (s * s * s)
            + p[1] * (3.0 * s * s * t)
            + p[2] * (3.0 * s * t * t)
            + p[3] * (t * t * t)
    }

    /// Polyline vertex `k` (at canonical parameter `k / segments`) for motion key `key`: every
    /// grid that has it as a vertex computes it with these same operations, bit for bit.
    fn vertex(&self, key: usize, k: u32) -> Vec3 {
        self.eval(key, k as f32 / self.segments as f32)
    }

    /// The point of the shared polyline at canonical parameter `c`.
    fn polyline_point(&self, key: usize, c: f32) -> Vec3 {
        let n = self.segments as f32;
        let x = (c * n).clamp(0.0, n);
        let k = x.floor();
        let frac = x - k;
        let p0 = self.vertex(key, k as u32);
        if frac == 0.0 {
            return p0;
        }
        let p1 = self.vertex(key, k as u32 + 1);
        p0 + (p1 - p0) * frac
    }
}

/// A point a grid side must have a vertex at so that it draws the shared polyline exactly: one of
/// the side's ends, or a polyline vertex between them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    /// Where it is along the side (0 at the side's start, 1 at its end).
    pub param: f32,
    /// The polyline vertex it is, if it is one (a side's end inside a polyline segment, where a
    /// split cut meets an edge, is not).
    pub vertex: Option<u32>,
}

/// Where a side's anchors fall among the `n + 1` vertices of a grid side diced into `n`
/// micropolygons: the grid vertex of each anchor, in order, first at 0 and last at `n`.
pub fn anchor_vertices(anchors: &[Anchor], n: usize) -> Vec<usize> {
    let m = anchors.len() - 1;
    debug_assert!(
        n >= m,
        "a side diced into {n} cannot hold {m} anchor segments"
    );
    let mut at = Vec::with_capacity(anchors.len());
    for (k, a) in anchors.iter().enumerate() {
        let lowest = at.last().map_or(0, |&i: &usize| i + 1);
        let highest = n.saturating_sub(m - k);
        let want = (a.param * n as f32).round() as usize;
        at.push(if k == m {
            n
        } else {
            want.clamp(lowest, highest.max(lowest))
        });
    }
    at
}

impl EdgeRef {
    /// The part of this side from side parameter `p0` to `p1` (used when a split halves it).
    pub fn sub(&self, p0: f32, p1: f32) -> EdgeRef {
        EdgeRef {
            curve: self.curve.clone(),
            a: self.a + (self.b - self.a) * p0,
            b: self.a + (self.b - self.a) * p1,
        }
    }

    /// The side's shared boundary point at side parameter `p` for motion key `key`.
    pub fn point(&self, key: usize, p: f32) -> Vec3 {
        self.curve
            .polyline_point(key, self.a + (self.b - self.a) * p)
    }

    /// Whether side parameter `p` falls on an end of the shared curve (an original corner or the
    /// end of a split line) rather than inside it.
    pub fn is_curve_end(&self, p: f32) -> bool {
        let c = self.a + (self.b - self.a) * p;
        c == 0.0 || c == 1.0
    }

    /// The canonical range the side covers, lowest first, as multiples of a segment.
    fn segment_range(&self) -> (f64, f64) {
        let n = f64::from(self.curve.segments);
        let (a, b) = (f64::from(self.a), f64::from(self.b));
        (a.min(b) * n, a.max(b) * n)
    }

    /// The side's anchors in its own order: its start, the polyline vertices strictly inside it
    /// and its end. All the values are dyadic fractions times the segment count, so the tests
    /// of which vertices are inside are exact in f64.
    pub fn anchors(&self) -> Vec<Anchor> {
        let n = f64::from(self.curve.segments);
        let (a, b) = (f64::from(self.a), f64::from(self.b));
        let (lo, hi) = self.segment_range();
        let (first, last) = (lo.floor() as u32 + 1, hi.ceil() as u32);
        let end = |p: f32| Anchor {
            param: p,
            vertex: (self.is_polyline_vertex(p)).then(|| (self.canonical(p) * n).round() as u32),
        };
        let mut inner: Vec<Anchor> = (first..last)
            .map(|k| Anchor {
                param: ((f64::from(k) / n - a) / (b - a)) as f32,
                vertex: Some(k),
            })
            .collect();
        if a > b {
            inner.reverse();
        }
        let mut anchors = Vec::with_capacity(inner.len() + 2);
        anchors.push(end(0.0));
        anchors.extend(inner);
        anchors.push(end(1.0));
        anchors
    }

    /// The canonical curve parameter of side parameter `p`.
    fn canonical(&self, p: f32) -> f64 {
        let (a, b) = (f64::from(self.a), f64::from(self.b));
        a + (b - a) * f64::from(p)
    }

    /// Whether side parameter `p` falls on a vertex of the shared polyline.
    fn is_polyline_vertex(&self, p: f32) -> bool {
        (self.canonical(p) * f64::from(self.curve.segments)).fract() == 0.0
    }

    /// The shared boundary point at `anchor` for motion key `key`: a polyline vertex exactly as
    /// every grid that has it computes it, or the side's end on its polyline segment.
    pub fn anchor_point(&self, key: usize, anchor: &Anchor) -> Vec3 {
        match anchor.vertex {
            Some(k) => self.curve.vertex(key, k),
            None => self.point(key, anchor.param),
        }
    }

    /// Whether the shared curve is a straight line, which every grid side over it draws
    /// exactly whichever of its points it puts vertices at (so a grid that is not displaced
    /// need not have a vertex at each of its polyline vertices).
    pub fn is_straight(&self) -> bool {
        self.curve.degree == 1
    }

    /// The fewest micropolygons a grid must place along this side so that every anchor is one of
    /// its vertices.
    pub fn required_segments(&self) -> u32 {
        let (lo, hi) = self.segment_range();
        ((hi.ceil() - lo.floor()) as u32).max(1)
    }
}

/// The sides of the two halves of a split in `dir` of a patch with sides `e` (v = 0, u = 1,
/// v = 1, u = 0): the sides across the cut are halved, and `cut` is the new side both share.
pub fn split_sides(e: &[EdgeRef; 4], dir: SplitDirection, cut: EdgeRef) -> [[EdgeRef; 4]; 2] {
    match dir {
        SplitDirection::U => [
            [
                e[0].sub(0.0, 0.5),
                cut.clone(),
                e[2].sub(0.0, 0.5),
                e[3].clone(),
            ],
            [e[0].sub(0.5, 1.0), e[1].clone(), e[2].sub(0.5, 1.0), cut],
        ],
        SplitDirection::V => [
            [
                e[0].clone(),
                e[1].sub(0.0, 0.5),
                cut.clone(),
                e[3].sub(0.0, 0.5),
            ],
            [cut, e[1].sub(0.5, 1.0), e[2].clone(), e[3].sub(0.5, 1.0)],
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;

    fn curve_points(reverse: bool) -> Vec<[Vec3; 4]> {
        let mut p = [
            Vec3::new(-1.0, 0.0, 5.0),
            Vec3::new(-0.3, 0.5, 5.0),
            Vec3::new(0.4, -0.2, 5.5),
            Vec3::new(1.0, 0.1, 6.0),
        ];
        if reverse {
            p.reverse();
        }
        vec![p]
    }

    #[test]
    fn both_orientations_give_the_same_points() {
        let cam = Camera::test_perspective(320, 240, 40.0);
        let fwd = EdgeCurve::shared(3, curve_points(false), &cam, DiceRate::new(1.0));
        let rev = EdgeCurve::shared(3, curve_points(true), &cam, DiceRate::new(1.0));
        assert_eq!(fwd.curve.segments, rev.curve.segments);
        assert!(fwd.curve.segments >= 64, "a long edge gets many segments");
        for i in 0..=64 {
            let p = i as f32 / 64.0;
            assert_eq!(
                fwd.point(0, p),
                rev.point(0, 1.0 - p),
                "bit-identical at {p}"
            );
        }
    }

    #[test]
    fn sub_ranges_stay_on_the_polyline() {
        let cam = Camera::test_perspective(32, 24, 40.0);
        let e = EdgeCurve::shared(3, curve_points(false), &cam, DiceRate::new(1.0));
        let n = e.curve.segments;
        assert!(n >= 3, "{n} segments");
        let half = e.sub(0.5, 1.0);
        assert_eq!(half.point(0, 0.0), e.point(0, 0.5));
        assert_eq!(half.point(0, 1.0), e.point(0, 1.0));
        assert!(half.is_curve_end(1.0) && !half.is_curve_end(0.0));
        // The whole side: every polyline vertex is an anchor, at its own parameter.
        let all = e.anchors();
        assert_eq!(all.len() as u32, n + 1);
        assert_eq!(e.required_segments(), n);
        for (k, a) in all.iter().enumerate() {
            assert_eq!(a.vertex, Some(k as u32));
            assert!((a.param - k as f32 / n as f32).abs() < 1e-6);
            assert_eq!(e.anchor_point(0, a), e.point(0, a.param));
        }
        // A half: its start is a polyline vertex only when the count is even; the anchors hold
        // every vertex past it, and a reversed half the same ones backwards.
        let h = half.anchors();
        assert_eq!(h.len() as u32 - 1, half.required_segments());
        assert_eq!(h[0].vertex.is_some(), n % 2 == 0);
        assert_eq!(h.last().unwrap().vertex, Some(n));
        let back = e.sub(1.0, 0.5).anchors();
        let fwd: Vec<_> = h.iter().rev().map(|a| a.vertex).collect();
        assert_eq!(back.iter().map(|a| a.vertex).collect::<Vec<_>>(), fwd);
        for w in h.windows(2) {
            assert!(w[0].param < w[1].param);
        }
        // A side inside one segment has no polyline vertex but its ends' own.
        let inner = e.sub(0.25 / n as f32, 0.5 / n as f32);
        assert_eq!(inner.required_segments(), 1);
        assert!(inner.anchors().iter().all(|a| a.vertex.is_none()));
    }

    #[test]
    fn anchors_take_distinct_grid_vertices_in_order() {
        let anchors: Vec<Anchor> = [0.0, 0.1, 0.15, 0.9, 1.0]
            .iter()
            .map(|&param| Anchor {
                param,
                vertex: None,
            })
            .collect();
        assert_eq!(anchor_vertices(&anchors, 4), vec![0, 1, 2, 3, 4]);
        assert_eq!(anchor_vertices(&anchors, 10), vec![0, 1, 2, 9, 10]);
        assert_eq!(anchor_vertices(&anchors, 20), vec![0, 2, 3, 18, 20]);
    }
}
