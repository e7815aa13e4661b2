//! Bicubic Bezier patches: split by de Casteljau, diced by tabulated Bernstein weights.

use glam::Vec3;

use super::assemble::{assemble, DicedSurface};
use super::edge::{split_sides, EdgeCurve, EdgeRef};
use super::DiceRate;
use super::{Attributes, SplitDirection};
use crate::camera::Camera;
use crate::grid::Grid;

/// A bicubic Bezier patch: 16 control points per motion key, row-major with u fastest
/// (index `4·j + i` is column i along u, row j along v).
#[derive(Debug, Clone)]
pub struct BicubicPatch {
    /// Control nets, one per motion key.
    pub keys: Vec<[Vec3; 16]>,
    /// Shared edges of the sides v = 0, u = 1, v = 1, u = 0.
    pub edges: [EdgeRef; 4],
    /// Object, parameter range, texture coordinates.
    pub attr: Attributes,
}

fn row(net: &[Vec3; 16], j: usize) -> [Vec3; 4] {
    [net[4 * j], net[4 * j + 1], net[4 * j + 2], net[4 * j + 3]]
}

fn column(net: &[Vec3; 16], i: usize) -> [Vec3; 4] {
    [net[i], net[4 + i], net[8 + i], net[12 + i]]
}

/// Splits a cubic Bezier curve at t = ½.
fn de_casteljau(c: [Vec3; 4]) -> ([Vec3; 4], [Vec3; 4]) {
    let ab = (c[0] + c[1]) * 0.5;
    let bc = (c[1] + c[2]) * 0.5;
    let cd = (c[2] + c[3]) * 0.5;
    let abc = (ab + bc) * 0.5;
    let bcd = (bc + cd) * 0.5;
    let m = (abc + bcd) * 0.5;
    ([c[0], ab, abc, m], [m, bcd, cd, c[3]])
}

/// Cubic Bernstein weights and their derivatives at t.
#[inline]
fn bernstein(t: f32) -> ([f32; 4], [f32; 4]) {
    let s = 1.0 - t;
    (
        [s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t],
        [
            -3.0 * s * s,
            3.0 * s * (s - 2.0 * t),
            3.0 * t * (2.0 * s - t),
            3.0 * t * t,
        ],
    )
}

#[inline]
fn combine(w: &[f32; 4], p: &[Vec3; 4]) -> Vec3 {
    p[0] * w[0] + p[1] * w[1] + p[2] * w[2] + p[3] * w[3]
}

impl BicubicPatch {
    /// A whole input patch; its four sides become shared edges sized for `camera`.
    pub fn new(keys: Vec<[Vec3; 16]>, attr: Attributes, camera: &Camera, rate: DiceRate) -> Self {
        let side = |f: &dyn Fn(&[Vec3; 16]) -> [Vec3; 4]| {
            EdgeCurve::shared(3, keys.iter().map(f).collect(), camera, rate)
        };
        let edges = [
            side(&|n| row(n, 0)),
            side(&|n| column(n, 3)),
            side(&|n| row(n, 3)),
            side(&|n| column(n, 0)),
        ];
        BicubicPatch { keys, edges, attr }
    }

    /// Longest raster length of the surface's rows (along u) and columns (along v) over all keys,
    /// measured through a 5 × 5 lattice of surface points: the control net itself overstates
    /// the length of curved patches, and so the dice rate.
    pub fn net_lengths(&self, camera: &Camera) -> (f32, f32) {
        const N: usize = 5;
        let w: [[f32; 4]; N] = std::array::from_fn(|i| bernstein(i as f32 / (N - 1) as f32).0);
        let mut lu = 0.0f32;
        let mut lv = 0.0f32;
        for net in &self.keys {
            let cols: [[Vec3; 4]; 4] = std::array::from_fn(|i| column(net, i));
            let mut lattice = [[Vec3::ZERO; N]; N];
            for (j, wv) in w.iter().enumerate() {
                let c: [Vec3; 4] = std::array::from_fn(|i| combine(wv, &cols[i]));
                for (i, wu) in w.iter().enumerate() {
                    lattice[j][i] = combine(wu, &c);
                }
            }
            for (k, row) in lattice.iter().enumerate() {
                lu = lu.max(camera.raster_polyline_length(row));
                let col: [Vec3; N] = std::array::from_fn(|j| lattice[j][k]);
                lv = lv.max(camera.raster_polyline_length(&col));
            }
        }
        (lu, lv)
    }

