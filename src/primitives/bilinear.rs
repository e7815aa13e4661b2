//! Bilinear patches: four corners, what polygons become. Split by halving, diced by lerps.

use glam::Vec3;

use super::assemble::{assemble, DicedSurface};
use super::edge::{split_sides, EdgeCurve, EdgeRef};
use super::DiceRate;
use super::{Attributes, SplitDirection};
use crate::camera::Camera;
use crate::grid::Grid;

/// A bilinear patch with corners (u,v) = (0,0), (1,0), (0,1), (1,1) per motion key. A triangle
/// is one with its last two corners equal.
#[derive(Debug, Clone)]
pub struct BilinearPatch {
    /// Corners, one set per motion key.
    pub keys: Vec<[Vec3; 4]>,
    /// Optional shading normals at the corners (camera space, at the shading key).
    pub normals: Option<[Vec3; 4]>,
    /// Shared edges of the sides v = 0, u = 1, v = 1, u = 0.
    pub edges: [EdgeRef; 4],
    /// Object, parameter range, texture coordinates.
    pub attr: Attributes,
}

/// The corner pairs of the sides v = 0, u = 1, v = 1, u = 0, in the side's direction.
const SIDES: [(usize, usize); 4] = [(0, 1), (1, 3), (2, 3), (0, 2)];

#[inline]
fn bilerp(c: &[Vec3; 4], u: f32, v: f32) -> Vec3 {
    let a = c[0] + (c[1] - c[0]) * u;
    let b = c[2] + (c[3] - c[2]) * u;
    a + (b - a) * v
}

fn halves(c: &[Vec3; 4], dir: SplitDirection) -> ([Vec3; 4], [Vec3; 4]) {
    match dir {
        SplitDirection::U => {
            let m0 = (c[0] + c[1]) * 0.5;
            let m1 = (c[2] + c[3]) * 0.5;
            ([c[0], m0, c[2], m1], [m0, c[1], m1, c[3]])
        }
        SplitDirection::V => {
            let m0 = (c[0] + c[2]) * 0.5;
            let m1 = (c[1] + c[3]) * 0.5;
            ([c[0], c[1], m0, m1], [m0, m1, c[2], c[3]])
        }
    }
}

/// The raster distance of `apex` from the line through `a` and `b`, or `None` when a corner
/// is not in front of the eye (or the base has no length on screen).
fn raster_height(camera: &Camera, a: Vec3, b: Vec3, apex: Vec3) -> Option<f32> {
    let near = camera.near.max(camera.eye_epsilon());
    if a.z < near || b.z < near || apex.z < near {
        return None;
    }
    let [pa, pb, pc] = [a, b, apex].map(|p| camera.project(p).truncate());
    let base = pb - pa;
    let length = base.length();
    let height = base.perp_dot(pc - pa).abs() / length;
    height.is_finite().then_some(height)
}

fn line(a: Vec3, b: Vec3) -> [Vec3; 4] {
    [a, b, b, b]
}

impl BilinearPatch {
    /// A whole input patch; its sides become shared straight edges sized for `camera`.
    pub fn new(
        keys: Vec<[Vec3; 4]>,
        normals: Option<[Vec3; 4]>,
        attr: Attributes,
        camera: &Camera,
        rate: DiceRate,
    ) -> Self {
        let edges = SIDES.map(|(a, b)| {
            EdgeCurve::shared(
                1,
                keys.iter().map(|c| line(c[a], c[b])).collect(),
                camera,
                rate,
            )
        });
        BilinearPatch {
            keys,
            normals,
            edges,
            attr,
        }
    }

    /// Longest raster length of the sides along u and along v over all keys. A triangle
    /// (collapsed at its corners (0,1) = (1,1)), or a piece of one (its row v = 1 parallel to
    /// its base v = 0), is measured along v by its height over the base rather than its longer
    /// slanted side: its micropolygons are then about the shading rate in area (skewed along
    /// the slanted sides), where the slanted side's length made a right triangle diced from a
    /// leg √2 times as many.
    pub fn net_lengths(&self, camera: &Camera) -> (f32, f32) {
        let mut lu = 0.0f32;
        let mut lv = 0.0f32;
        for c in &self.keys {
            let len = |a: usize, b: usize| camera.raster_polyline_length(&[c[a], c[b]]);
            lu = lu.max(len(0, 1)).max(len(2, 3));
            let side = len(0, 2).max(len(1, 3));
            let height = if self.attr.triangle {
                let over_base = |p: Vec3| raster_height(camera, c[0], c[1], p);
                match (over_base(c[2]), over_base(c[3])) {
                    (Some(h2), Some(h3)) => h2.max(h3).min(side),
                    _ => side,
                }
            } else {
                side
            };
            lv = lv.max(height);
        }
        (lu, lv)
    }

