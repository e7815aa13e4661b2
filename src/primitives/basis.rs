//! RenderMan's cubic bases and their conversion to Bezier control points.
//!
//! A cubic segment in basis M with geometry G is P(t) = [t³ t² t 1] · M · G. Every basis is
//! turned into Bezier form on input (G_bezier = M_bezier⁻¹ · M · G), so the renderer splits and
//! dices one patch type. The conversion runs separably, rows first, with the same coefficients
//! for every patch, so neighbouring patches of a mesh get bit-identical shared edges.

use glam::Vec3;
use reyes_scene::Basis;

type M4 = [[f64; 4]; 4];

/// RenderMan's basis matrix (`RiBezierBasis` etc.).
fn matrix(basis: Basis) -> M4 {
    match basis {
        Basis::Bezier => [
            [-1.0, 3.0, -3.0, 1.0],
            [3.0, -6.0, 3.0, 0.0],
            [-3.0, 3.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0],
        ],
        Basis::BSpline => scale(
            [
                [-1.0, 3.0, -3.0, 1.0],
                [3.0, -6.0, 3.0, 0.0],
                [-3.0, 0.0, 3.0, 0.0],
                [1.0, 4.0, 1.0, 0.0],
            ],
            1.0 / 6.0,
        ),
        Basis::CatmullRom => scale(
            [
                [-1.0, 3.0, -3.0, 1.0],
                [2.0, -5.0, 4.0, -1.0],
                [-1.0, 0.0, 1.0, 0.0],
                [0.0, 2.0, 0.0, 0.0],
            ],
            0.5,
        ),
        Basis::Hermite => [
            [2.0, 1.0, -2.0, 1.0],
            [-3.0, -2.0, 3.0, -1.0],
            [0.0, 1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0],
        ],
        Basis::Power => [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ],
    }
}

fn scale(m: M4, s: f64) -> M4 {
    m.map(|row| row.map(|x| x * s))
}

fn mul(a: &M4, b: &M4) -> M4 {
    let mut r = [[0.0; 4]; 4];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    r
}

/// The inverse of the Bezier basis matrix.
const BEZIER_INVERSE: M4 = [
    [0.0, 0.0, 0.0, 1.0],
    [0.0, 0.0, 1.0 / 3.0, 1.0],
    [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0],
    [1.0, 1.0, 1.0, 1.0],
];

/// The matrix taking a basis' geometry vector to Bezier control points. Its entries are
/// multiples of 1/36; they are snapped to them so that equal coefficients are bit-identical.
pub fn to_bezier(basis: Basis) -> [[f32; 4]; 4] {
    mul(&BEZIER_INVERSE, &matrix(basis)).map(|row| row.map(|x| ((x * 36.0).round() / 36.0) as f32))
}

/// Converts a 4×4 control net (row-major, u fastest) from the given bases to Bezier.
pub fn patch_to_bezier(points: &[Vec3; 16], u_basis: Basis, v_basis: Basis) -> [Vec3; 16] {
    if u_basis == Basis::Bezier && v_basis == Basis::Bezier {
        return *points;
    }
    let (mu, mv) = (to_bezier(u_basis), to_bezier(v_basis));
    let mut rows = [Vec3::ZERO; 16];
    for r in 0..4 {
        for i in 0..4 {
            rows[r * 4 + i] = (0..4).fold(Vec3::ZERO, |acc, k| acc + points[r * 4 + k] * mu[i][k]);
        }
    }
    let mut out = [Vec3::ZERO; 16];
    for j in 0..4 {
        for i in 0..4 {
            out[j * 4 + i] = (0..4).fold(Vec3::ZERO, |acc, k| acc + rows[k * 4 + i] * mv[j][k]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval_basis(basis: Basis, g: [f64; 4], t: f64) -> f64 {
        let m = matrix(basis);
        let tv = [t * t * t, t * t, t, 1.0];
        (0..4)
            .map(|i| (0..4).map(|k| tv[i] * m[i][k] * g[k]).sum::<f64>())
            .sum()
    }

    fn eval_bezier(b: [f64; 4], t: f64) -> f64 {
        let s = 1.0 - t;
        b[0] * s * s * s + 3.0 * b[1] * s * s * t + 3.0 * b[2] * s * t * t + b[3] * t * t * t
    }

    #[test]
    fn every_basis_converts_to_the_same_curve() {
        let g = [0.3, -1.2, 2.5, 0.7];
        for basis in [
            Basis::Bezier,
            Basis::BSpline,
            Basis::CatmullRom,
            Basis::Hermite,
            Basis::Power,
        ] {
            let m = to_bezier(basis);
            let b: [f64; 4] =
                std::array::from_fn(|i| (0..4).map(|k| m[i][k] as f64 * g[k]).sum::<f64>());
            for t in [0.0, 0.25, 0.6, 1.0] {
                let want = eval_basis(basis, g, t);
                let got = eval_bezier(b, t);
                assert!(
                    (want - got).abs() < 1e-5,
                    "{basis:?} at {t}: {want} vs {got}"
                );
            }
        }
    }

    #[test]
    fn bspline_end_points_are_the_averages() {
        // A uniform B-spline segment starts at (P0 + 4 P1 + P2) / 6.
        let m = to_bezier(Basis::BSpline);
        assert!((m[0][0] - 1.0 / 6.0).abs() < 1e-7 && (m[0][1] - 4.0 / 6.0).abs() < 1e-7);
        assert_eq!(m[0][3], 0.0);
    }
}