    /// The halves at u = ½ or v = ½, sharing a new edge along the cut.
    pub fn split(
        &self,
        dir: SplitDirection,
        eye_split: bool,
        camera: &Camera,
        rate: DiceRate,
    ) -> [BicubicPatch; 2] {
        let mut a = Vec::with_capacity(self.keys.len());
        let mut b = Vec::with_capacity(self.keys.len());
        for net in &self.keys {
            let (mut na, mut nb) = ([Vec3::ZERO; 16], [Vec3::ZERO; 16]);
            for k in 0..4 {
                match dir {
                    SplitDirection::U => {
                        let (l, r) = de_casteljau(row(net, k));
                        na[4 * k..4 * k + 4].copy_from_slice(&l);
                        nb[4 * k..4 * k + 4].copy_from_slice(&r);
                    }
                    SplitDirection::V => {
                        let (l, r) = de_casteljau(column(net, k));
                        for j in 0..4 {
                            na[4 * j + k] = l[j];
                            nb[4 * j + k] = r[j];
                        }
                    }
                }
            }
            a.push(na);
            b.push(nb);
        }
        let [attr_a, attr_b] = self.attr.split(dir, eye_split);
        let cut_points = match dir {
            SplitDirection::U => a.iter().map(|n| column(n, 3)).collect(),
            SplitDirection::V => a.iter().map(|n| row(n, 3)).collect(),
        };
        let cut = EdgeCurve::shared(3, cut_points, camera, rate);
        let edges = split_sides(&self.edges, dir, cut);
        let [ea, eb] = edges;
        [
            BicubicPatch {
                keys: a,
                edges: ea,
                attr: attr_a,
            },
            BicubicPatch {
                keys: b,
                edges: eb,
                attr: attr_b,
            },
        ]
    }

    /// Position and derivatives at local (u, v) of key 0.
    fn eval(&self, u: f32, v: f32) -> (Vec3, Vec3, Vec3) {
        let net = &self.keys[0];
        let (bu, dbu) = bernstein(u);
        let (bv, dbv) = bernstein(v);
        let c: [Vec3; 4] = std::array::from_fn(|i| combine(&bv, &column(net, i)));
        let d: [Vec3; 4] = std::array::from_fn(|i| combine(&dbv, &column(net, i)));
        (combine(&bu, &c), combine(&dbu, &c), combine(&bu, &d))
    }

