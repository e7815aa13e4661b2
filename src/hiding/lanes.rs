//! Point-in-micropolygon tests for a block of [`LANES`] samples at once: the same arithmetic
//! as [`Micropolygon::hit`](super::micropolygon::Micropolygon::hit) and the depth test of
//! `record`, written lane by lane without a branch so the compiler vectorises it, and a mask of
//! the samples a micropolygon covers in front of what they already see.
//!
//! Most candidate samples of a micropolygon miss it, unpredictably, so testing them one by one
//! spends its time on mispredicted branches; here a block's misses cost a few vector
//! instructions and only the hits are visited (bit by bit of [`Hits::mask`]). Every value is
//! computed exactly as the scalar test computes it (the canonical edge order that keeps
//! neighbours watertight included), so the image does not change.

use glam::Vec3;

/// Samples tested at once: two SSE or one AVX register of `f32`.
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

/// A moving micropolygon's corners in each lane of a block, each lane's moved to its sample's
/// time and lens position.
#[derive(Debug, Clone, Copy)]
pub(super) struct LaneCorners {
    /// Raster x of corners a, b, c, d per lane.
    x: [Lane<f32>; 4],
    /// Raster y of the corners per lane.
    y: [Lane<f32>; 4],
    /// Depth of the corners per lane.
    z: [Lane<f32>; 4],
}

impl LaneCorners {
    /// No corners yet.
    pub(super) const EMPTY: LaneCorners = LaneCorners {
        x: [[0.0; LANES]; 4],
        y: [[0.0; LANES]; 4],
        z: [[0.0; LANES]; 4],
    };

    /// Sets lane `l`'s corners.
    #[inline(always)]
    pub(super) fn set(&mut self, l: usize, corners: [Vec3; 4]) {
        for (k, p) in corners.iter().enumerate() {
            (self.x[k][l], self.y[k][l], self.z[k][l]) = (p.x, p.y, p.z);
        }
    }

    /// Corner `k` in lane `l`.
    #[inline(always)]
    pub(super) fn get(&self, k: usize, l: usize) -> Vec3 {
        Vec3::new(self.x[k][l], self.y[k][l], self.z[k][l])
    }
}

/// What a block's test found, per lane.
#[derive(Debug, Clone, Copy)]
pub(super) struct Hits {
    /// Bit `l` set when lane `l`'s sample sees the micropolygon in front of its depth, between
    /// the depth limits.
    pub(super) mask: u32,
    /// Whether the hit is in the second triangle (a, d, c) rather than the first (a, b, d).
    pub(super) second: Lane<bool>,
    /// Barycentric coordinates of the hit in its triangle.
    pub(super) bary: [Lane<f32>; 3],
    /// Depth of the hit.
    pub(super) z: Lane<f32>,
}

/// An edge function in canonical vertex order, as `micropolygon.rs` evaluates it: the value at
/// (`x`, `y`) of the edge from `a` to `b`.
#[inline(always)]
fn edge(a: Vec3, b: Vec3, x: f32, y: f32) -> f32 {
    let forward = a.x < b.x || (a.x == b.x && a.y <= b.y);
    let (o, sign) = if forward { (a, 1.0) } else { (b, -1.0) };
    let (dx, dy) = if forward {
        (b.x - a.x, b.y - a.y)
    } else {
        (a.x - b.x, a.y - b.y)
    };
    sign * (dx * (y - o.y) - dy * (x - o.x))
}

/// The orientation of triangle (`p`, `q`, `r`) (its edge `p → q` at `r`), or 0 when it has no
/// area on screen (or a coordinate is not finite): such a triangle covers nothing.
#[inline(always)]
fn orientation(p: Vec3, q: Vec3, r: Vec3) -> f32 {
    let area = edge(p, q, r.x, r.y);
    if area != 0.0 && area.is_finite() {
        area.signum()
    } else {
        0.0
    }
}

/// Whether oriented edge values `w` put a point inside a triangle of orientation `sign`
/// (edges included), as `Triangle::inside` decides.
#[inline(always)]
fn inside(sign: f32, w: [f32; 3]) -> bool {
    sign != 0.0 && !(w[0] < 0.0 || w[1] < 0.0 || w[2] < 0.0) && w[0] + w[1] + w[2] > 0.0
}

/// Tests every filled lane of `block` against the micropolygon whose corners (a, b, c, d) in
/// lane `l` are `corner(k, l)`, keeping hits with depth in [`near`, `far`] in front of the
/// lane's depth. Lane by lane the same as `Micropolygon::new(..).hit(p)` and `record`'s depth
/// test.
#[inline(always)]
pub(super) fn cover(
    block: &Block,
    near: f32,
    far: f32,
    corner: impl Fn(usize, usize) -> Vec3,
) -> Hits {
    let mut hit: Lane<bool> = [false; LANES];
    let mut second: Lane<bool> = [false; LANES];
    let mut bary = [[0.0f32; LANES]; 3];
    let mut z: Lane<f32> = [0.0; LANES];
    for l in 0..LANES {
        let [a, b, c, d] = [0, 1, 2, 3].map(|k| corner(k, l));
        let (x, y) = (block.x[l], block.y[l]);
        // Triangle 1 is (a, b, d), triangle 2 is (a, d, c); the diagonal's edge function is
        // shared (both orders of a–d evaluate it from the same canonical end).
        let (s1, s2) = (orientation(a, b, d), orientation(a, d, c));
        let diagonal = edge(d, a, x, y);
        let w1 = [s1 * edge(b, d, x, y), s1 * diagonal, s1 * edge(a, b, x, y)];
        let w2 = [s2 * edge(d, c, x, y), s2 * edge(c, a, x, y), s2 * -diagonal];
        let in1 = inside(s1, w1);
        let in2 = inside(s2, w2);
        let w = if in1 { w1 } else { w2 };
        let sum = w[0] + w[1] + w[2];
        let bc = w.map(|w| w / sum);
        let zs = if in1 {
            [a.z, b.z, d.z]
        } else {
            [a.z, d.z, c.z]
        };
        let depth = zs[0] + bc[1] * (zs[1] - zs[0]) + bc[2] * (zs[2] - zs[0]);
        // As `record`: kept unless outside the depth range or not in front.
        let visible = !(depth < near || depth > far || depth >= block.depth[l]);
        hit[l] = (in1 || in2) && visible && l < block.len;
        second[l] = !in1;
        for k in 0..3 {
            bary[k][l] = bc[k];
        }
        z[l] = depth;
    }
    let mut mask = 0u32;
    for (l, &h) in hit.iter().enumerate() {
        mask |= u32::from(h) << l;
    }
    Hits {
        mask,
        second,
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
            let found = cover(&block, near, far, |k, _| raster[k]);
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
                    assert_eq!(found.second[l], second);
                    let got = [0, 1, 2].map(|k| found.bary[k][l].to_bits());
                    assert_eq!(got, bary.map(f32::to_bits), "quad {raster:?}, sample {p}");
                    assert_eq!(found.z[l].to_bits(), z.to_bits());
                }
            }
        }
        assert!(hits > 1000 && hidden > 300, "{hits} hits, {hidden} hidden");
    }
}
