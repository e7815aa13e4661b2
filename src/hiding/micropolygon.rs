//! Point-in-micropolygon tests one sample at a time, the specification the block test of
//! `lanes.rs` (which the hider runs) is checked against bit for bit: a micropolygon as two
//! triangles of edge functions evaluated so that neighbours sharing an edge leave no sample
//! uncovered between them.

use glam::{Vec2, Vec3};

use super::lanes::mul_add;

/// One triangle of a micropolygon, ready for point tests.
#[derive(Debug, Clone, Copy)]
pub(super) struct Triangle {
    /// The grid vertices of its corners.
    pub(super) v: [usize; 3],
    /// Its edges' functions, oriented so that they are positive inside.
    edges: [Oriented; 3],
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
        let area = edges[2].oriented(1.0).eval(q[2]);
        (area != 0.0 && area.is_finite()).then(|| {
            let sign = area.signum();
            Triangle {
                v,
                edges: edges.map(|e| e.oriented(sign)),
                sign,
            }
        })
    }

    /// Barycentric coordinates of `p` if it is inside (edges included).
    #[inline]
    fn hit(&self, p: Vec2) -> Option<[f32; 3]> {
        let w = self.edges.map(|e| e.eval(p));
        Self::inside(w)
    }

    /// As [`Triangle::hit`], with the oriented value of edge `k` at `p` already known.
    #[inline]
    fn hit_knowing(&self, p: Vec2, k: usize, wk: f32) -> Option<[f32; 3]> {
        let mut w = [wk; 3];
        for (i, e) in self.edges.iter().enumerate() {
            if i != k {
                w[i] = e.eval(p);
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
        // One division, as the block test makes it (a division costs several multiplies).
        let inverse = 1.0 / sum;
        (sum > 0.0).then(|| w.map(|w| w * inverse))
    }
}

/// A micropolygon as two triangles (a, b, d) and (a, d, c) sharing the diagonal a–d. When both
/// face the same way, the diagonal's edge function alone says which one a sample can be in.
#[derive(Debug, Clone, Copy)]
pub(super) struct Micropolygon {
    tris: [Option<Triangle>; 2],
    /// The diagonal a → d, when the two triangles face the same way.
    diagonal: Option<Edge>,
}

impl Micropolygon {
    /// The micropolygon of grid vertices `[a, b, c, d]` ((i,j), (i+1,j), (i,j+1), (i+1,j+1)).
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
        Micropolygon { tris, diagonal }
    }

    /// The triangle `p` is in and its barycentric coordinates there.
    #[inline(always)]
    pub(super) fn hit(&self, p: Vec2) -> Option<(&Triangle, [f32; 3])> {
        if let (Some(diag), [Some(t1), Some(t2)]) = (self.diagonal, &self.tris) {
            // Triangle (a, d, c) has a → d as edge 2; (a, b, d) has d → a, exactly opposite,
            // as edge 1 (canonical evaluation).
            let e = diag.oriented(t2.sign).eval(p);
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
    /// The edge's lesser end ((x, y) compared): where it is evaluated from.
    origin: Vec2,
    /// From the lesser end to the other.
    delta: Vec2,
    /// +1 when the edge runs in canonical order (from its lesser end), −1 when against it.
    sign: f32,
}

impl Edge {
    #[inline]
    fn new(a: Vec2, b: Vec2) -> Edge {
        let forward = (a.x, a.y) <= (b.x, b.y);
        let (origin, delta) = if forward { (a, b - a) } else { (b, a - b) };
        Edge {
            origin,
            delta,
            sign: if forward { 1.0 } else { -1.0 },
        }
    }

    /// The edge's function times `sign` (a triangle's orientation: 1, −1, or 0 for none).
    #[inline]
    fn oriented(&self, sign: f32) -> Oriented {
        let s = sign * self.sign;
        Oriented {
            origin: self.origin,
            slope: [s * self.delta.x, s * -self.delta.y],
        }
    }
}

/// An edge function with its orientation folded in: `a · (y − oy) + b · (x − ox)` from the
/// edge's canonical origin, the first product fused with the sum as the block test does it.
/// Negating `a` and `b` negates the value exactly, so two triangles sharing an edge still see
/// exactly opposite values; measuring from a corner keeps the products small, so the edges
/// through a corner still meet there to within rounding of a pixel's fraction.
#[derive(Debug, Clone, Copy)]
struct Oriented {
    origin: Vec2,
    slope: [f32; 2],
}

impl Oriented {
    #[inline]
    fn eval(&self, p: Vec2) -> f32 {
        let [a, b] = self.slope;
        mul_add(a, p.y - self.origin.y, b * (p.x - self.origin.x))
    }
}