    /// The halves at u = ½ or v = ½, sharing a new straight edge along the cut.
    pub fn split(
        &self,
        dir: SplitDirection,
        eye_split: bool,
        camera: &Camera,
        rate: DiceRate,
    ) -> [BilinearPatch; 2] {
        let (a, b): (Vec<_>, Vec<_>) = self.keys.iter().map(|c| halves(c, dir)).unzip();
        let (na, nb) = match self.normals {
            Some(n) => {
                let (x, y) = halves(&n, dir);
                (Some(x), Some(y))
            }
            None => (None, None),
        };
        let [attr_a, attr_b] = self.attr.split(dir, eye_split);
        let cut_side = match dir {
            SplitDirection::U => SIDES[1],
            SplitDirection::V => SIDES[2],
        };
        let cut = EdgeCurve::shared(
            1,
            a.iter()
                .map(|c| line(c[cut_side.0], c[cut_side.1]))
                .collect(),
            camera,
            rate,
        );
        let [ea, eb] = split_sides(&self.edges, dir, cut);
        [
            BilinearPatch {
                keys: a,
                normals: na,
                edges: ea,
                attr: attr_a,
            },
            BilinearPatch {
                keys: b,
                normals: nb,
                edges: eb,
                attr: attr_b,
            },
        ]
    }

    /// Derivatives at local (u, v) of key 0.
    fn derivatives(&self, u: f32, v: f32) -> (Vec3, Vec3) {
        let c = &self.keys[0];
        let du = (c[1] - c[0]) + ((c[3] - c[2]) - (c[1] - c[0])) * v;
        let dv = (c[2] - c[0]) + ((c[3] - c[1]) - (c[2] - c[0])) * u;
        (du, dv)
    }

    /// Dices into `nu` × `nv` micropolygons.
    pub fn dice(&self, nu: usize, nv: usize) -> Grid {
        let count = (nu + 1) * (nv + 1);
        let positions = |c: &[Vec3; 4]| -> Vec<Vec3> {
            let mut p = Vec::with_capacity(count);
            for j in 0..=nv {
                let v = j as f32 / nv as f32;
                p.extend((0..=nu).map(|i| bilerp(c, i as f32 / nu as f32, v)));
            }
            p
        };
        let mut dpdu = Vec::with_capacity(count);
        let mut dpdv = Vec::with_capacity(count);
        for j in 0..=nv {
            for i in 0..=nu {
                let (a, b) = self.derivatives(i as f32 / nu as f32, j as f32 / nv as f32);
                dpdu.push(a);
                dpdv.push(b);
            }
        }
        let surface = DicedSurface {
            p: positions(&self.keys[0]),
            motion_p: self.keys[1..].iter().map(positions).collect(),
            dpdu,
            dpdv,
            derivatives_at: |u, v| self.derivatives(u, v),
            corner_normals: self.normals,
        };
        assemble(nu, nv, &self.attr, &self.edges, surface)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn bilinear_patch_dices_onto_its_analytic_surface() {
        let cam = Camera::test_perspective(64, 64, 60.0);
        // A twisted (non-planar) quad: the hyperbolic paraboloid z = 5 + x·y.
        let c = [
            Vec3::new(-1.0, -1.0, 6.0),
            Vec3::new(1.0, -1.0, 4.0),
            Vec3::new(-1.0, 1.0, 4.0),
            Vec3::new(1.0, 1.0, 6.0),
        ];
        let st = [Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE];
        let attr = Attributes::new(0, [0.0, 1.0, 0.0, 1.0], st, false);
        let patch = BilinearPatch::new(vec![c], None, attr, &cam, DiceRate::new(1.0));
        let [_, half] = patch.split(SplitDirection::V, false, &cam, DiceRate::new(1.0));
        for g in [patch.dice(6, 6), half.dice(8, 4)] {
            for p in &g.p {
                assert!((p.z - (5.0 + p.x * p.y)).abs() < 1e-5, "{p}");
            }
            for ((n, p), (du, dv)) in g.n.iter().zip(&g.p).zip(g.dpdu.iter().zip(&g.dpdv)) {
                // Normal of z = 5 + xy is (-y, -x, 1) up to sign and length.
                let want = Vec3::new(-p.y, -p.x, 1.0).normalize();
                assert!(n.dot(want).abs() > 0.9999, "{n} vs {want}");
                assert!(du.length() > 0.0 && dv.length() > 0.0);
            }
        }
    }

    #[test]
    fn triangle_has_a_normal_at_its_collapsed_corner() {
        let cam = Camera::test_perspective(64, 64, 60.0);
        let c = [
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::new(1.0, 0.0, 5.0),
            Vec3::new(0.0, 1.0, 5.0),
            Vec3::new(0.0, 1.0, 5.0),
        ];
        let st = [Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::Y];
        let attr = Attributes::new(0, [0.0, 1.0, 0.0, 1.0], st, false);
        let g = BilinearPatch::new(vec![c], None, attr, &cam, DiceRate::new(1.0)).dice(4, 4);
        for n in &g.n {
            assert!((n.z.abs() - 1.0).abs() < 1e-5, "{n}");
        }
    }
}
