//! Point-in-micropolygon tests for a block of [`LANES`] samples at once: the same arithmetic as
//! the scalar specification in `micropolygon.rs` and the depth test of `record`, written lane
//! by lane without a branch so the compiler vectorises it, and a mask of the samples a
//! micropolygon covers in front of what they already see. The moving sampler tests a block of
//! candidates against a micropolygon moved to each one's time and lens position
//! ([`Outlines`] with a micropolygon per lane); the still sampler tests a run of neighbouring
//! strata against one micropolygon ([`Outlines<1>`], its outline shared by every lane).
//!
//! Most candidate samples of a micropolygon miss it, unpredictably, so testing them one by one
//! spends its time on mispredicted branches; here a block's misses cost a few vector
//! instructions and only the hits are visited (bit by bit of [`Hits::mask`]). Every value is
//! computed exactly as the scalar test computes it (the canonical edge order that keeps
//! neighbours watertight included), so the image does not change.

use glam::Vec3;
use wide::{f32x8, CmpGe, CmpGt, CmpLt};

/// Samples tested at once: two SSE or one AVX register of `f32` ([`f32x8`]).
pub(super) const LANES: usize = 8;

/// One value per lane.
type Lane<T> = [T; LANES];

/// Up to [`LANES`] samples to test against a micropolygon: which samples they are, where, and
/// how near what they see already is.
#[derive(Debug, Clone, Copy)]
pub(super) struct Block {
    /// Lanes filled (the others are never hits).
    pub(super) len: usize,
    /// Each lane's sample, as its index in the sample buffer.
    pub(super) sample: Lane<u32>,
    /// Each lane's raster x.
    pub(super) x: Lane<f32>,
    /// Each lane's raster y.
    pub(super) y: Lane<f32>,
    /// Each lane's sample depth: a hit at or beyond it is hidden.
    pub(super) depth: Lane<f32>,
}

impl Block {
    /// An empty block.
    pub(super) const EMPTY: Block = Block {
        len: 0,
        sample: [0; LANES],
        x: [0.0; LANES],
        y: [0.0; LANES],
        depth: [0.0; LANES],
    };

    /// Adds sample `s` at (`x`, `y`) whose depth is `depth`; the block must not be full.
    #[inline(always)]
    pub(super) fn push(&mut self, s: usize, x: f32, y: f32, depth: f32) {
        let l = self.len;
        self.sample[l] = s as u32;
        self.x[l] = x;
        self.y[l] = y;
        self.depth[l] = depth;
        self.len = l + 1;
    }

    /// Whether every lane is filled.
    #[inline(always)]
    pub(super) fn is_full(&self) -> bool {
        self.len == LANES
    }
}

/// Values per lane of [`Outlines`]: 5 edge origins, 6 oriented edges' 2 slopes, 6 depth terms.
const OUTLINE: usize = 28;

/// The edge whose origin each oriented edge of [`Outlines`] is measured from: triangle 1's
/// three, triangle 2's two, and its diagonal, edge 1 reversed.
const ORIGIN: [usize; 6] = [0, 1, 2, 3, 4, 1];

