//! Cubic bases and RenderMan's patch-mesh rules: how a control net of a basis is cut into
//! patches. Readers check a patch mesh with these rules and the renderer cuts it with them, so
//! the two cannot disagree.

use glam::Vec3;

/// A cubic basis as RenderMan defines it (`RiBezierBasis` and friends), with its step: how
/// many control points one patch advances to the next in a patch mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Basis {
    /// Bezier, step 3.
    Bezier,
    /// Uniform cubic B-spline, step 1.
    BSpline,
    /// Catmull-Rom, step 1.
    CatmullRom,
    /// Hermite (points and tangents interleaved: P0, R0, P1, R1), step 2.
    Hermite,
    /// Power basis (polynomial coefficients), step 4.
    Power,
}

impl Basis {
    /// How many control points the basis advances from one patch to the next in a patch mesh
    /// (RenderMan's `RiBasis` steps).
    pub fn step(self) -> usize {
        match self {
            Basis::Bezier => 3,
            Basis::BSpline | Basis::CatmullRom => 1,
            Basis::Hermite => 2,
            Basis::Power => 4,
        }
    }
}

/// How many patches a patch-mesh direction of `n` control points holds, or why it cannot be cut
/// into patches (RenderMan's rule: unwrapped `(n − 4) / step + 1` with `n ≥ 4` and
/// `(n − 4) % step == 0`; wrapped `n / step` with `n % step == 0`).
pub fn patch_mesh_patches(n: usize, basis: Basis, wrap: bool) -> Result<usize, String> {
    let step = basis.step();
    if wrap {
        if n == 0 || n % step != 0 {
            Err(format!(
                "a wrapped mesh with step {step} needs a positive multiple of {step} points, \
                 not {n}"
            ))
        } else {
            Ok(n / step)
        }
    } else if n < 4 || (n - 4) % step != 0 {
        Err(format!(
            "an unwrapped mesh with step {step} needs 4 + k·{step} points, not {n}"
        ))
    } else {
        Ok((n - 4) / step + 1)
    }
}

/// One direction of a patch mesh: its control-point count, basis and wrapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshAxis {
    /// Control points along this direction.
    pub points: usize,
    /// The basis along it.
    pub basis: Basis,
    /// Whether the mesh is periodic along it.
    pub wrap: bool,
}

/// Which axis of a patch mesh a [`PatchMeshError`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshField {
    /// The u direction (`nu`).
    Nu,
    /// The v direction (`nv`).
    Nv,
    /// The control points themselves (their count).
    Points,
}

/// Why a patch mesh cannot be cut into patches, and which of its fields is at fault.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PatchMeshError {
    /// The field at fault.
    pub field: MeshField,
    /// What is wrong with it.
    pub message: String,
}

/// A valid patch mesh's cut into patches: `patches[0]` × `patches[1]` patches over a `nu` × `nv`
/// net, u varying fastest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PatchMeshLayout {
    u: MeshAxis,
    v: MeshAxis,
    /// Patches along u and along v.
    pub patches: [usize; 2],
}

impl PatchMeshLayout {
    /// Checks a `u.points` × `v.points` mesh holding `point_count` control points.
    pub fn new(u: MeshAxis, v: MeshAxis, point_count: usize) -> Result<Self, PatchMeshError> {
        let axis = |a: MeshAxis, field: MeshField| {
            patch_mesh_patches(a.points, a.basis, a.wrap)
                .map_err(|message| PatchMeshError { field, message })
        };
        let pu = axis(u, MeshField::Nu)?;
        let pv = axis(v, MeshField::Nv)?;
        // Each side is at most usize, so the product is computed in u128.
        let want = u.points as u128 * v.points as u128;
        if point_count as u128 != want {
            return Err(PatchMeshError {
                field: MeshField::Points,
                message: format!(
                    "a {} × {} mesh needs {want} points, got {point_count}",
                    u.points, v.points
                ),
            });
        }
        Ok(PatchMeshLayout {
            u,
            v,
            patches: [pu, pv],
        })
    }

    /// The 16 control points (u fastest) of patch (`i`, `j`) and the range of the mesh's
    /// parameters it covers, `[u0, u1, v0, v1]`, each direction running 0 to 1 over the mesh.
    pub fn patch(&self, points: &[Vec3], i: usize, j: usize) -> ([Vec3; 16], [f32; 4]) {
        let (nu, nv) = (self.u.points, self.v.points);
        let net = std::array::from_fn(|k| {
            let row = (j * self.v.basis.step() + k / 4) % nv;
            let col = (i * self.u.basis.step() + k % 4) % nu;
            points[row * nu + col]
        });
        let [pu, pv] = self.patches.map(|p| p as f32);
        let uv = [
            i as f32 / pu,
            (i + 1) as f32 / pu,
            j as f32 / pv,
            (j + 1) as f32 / pv,
        ];
        (net, uv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patch_mesh_rule() {
        assert_eq!(patch_mesh_patches(4, Basis::Bezier, false), Ok(1));
        assert_eq!(patch_mesh_patches(13, Basis::Bezier, false), Ok(4));
        assert!(patch_mesh_patches(12, Basis::Bezier, false).is_err());
        assert!(patch_mesh_patches(3, Basis::BSpline, false).is_err());
        assert_eq!(patch_mesh_patches(7, Basis::BSpline, false), Ok(4));
        assert_eq!(patch_mesh_patches(8, Basis::CatmullRom, true), Ok(8));
        assert_eq!(patch_mesh_patches(6, Basis::Hermite, true), Ok(3));
        assert!(patch_mesh_patches(5, Basis::Hermite, true).is_err());
        assert!(patch_mesh_patches(0, Basis::BSpline, true).is_err());
        assert_eq!(patch_mesh_patches(8, Basis::Power, false), Ok(2));
    }

    #[test]
    fn layout_checks_the_point_count_and_wraps_around() {
        let axis = |points, wrap| MeshAxis {
            points,
            basis: Basis::BSpline,
            wrap,
        };
        let e = PatchMeshLayout::new(axis(4, false), axis(5, false), 19).unwrap_err();
        assert_eq!(e.field, MeshField::Points);
        assert_eq!(
            PatchMeshLayout::new(axis(3, false), axis(5, false), 15)
                .unwrap_err()
                .field,
            MeshField::Nu
        );
        let layout = PatchMeshLayout::new(axis(4, true), axis(4, false), 16).unwrap();
        assert_eq!(layout.patches, [4, 1]);
        let points: Vec<Vec3> = (0..16).map(|k| Vec3::splat(k as f32)).collect();
        // The last patch along a wrapped u takes columns 3, 0, 1, 2.
        let (net, uv) = layout.patch(&points, 3, 0);
        assert_eq!(net[0].x, 3.0);
        assert_eq!(net[1].x, 0.0);
        assert_eq!(uv, [0.75, 1.0, 0.0, 1.0]);
    }
}