    /// Dices into `nu` × `nv` micropolygons.
    pub fn dice(&self, nu: usize, nv: usize) -> Grid {
        let wu: Vec<_> = (0..=nu).map(|i| bernstein(i as f32 / nu as f32)).collect();
        let wv: Vec<_> = (0..=nv).map(|j| bernstein(j as f32 / nv as f32)).collect();
        let count = (nu + 1) * (nv + 1);
        let positions = |net: &[Vec3; 16]| -> Vec<Vec3> {
            let cols: [[Vec3; 4]; 4] = std::array::from_fn(|i| column(net, i));
            let mut p = Vec::with_capacity(count);
            for (bv, _) in &wv {
                let c: [Vec3; 4] = std::array::from_fn(|i| combine(bv, &cols[i]));
                p.extend(wu.iter().map(|(bu, _)| combine(bu, &c)));
            }
            p
        };
        let net = &self.keys[0];
        let cols: [[Vec3; 4]; 4] = std::array::from_fn(|i| column(net, i));
        let mut p = Vec::with_capacity(count);
        let mut dpdu = Vec::with_capacity(count);
        let mut dpdv = Vec::with_capacity(count);
        for (bv, dbv) in &wv {
            let c: [Vec3; 4] = std::array::from_fn(|i| combine(bv, &cols[i]));
            let d: [Vec3; 4] = std::array::from_fn(|i| combine(dbv, &cols[i]));
            for (bu, dbu) in &wu {
                p.push(combine(bu, &c));
                dpdu.push(combine(dbu, &c));
                dpdv.push(combine(bu, &d));
            }
        }
        let surface = DicedSurface {
            p,
            motion_p: self.keys[1..].iter().map(positions).collect(),
            dpdu,
            dpdv,
            derivatives_at: |u, v| {
                let (_, a, b) = self.eval(u, v);
                (a, b)
            },
            corner_normals: None,
        };
        assemble(nu, nv, &self.attr, &self.edges, surface)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn planar_patch(camera: &Camera) -> BicubicPatch {
        // A wavy-parameterised but planar patch in the plane z = 4 + 0.5 x.
        let net: [Vec3; 16] = std::array::from_fn(|k| {
            let (i, j) = ((k % 4) as f32, (k / 4) as f32);
            let x = -1.0 + i * 0.7 + 0.1 * (j * 1.3).sin();
            let y = -1.0 + j * 0.6 + 0.15 * (i * 2.1).cos();
            Vec3::new(x, y, 4.0 + 0.5 * x)
        });
        let st = [Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE];
        BicubicPatch::new(
            vec![net],
            Attributes::new(0, [0.0, 1.0, 0.0, 1.0], st, false),
            camera,
            DiceRate::new(1.0),
        )
    }

    #[test]
    fn planar_patch_dices_onto_its_plane() {
        let cam = Camera::test_perspective(64, 64, 60.0);
        let patch = planar_patch(&cam);
        let [a, _] = patch.split(SplitDirection::U, false, &cam, DiceRate::new(1.0));
        let [_, b] = a.split(SplitDirection::V, false, &cam, DiceRate::new(1.0));
        for g in [patch.dice(8, 8), b.dice(4, 16)] {
            for (p, n) in g.p.iter().zip(&g.n) {
                assert!((p.z - (4.0 + 0.5 * p.x)).abs() < 1e-5, "{p} off the plane");
                let plane_n = Vec3::new(-0.5, 0.0, 1.0).normalize();
                assert!(n.dot(plane_n).abs() > 0.9999, "normal {n}");
            }
        }
        // The split halves' parameters and st cover the right quarter.
        let g = b.dice(4, 4);
        assert_eq!(g.u[0], 0.0);
        assert_eq!(*g.u.last().unwrap(), 0.5);
        assert_eq!(g.v[0], 0.5);
        assert_eq!(*g.t.last().unwrap(), 1.0);
    }

    #[test]
    fn split_halves_meet_exactly() {
        let cam = Camera::test_perspective(64, 64, 60.0);
        let patch = planar_patch(&cam);
        let [a, b] = patch.split(SplitDirection::U, false, &cam, DiceRate::new(1.0));
        // Diced at different rates, the shared side's vertices of the coarser grid are
        // vertices of the finer one, bit for bit.
        let (ga, gb) = (a.dice(4, 8), b.dice(8, 2));
        for j in 0..=2 {
            let pa = ga.p[(j * 4) * 5 + 4];
            let pb = gb.p[j * 9];
            assert_eq!(pa, pb);
        }
    }

    #[test]
    fn evaluation_matches_de_casteljau() {
        let cam = Camera::test_perspective(64, 64, 60.0);
        let patch = planar_patch(&cam);
        let [l, _] = patch.split(SplitDirection::U, false, &cam, DiceRate::new(1.0));
        let (p, _, _) = patch.eval(0.25, 0.7);
        let (q, _, _) = l.eval(0.5, 0.7);
        assert!((p - q).length() < 1e-5);
    }
}