/// `a · b + c` as the block test computes it (fused where the build has FMA, as [`f32x8`]'s
/// `mul_add` is), for the scalar code that must agree with it bit for bit.
#[inline(always)]
pub(super) fn mul_add(a: f32, b: f32, c: f32) -> f32 {
    if cfg!(target_feature = "fma") {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// The corners (a, b, c, d) of `N` micropolygons: one per lane of a block ([`LANES`], each
/// moved to its sample's time and lens position), or one shared by all lanes (`N` = 1, a still
/// micropolygon).
#[derive(Debug, Clone, Copy)]
pub(super) struct Corners<const N: usize = LANES> {
    /// Raster x of corners a, b, c, d per micropolygon.
    x: [[f32; N]; 4],
    /// Raster y per micropolygon.
    y: [[f32; N]; 4],
    /// Depth per micropolygon.
    z: [[f32; N]; 4],
}

impl<const N: usize> Corners<N> {
    /// No corners yet.
    pub(super) const EMPTY: Corners<N> = Corners {
        x: [[0.0; N]; 4],
        y: [[0.0; N]; 4],
        z: [[0.0; N]; 4],
    };

    /// The same corners for every micropolygon.
    #[inline(always)]
    pub(super) fn splat(corners: [Vec3; 4]) -> Corners<N> {
        let mut c = Corners::EMPTY;
        for l in 0..N {
            c.set(l, corners);
        }
        c
    }

    /// Twice the signed raster area of lane `l`'s triangle of corners `tri` (indices into
    /// a, b, c, d): its sign is the way the triangle faces at the lane's sample.
    pub(super) fn area(&self, l: usize, tri: [usize; 3]) -> f32 {
        let at = |k: usize| glam::Vec2::new(self.x[tri[k]][l], self.y[tri[k]][l]);
        (at(1) - at(0)).perp_dot(at(2) - at(0))
    }

    /// Sets lane `l`'s corners.
    #[inline(always)]
    pub(super) fn set(&mut self, l: usize, corners: [Vec3; 4]) {
        for (k, p) in corners.iter().enumerate() {
            (self.x[k][l], self.y[k][l], self.z[k][l]) = (p.x, p.y, p.z);
        }
    }
}

/// `N` micropolygons (one per lane, or one for all) laid out for the block test, value by
/// value: the origins (lesser ends, so that neighbours sharing an edge compute exactly opposite
/// values) of its five distinct edges b–d, d–a, a–b, d–c, c–a, as `[ox, oy]`; then the three
/// edge functions of each of its triangles (a, b, d) and (a, d, c), which share the diagonal,
/// as the slopes `[a, b]` of `a · (y − oy) + b · (x − ox)` from their edge's origin
/// ([`ORIGIN`]): the edge's `[dx, −dy]` in canonical order times the way it runs and the
/// triangle's orientation (0 for a triangle with no area, which then covers nothing); then
/// each triangle's first depth and its depth differences.
#[derive(Debug, Clone, Copy)]
pub(super) struct Outlines<const N: usize = LANES>([[f32; N]; OUTLINE]);

impl<const N: usize> Outlines<N> {
    /// The outlines of the micropolygons `corners` holds, lane by lane without a branch.
    #[inline(always)]
    pub(super) fn new(c: &Corners<N>) -> Outlines<N> {
        let lanes: [[f32; OUTLINE]; N] = std::array::from_fn(|l| Self::lane(c, l));
        Outlines(std::array::from_fn(|i| {
            std::array::from_fn(|l| lanes[l][i])
        }))
    }

    /// Lane `l`'s outline, value by value (see [`Outlines`]).
    #[inline(always)]
    fn lane(c: &Corners<N>, l: usize) -> [f32; OUTLINE] {
        // The five distinct edges b–d, d–a, a–b (triangle 1), d–c, c–a (triangle 2): each
        // one's origin and delta in canonical order, and +1 or −1 for its direction.
        let edges: [([f32; 4], f32); 5] = std::array::from_fn(|e| {
            let (p, q) = [(1, 3), (3, 0), (0, 1), (3, 2), (2, 0)][e];
            let (ax, ay, bx, by) = (c.x[p][l], c.y[p][l], c.x[q][l], c.y[q][l]);
            // `micropolygon.rs`'s canonical order: from the lesser end, (x, y) compared.
            let forward = (ax < bx) | ((ax == bx) & (ay <= by));
            let edge = if forward {
                [ax, ay, bx - ax, by - ay]
            } else {
                [bx, by, ax - bx, ay - by]
            };
            (edge, if forward { 1.0 } else { -1.0 })
        });
        // An edge's function times `s` at corner `k`, as the block test evaluates it.
        let eval = |([ox, oy, dx, dy], sign): ([f32; 4], f32), s: f32, k: usize| {
            let (a, b) = (s * sign * dx, s * sign * -dy);
            mul_add(a, c.y[k][l] - oy, b * (c.x[k][l] - ox))
        };
        // Each triangle's orientation: its edge a → b at d, and a → d (edge d–a reversed)
        // at c; none without area.
        let area1 = eval(edges[2], 1.0, 3);
        let area2 = eval(edges[1], -1.0, 2);
        let orientation = |area: f32| {
            let some = (area != 0.0) & area.is_finite();
            match (some, area > 0.0) {
                (false, _) => 0.0,
                (true, true) => 1.0,
                (true, false) => -1.0,
            }
        };
        let (s1, s2) = (orientation(area1), orientation(area2));
        let mut o = [0.0f32; OUTLINE];
        for (e, (edge, _)) in edges.iter().enumerate() {
            o[2 * e] = edge[0];
            o[2 * e + 1] = edge[1];
        }
        let turns = [s1, s1, s1, s2, s2, -s2];
        for (k, (&e, s)) in ORIGIN.iter().zip(turns).enumerate() {
            let ([_, _, dx, dy], sign) = edges[e];
            o[10 + 2 * k] = s * sign * dx;
            o[10 + 2 * k + 1] = s * sign * -dy;
        }
        let z = |k: usize| c.z[k][l];
        let depths = [
            z(0),
            z(1) - z(0),
            z(3) - z(0),
            z(0),
            z(3) - z(0),
            z(2) - z(0),
        ];
        o[22..].copy_from_slice(&depths);
        o
    }
}

impl Outlines {
    /// [`Outlines::new`] for a block of moving micropolygons (one per lane), made for every
    /// lane at once: the same operations on the same values, bit for bit, in eight-wide
    /// arithmetic read straight from the corners' lanes, rather than lane by lane and then
    /// transposed (which cost the moving sampler about 750 instructions a block, most of them
    /// shuffles).
    #[inline(always)]
    pub(super) fn wide(c: &Corners) -> Outlines {
        use wide::{CmpEq, CmpLe, CmpNe};
        let (x, y, z): ([f32x8; 4], [f32x8; 4], [f32x8; 4]) = (
            std::array::from_fn(|k| f32x8::from(c.x[k])),
            std::array::from_fn(|k| f32x8::from(c.y[k])),
            std::array::from_fn(|k| f32x8::from(c.z[k])),
        );
        let (one, zero) = (f32x8::ONE, f32x8::ZERO);
        // Negation as the scalar `-` makes it, flipping the sign bit (`f32x8`'s `-` is a
        // subtraction from +0, which turns −0 into +0).
        let neg = |v: f32x8| v ^ f32x8::splat(-0.0);
        // As `lane`: each distinct edge's origin and delta in canonical order, and its sign.
        let edges: [([f32x8; 4], f32x8); 5] = std::array::from_fn(|e| {
            let (p, q) = [(1, 3), (3, 0), (0, 1), (3, 2), (2, 0)][e];
            let (ax, ay, bx, by) = (x[p], y[p], x[q], y[q]);
            let forward = ax.cmp_lt(bx) | (ax.cmp_eq(bx) & ay.cmp_le(by));
            let edge = [
                forward.blend(ax, bx),
                forward.blend(ay, by),
                forward.blend(bx - ax, ax - bx),
                forward.blend(by - ay, ay - by),
            ];
            (edge, forward.blend(one, neg(one)))
        });
        let eval = |([ox, oy, dx, dy], sign): ([f32x8; 4], f32x8), s: f32x8, k: usize| {
            let (a, b) = (s * sign * dx, s * sign * neg(dy));
            a.mul_add(y[k] - oy, b * (x[k] - ox))
        };
        let orientation = |area: f32x8| {
            let some = area.cmp_ne(zero) & area.is_finite();
            some.blend(area.cmp_gt(zero).blend(one, neg(one)), zero)
        };
        let s1 = orientation(eval(edges[2], one, 3));
        let s2 = orientation(eval(edges[1], neg(one), 2));
        let mut o = [zero; OUTLINE];
        for (e, (edge, _)) in edges.iter().enumerate() {
            o[2 * e] = edge[0];
            o[2 * e + 1] = edge[1];
        }
        let turns = [s1, s1, s1, s2, s2, neg(s2)];
        for (k, (&e, s)) in ORIGIN.iter().zip(turns).enumerate() {
            let ([_, _, dx, dy], sign) = edges[e];
            o[10 + 2 * k] = s * sign * dx;
            o[10 + 2 * k + 1] = s * sign * neg(dy);
        }
        let depths = [
            z[0],
            z[1] - z[0],
            z[3] - z[0],
            z[0],
            z[3] - z[0],
            z[2] - z[0],
        ];
        o[22..].copy_from_slice(&depths);
        Outlines(std::array::from_fn(|i| o[i].to_array()))
    }
}

impl<const N: usize> Outlines<N> {
    /// Value `i` of every lane's micropolygon (the one shared by all when `N` is 1).
    #[inline(always)]
    fn lanes(&self, i: usize) -> f32x8 {
        match self.0[i].as_slice().try_into() {
            Ok(lanes) => f32x8::new(lanes),
            Err(_) => f32x8::splat(self.0[i][0]),
        }
    }
}

/// What a block's test found, per lane.
#[derive(Debug, Clone, Copy)]
pub(super) struct Hits {
    /// Bit `l` set when lane `l`'s sample sees the micropolygon in front of its depth, between
    /// the depth limits.
    pub(super) mask: u32,
    /// Bit `l` set when lane `l`'s hit is in the second triangle (a, d, c) rather than the
    /// first (a, b, d).
    pub(super) second: u32,
    /// All bits set in lane `l` when its point is in the first triangle (a, b, d), none when
    /// not (a select mask for values interpolated over the micropolygon, see `second`).
    pub(super) first: f32x8,
    /// Barycentric coordinates of the hit in its triangle.
    pub(super) bary: [f32x8; 3],
    /// Depth of the hit.
    pub(super) z: f32x8,
}

impl Hits {
    /// No hits: a placeholder where blocks' results are kept.
    pub(super) const NONE: Hits = Hits {
        mask: 0,
        second: 0,
        first: f32x8::ZERO,
        bary: [f32x8::ZERO; 3],
        z: f32x8::ZERO,
    };
}

/// For each block length, all bits set in the lanes it fills and none past it.
const FILLED: [f32x8; LANES + 1] = {
    let mut masks = [f32x8::ZERO; LANES + 1];
    let mut len = 0;
    while len <= LANES {
        let mut lanes = [0.0f32; LANES];
        let mut l = 0;
        while l < len {
            lanes[l] = f32::from_bits(u32::MAX);
            l += 1;
        }
        masks[len] = f32x8::new(lanes);
        len += 1;
    }
    masks
};

/// Tests every filled lane of `block` against the micropolygon `outlines` gives for it, keeping
/// hits with depth in [`near`, `far`] in front of the lane's depth. Lane by lane the same as
/// `Micropolygon::new(..).hit(p)` and `record`'s depth test.
#[inline(always)]
pub(super) fn cover(block: &Block, near: f32, far: f32, outlines: &Outlines) -> Hits {
    let samples = Samples {
        x: &block.x,
        y: &block.y,
        depth: &block.depth,
        len: block.len,
    };
    cover_samples(&samples, near, far, outlines)
}

/// Up to [`LANES`] samples as [`cover_samples`] reads them: positions and the depths they
/// already see, wherever they are stored (a moving block's copies, or a run of the sample
/// buffer's strata).
#[derive(Debug, Clone, Copy)]
pub(super) struct Samples<'a> {
    /// Raster x per lane.
    pub(super) x: &'a Lane<f32>,
    /// Raster y per lane.
    pub(super) y: &'a Lane<f32>,
    /// Depth each lane's sample already sees.
    pub(super) depth: &'a Lane<f32>,
    /// Lanes filled (the others are never hits).
    pub(super) len: usize,
}

/// [`cover`] for `samples` against `outlines` (a micropolygon per lane, or one for all).
#[inline(always)]
pub(super) fn cover_samples<const N: usize>(
    samples: &Samples,
    near: f32,
    far: f32,
    outlines: &Outlines<N>,
) -> Hits {
    let o = |i: usize| outlines.lanes(i);
    let (x, y) = (f32x8::from(*samples.x), f32x8::from(*samples.y));
    // Each distinct edge's sample offsets from its origin.
    let dy: [f32x8; 5] = std::array::from_fn(|e| y - o(2 * e + 1));
    let dx: [f32x8; 5] = std::array::from_fn(|e| x - o(2 * e));
    // Triangle 1's oriented edge values are the first three; triangle 2's the next three.
    let w: [f32x8; 6] = std::array::from_fn(|k| {
        let (e, i) = (ORIGIN[k], 10 + 2 * k);
        o(i).mul_add(dy[e], o(i + 1) * dx[e])
    });
    let zero = f32x8::ZERO;
    // Whether oriented edge values put a point inside their triangle (edges included), as
    // `Triangle::inside` decides (a triangle with no area has all three 0 and covers
    // nothing), and their sum.
    let inside = |w: [f32x8; 3]| {
        let sum = w[0] + w[1] + w[2];
        let inside =
            !(w[0].cmp_lt(zero) | w[1].cmp_lt(zero) | w[2].cmp_lt(zero)) & sum.cmp_gt(zero);
        (inside, sum)
    };
    let (first, sum1) = inside([w[0], w[1], w[2]]);
    let (second, sum2) = inside([w[3], w[4], w[5]]);
    let filled = FILLED[samples.len.min(LANES)];
    let wl: [f32x8; 3] = std::array::from_fn(|k| first.blend(w[k], w[k + 3]));
    // The hit triangle's sum, as `Triangle::inside` adds it.
    let sum = first.blend(sum1, sum2);
    let inverse = f32x8::ONE / sum;
    let bary = wl.map(|w| w * inverse);
    let term = |k: usize| first.blend(o(22 + k), o(25 + k));
    // As `lerp3`: the depth differences weighted and fused onto the first depth.
    let z = term(2).mul_add(bary[2], term(1).mul_add(bary[1], term(0)));
    // As `record`: kept unless outside the depth range or not in front.
    let depth = f32x8::from(*samples.depth);
    let hidden = z.cmp_lt(f32x8::splat(near)) | z.cmp_gt(f32x8::splat(far)) | z.cmp_ge(depth);
    let hit = (first | second) & filled & !hidden;
    Hits {
        mask: hit.move_mask() as u32,
        second: !first.move_mask() as u32 & ((1 << LANES) - 1),
        first,
        bary,
        z,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hiding::micropolygon::Micropolygon;

    /// A small deterministic generator (xorshift), for coordinates on a coarse lattice so that
    /// samples land exactly on edges and corners, where the two tests most easily part.
    struct Lattice(u32);

    impl Lattice {
        fn next(&mut self, steps: u32) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 17;
            self.0 ^= self.0 << 5;
            (self.0 % steps) as f32 * 0.25
        }
    }

    #[test]
    fn a_block_finds_exactly_the_hits_depths_and_barycentrics_of_the_scalar_test() {
        let mut rng = Lattice(0x1234_5678);
        let (near, far) = (0.5, 9.0);
        let (mut hits, mut hidden) = (0, 0);
        for quad in 0..3000 {
            // Corners on a 2-pixel lattice (degenerate, bow-tied and repeated corners
            // included), depths between 0.25 and 10.
            let raster: Vec<Vec3> = (0..4)
                .map(|_| Vec3::new(rng.next(9), rng.next(9), 0.25 + rng.next(40)))
                .collect();
            let scalar = Micropolygon::new(&raster, [0, 1, 2, 3]);
            let mut block = Block::EMPTY;
            let len = 1 + quad % LANES;
            for s in 0..len {
                block.push(s, rng.next(9), rng.next(9), 0.25 + rng.next(44));
            }
            let corners = [raster[0], raster[1], raster[2], raster[3]];
            let lanes = Outlines::<LANES>::new(&Corners::splat(corners));
            let found = cover(&block, near, far, &lanes);
            // One outline shared by every lane finds the same.
            let samples = Samples {
                x: &block.x,
                y: &block.y,
                depth: &block.depth,
                len: block.len,
            };
            let shared = cover_samples(
                &samples,
                near,
                far,
                &Outlines::<1>::new(&Corners::splat(corners)),
            );
            assert_eq!(shared.mask, found.mask);
            assert_eq!(
                shared.z.to_array().map(f32::to_bits),
                found.z.to_array().map(f32::to_bits)
            );
            assert_eq!(found.mask >> len, 0, "bits past the block");
            for l in 0..len {
                let p = glam::Vec2::new(block.x[l], block.y[l]);
                let want = scalar.hit(p).and_then(|(t, bary)| {
                    let z = super::super::buffer::lerp3(bary, t.v.map(|k| raster[k].z));
                    let visible = !(z < near || z > far || z >= block.depth[l]);
                    hidden += usize::from(!visible);
                    visible.then_some((t.v == [0, 3, 2], bary, z))
                });
                let bit = found.mask >> l & 1 == 1;
                assert_eq!(bit, want.is_some(), "quad {raster:?}, sample {p}");
                if let Some((second, bary, z)) = want {
                    hits += 1;
                    assert_eq!(found.second >> l & 1 == 1, second);
                    let got = [0, 1, 2].map(|k| found.bary[k].as_array_ref()[l].to_bits());
                    assert_eq!(got, bary.map(f32::to_bits), "quad {raster:?}, sample {p}");
                    assert_eq!(found.z.as_array_ref()[l].to_bits(), z.to_bits());
                }
            }
        }
        assert!(hits > 1000 && hidden > 300, "{hits} hits, {hidden} hidden");
    }

    #[test]
    fn wide_outlines_are_the_lane_by_lane_ones_bit_for_bit() {
        let mut rng = Lattice(0x9e37_79b9);
        // Lattice corners (shared edges, repeated corners, no area), then some not finite.
        let specials = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, 0.0];
        for block in 0..2000 {
            let mut corners = Corners::EMPTY;
            for l in 0..LANES {
                let mut value = |steps: u32| {
                    let v = rng.next(steps) - 1.0;
                    if block % 7 == 0 && rng.next(16) == 0.0 {
                        specials[rng.next(20) as usize % specials.len()]
                    } else {
                        v
                    }
                };
                let quad: [Vec3; 4] =
                    std::array::from_fn(|_| Vec3::new(value(9), value(9), value(40)));
                corners.set(l, quad);
            }
            let (wide, plain) = (Outlines::wide(&corners), Outlines::<LANES>::new(&corners));
            // Any NaN is as good as another (neither test's payload is kept).
            let same = |a: f32, b: f32| a.to_bits() == b.to_bits() || a.is_nan() && b.is_nan();
            for (i, (w, p)) in wide.0.iter().zip(&plain.0).enumerate() {
                let all = w.iter().zip(p).all(|(&a, &b)| same(a, b));
                assert!(all, "value {i}, block {block}: {w:?} against {p:?}");
            }
        }
    }
}
