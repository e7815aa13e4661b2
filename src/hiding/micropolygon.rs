//! Point-in-micropolygon tests: a micropolygon as two triangles of edge functions evaluated so
//! that neighbours sharing an edge leave no sample uncovered between them.
//!
//! A convex micropolygon (nearly all are) also keeps its four outer edges, so a run of samples
//! is first screened branch-free, eight at a time in loops the compiler vectorises
//! ([`Micropolygon::candidates`]); only the samples that pass take the exact test.

use glam::{Vec2, Vec3};

/// One triangle of a micropolygon, ready for point tests.
#[derive(Debug, Clone, Copy)]
pub(super) struct Triangle {
    /// The grid vertices of its corners.
    pub(super) v: [usize; 3],
    edges: [Edge; 3],
    sign: f32,
}

impl Triangle {
    /// The triangle of grid vertices `v`, or `None` if it has no area on screen.
    #[inline]
    fn new(raster: &[Vec3], v: [usize; 3]) -> Option<Triangle> {
        let q = v.map(|k| raster[k].truncate());
        let edges = [
            Edge::new(q[1], q[2]),
            Edge::new(q[2], q[0]),
            Edge::new(q[0], q[1]),
        ];
        let area = edges[2].eval(q[2]);
        (area != 0.0 && area.is_finite()).then(|| Triangle {
            v,
            edges,
            sign: area.signum(),
        })
    }

    /// Barycentric coordinates of `p` if it is inside (edges included).
    #[inline]
    fn hit(&self, p: Vec2) -> Option<[f32; 3]> {
        let w = self.edges.map(|e| self.sign * e.eval(p));
        Self::inside(w)
    }

    /// As [`Triangle::hit`], with the oriented value of edge `k` at `p` already known.
    #[inline]
    fn hit_knowing(&self, p: Vec2, k: usize, wk: f32) -> Option<[f32; 3]> {
        let mut w = [wk; 3];
        for (i, e) in self.edges.iter().enumerate() {
            if i != k {
                w[i] = self.sign * e.eval(p);
            }
        }
        Self::inside(w)
    }

    #[inline]
    fn inside(w: [f32; 3]) -> Option<[f32; 3]> {
        if w[0] < 0.0 || w[1] < 0.0 || w[2] < 0.0 {
            return None;
        }
        let sum = w[0] + w[1] + w[2];
        (sum > 0.0).then(|| [w[0] / sum, w[1] / sum, w[2] / sum])
    }
}

/// A micropolygon as two triangles (a, b, d) and (a, d, c) sharing the diagonal a–d. When both
/// face the same way, the diagonal's edge function alone says which one a sample can be in.
#[derive(Debug, Clone, Copy)]
pub(super) struct Micropolygon {
    tris: [Option<Triangle>; 2],
    /// The diagonal a → d, when the two triangles face the same way.
    diagonal: Option<Edge>,
    /// The outer edges a → b → d → c → a, oriented inwards, when the micropolygon is convex.
    outline: Option<Outline>,
}

/// Samples screened at once by [`Micropolygon::candidates`].
pub(super) const SCREEN_WIDTH: usize = 8;

/// A convex micropolygon's outer edges as the screen evaluates them: each `w = nx·(x − ox) +
/// ny·(y − oy)`, positive inside. A sample inside one of the two triangles is inside all four up
/// to rounding, which `tolerance` allows for, so the screen never rejects a hit.
#[derive(Debug, Clone, Copy)]
struct Outline {
    ox: [f32; 4],
    oy: [f32; 4],
    nx: [f32; 4],
    ny: [f32; 4],
    tolerance: [f32; 4],
}

impl Outline {
    /// The outline of the polygon `q` (in order around it), if it is convex and has area.
    fn new(q: [Vec2; 4]) -> Option<Outline> {
        let turn = |i: usize| {
            let (p0, p1, p2) = (q[i], q[(i + 1) % 4], q[(i + 2) % 4]);
            (p1 - p0).perp_dot(p2 - p1)
        };
        let turns = [turn(0), turn(1), turn(2), turn(3)];
        let sign = if turns.iter().all(|&t| t > 0.0) {
            1.0
        } else if turns.iter().all(|&t| t < 0.0) {
            -1.0
        } else {
            return None;
        };
        let mut o = Outline {
            ox: [0.0; 4],
            oy: [0.0; 4],
            nx: [0.0; 4],
            ny: [0.0; 4],
            tolerance: [0.0; 4],
        };
        for i in 0..4 {
            let (a, b) = (q[i], q[(i + 1) % 4]);
            let d = b - a;
            // w = d × (p − a), oriented so that the inside is positive.
            o.ox[i] = a.x;
            o.oy[i] = a.y;
            o.nx[i] = -d.y * sign;
            o.ny[i] = d.x * sign;
            let scale = d.x.abs() + d.y.abs();
            o.tolerance[i] = -1e-4 * scale * (scale + 1.0);
        }
        o.ox.iter().chain(&o.oy).all(|v| v.is_finite()).then_some(o)
    }
}

impl Micropolygon {
    /// The micropolygon of grid vertices `[a, b, c, d]` ((i,j), (i+1,j), (i,j+1), (i+1,j+1)).
    #[inline]
    pub(super) fn new(raster: &[Vec3], [a, b, c, d]: [usize; 4]) -> Micropolygon {
        let tris = [
            Triangle::new(raster, [a, b, d]),
            Triangle::new(raster, [a, d, c]),
        ];
        let diagonal = match tris {
            [Some(t1), Some(t2)] if t1.sign == t2.sign => {
                Some(Edge::new(raster[a].truncate(), raster[d].truncate()))
            }
            _ => None,
        };
        let outline =
            diagonal.and_then(|_| Outline::new([a, b, d, c].map(|k| raster[k].truncate())));
        Micropolygon {
            tris,
            diagonal,
            outline,
        }
    }

    /// Which of up to [`SCREEN_WIDTH`] samples at `p` may be inside (bit `k` for `p[k]`): every
    /// sample [`Micropolygon::hit`] would find inside is among them. A convex micropolygon
    /// screens them against its outline, branch-free over the whole chunk; any other passes
    /// them all to the exact test.
    #[inline(always)]
    pub(super) fn candidates(&self, p: &[Vec2]) -> u32 {
        let n = p.len().min(SCREEN_WIDTH);
        let all = (1u32 << n) - 1;
        let Some(o) = &self.outline else {
            return all;
        };
        let mut x = [0.0f32; SCREEN_WIDTH];
        let mut y = [0.0f32; SCREEN_WIDTH];
        for (k, q) in p.iter().take(n).enumerate() {
            x[k] = q.x;
            y[k] = q.y;
        }
        let mut inside = [true; SCREEN_WIDTH];
        for e in 0..4 {
            for k in 0..SCREEN_WIDTH {
                let w = o.nx[e] * (x[k] - o.ox[e]) + o.ny[e] * (y[k] - o.oy[e]);
                inside[k] &= w >= o.tolerance[e];
            }
        }
        let mut mask = 0u32;
        for (k, &i) in inside.iter().enumerate() {
            mask |= u32::from(i) << k;
        }
        mask & all
    }

    /// The triangle `p` is in and its barycentric coordinates there.
    #[inline(always)]
    pub(super) fn hit(&self, p: Vec2) -> Option<(&Triangle, [f32; 3])> {
        if let (Some(diag), [Some(t1), Some(t2)]) = (self.diagonal, &self.tris) {
            // Triangle (a, d, c) has a → d as edge 2; (a, b, d) has d → a, exactly opposite,
            // as edge 1 (canonical evaluation).
            let e = t2.sign * diag.eval(p);
            if e > 0.0 {
                return t2.hit_knowing(p, 2, e).map(|b| (t2, b));
            }
            if e < 0.0 {
                return t1.hit_knowing(p, 1, -e).map(|b| (t1, b));
            }
        }
        self.tris
            .iter()
            .flatten()
            .find_map(|t| t.hit(p).map(|b| (t, b)))
    }
}

/// An edge function evaluated in a canonical vertex order, so the two triangles sharing an edge
/// compute exactly opposite values and a sample on the edge is inside at least one of them.
#[derive(Debug, Clone, Copy)]
struct Edge {
    origin: Vec2,
    delta: Vec2,
    sign: f32,
}

impl Edge {
    #[inline]
    fn new(a: Vec2, b: Vec2) -> Edge {
        if (a.x, a.y) <= (b.x, b.y) {
            Edge {
                origin: a,
                delta: b - a,
                sign: 1.0,
            }
        } else {
            Edge {
                origin: b,
                delta: a - b,
                sign: -1.0,
            }
        }
    }

    #[inline]
    fn eval(&self, p: Vec2) -> f32 {
        self.sign * (self.delta.x * (p.y - self.origin.y) - self.delta.y * (p.x - self.origin.x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator of values in [0, 1).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    #[test]
    fn the_screen_keeps_every_sample_the_exact_test_hits() {
        let mut rng = Lcg(7);
        let (mut hits, mut screened_out, mut convex) = (0, 0, 0);
        for _ in 0..20_000 {
            // A jittered unit square (convex or not, either winding) somewhere on screen,
            // sometimes at large coordinates where rounding is coarser.
            let offset = Vec2::new(rng.next(), rng.next()) * 1900.0;
            let jitter = rng.next() * 0.9;
            let mut corner = |x: f32, y: f32| {
                let p = Vec2::new(x, y) + (Vec2::new(rng.next(), rng.next()) - 0.5) * jitter;
                (p + offset).extend(1.0)
            };
            let raster = [
                corner(0.0, 0.0),
                corner(1.0, 0.0),
                corner(0.0, 1.0),
                corner(1.0, 1.0),
            ];
            let quad = Micropolygon::new(&raster, [0, 1, 2, 3]);
            convex += usize::from(quad.outline.is_some());
            // Samples over its bound, some exactly on its corners and edges.
            let mut samples: Vec<Vec2> = (0..SCREEN_WIDTH)
                .map(|_| offset + Vec2::new(rng.next(), rng.next()) * 2.0 - 0.5)
                .collect();
            samples[0] = raster[0].truncate();
            samples[1] = raster[0].truncate().lerp(raster[3].truncate(), 0.5);
            samples[2] = raster[1].truncate().lerp(raster[3].truncate(), rng.next());
            let mask = quad.candidates(&samples);
            for (k, p) in samples.iter().enumerate() {
                let inside = mask & (1 << k) != 0;
                if quad.hit(*p).is_some() {
                    hits += 1;
                    assert!(inside, "hit {p} at {k} screened out of {raster:?}");
                } else if !inside {
                    screened_out += 1;
                }
            }
        }
        assert!(convex > 15_000, "{convex} convex of 20000");
        assert!(
            hits > 10_000 && screened_out > 10_000,
            "{hits} hits, {screened_out} out"
        );
    }
}
