//! The scene's primitives as triangles for shadow rays: every top-level primitive diced at a
//! coarse rate (the same `dice` as the camera view, so triangles follow the rendered surface)
//! and displaced like the camera's grids (by the caller's displacement function).
//!
//! Shadows need the surface's shape, not the camera's shading rate, so the rate comes from how
//! far the triangles may stray from the surface (a distance in camera-space units, the
//! tolerance in pixels at the primitive's nearest point): a Bezier curve of degree d and its
//! n-segment polyline differ by at most d(d−1)/8 · max‖Δ²P‖ / n², and a bilinear patch differs
//! from its two triangles only by how far it is from planar (a planar polygon, a triangle
//! above all, is its own one or two triangles, whatever its size on screen). A displaced
//! primitive is diced finer, to about [`DISPLACED_EDGE_PX`] pixels a segment, since the
//! displacement's detail is not in the control net (its bound says only how far it may move
//! the surface). Every primitive of an object is diced at the object's largest rate, so
//! neighbouring patches put the same vertices on their shared edges and the triangles have no
//! cracks for rays to leak through.
//!
//! A triangle's tag is its object's index, or, for an object whose opacity varies over its
//! surface, [`VARYING`] plus an index into a table of those triangles' objects and corner
//! texture coordinates (so scenes without such objects store nothing more).

use glam::{Vec2, Vec3};

use super::Surfaces;
use crate::camera::{Camera, Projection};
use crate::primitives::Primitive;

/// Largest distance, in pixels at the surface's depth, the triangles may stray from the
/// surface. Half a pixel keeps hard shadow edges within a pixel of where the geometry puts them.
pub const TOLERANCE_PX: f32 = 0.5;
/// Most segments along each side of one primitive.
pub const MAX_RATE: usize = 16;
/// Longest segment, in pixels, of a displaced primitive's shadow triangles: the displacement
/// can only be followed by sampling it, and a few pixels keep its shadows' shapes.
pub const DISPLACED_EDGE_PX: f32 = 4.0;
/// Most triangles for the whole scene; rates are lowered to fit.
pub const MAX_TRIANGLES: usize = 1 << 22;
/// The tag bit of a triangle whose opacity varies (the rest of the tag indexes [`Tessellation::varying`]).
pub const VARYING: u32 = 1 << 31;

/// What an object's shadow opacity varies with (see `SurfaceShader::shadow_opacity`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Varies {
    /// Over the texture coordinates (texture alpha, an alpha test).
    pub st: bool,
    /// With the vertex colours' alpha (on primitives whose colours have alpha below 1).
    pub alpha: bool,
}

/// A triangle whose opacity varies, with what its shader is asked at a hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VaryingTriangle {
    /// Its object.
    pub object: u32,
    /// Its corners' st.
    pub st: [Vec2; 3],
    /// Its corners' vertex alpha (1 without vertex colours).
    pub alpha: [f32; 3],
}

/// The scene's triangles as the BVH takes them.
pub struct Tessellation {
    /// Triangle corners.
    pub triangles: Vec<[Vec3; 3]>,
    /// Per triangle, its object's index, or [`VARYING`] plus its entry in `varying`.
    pub tags: Vec<u32>,
    /// Per triangle whose opacity varies.
    pub varying: Vec<VaryingTriangle>,
    /// The largest distance from the surface found among them, in pixels at its depth.
    pub error_px: f32,
}

/// Metres one pixel spans at `distance` from the eye.
pub fn footprint(camera: &Camera, distance: f32) -> f32 {
    match camera.projection {
        Projection::Perspective { focal_px } => distance.max(camera.near) / focal_px,
        Projection::Orthographic { px_per_unit } => 1.0 / px_per_unit,
    }
}

/// Triangles of the scene, tagged (see [`Tessellation`]); `varies` says per object what its
/// opacity varies with. Public for `examples/bench_bvh.rs`, which starts its rays on them.
pub fn triangles(scene: &Surfaces, varies: &[Varies]) -> Tessellation {
    let objects = scene.transmission.len();
    let mut rate = vec![1usize; objects];
    let mut patches = vec![0usize; objects];
    for p in scene.primitives {
        let o = p.attributes().object as usize;
        rate[o] = rate[o].max(needed_rate(p, scene, TOLERANCE_PX));
        patches[o] += 1;
    }
    let total: usize = (0..objects)
        .map(|o| 2 * rate[o] * rate[o] * patches[o])
        .sum();
    if total > MAX_TRIANGLES {
        let shrink = (MAX_TRIANGLES as f32 / total as f32).sqrt();
        for r in &mut rate {
            *r = ((*r as f32 * shrink) as usize).max(1);
        }
    }
    let mut tris = Vec::new();
    let mut tags = Vec::new();
    let mut table = Vec::new();
    let mut error_px = 0.0f32;
    for p in scene.primitives {
        let attributes = p.attributes();
        let o = attributes.object;
        let n = rate[o as usize];
        let v = varies[o as usize];
        // Only primitives whose colours have alpha below 1 carry it (no work where none has).
        let alpha = v.alpha
            && attributes
                .color
                .is_some_and(|c| c.iter().any(|c| c.w < 1.0));
        error_px = error_px.max(chord_error(p, n) / footprint(scene.camera, nearest(p)));
        let mut grid = p.dice(n, n);
        (scene.displace)(&mut grid);
        let w = n + 1;
        let st = |k: usize| Vec2::new(grid.s[k], grid.t[k]);
        let corner_alpha = |k: usize| if alpha { grid.color[k].w } else { 1.0 };
        let varying = (v.st || alpha) && grid.s.len() == grid.p.len();
        for j in 0..n {
            for i in 0..n {
                let k = |a: usize, b: usize| (j + b) * w + i + a;
                for c in [[k(0, 0), k(1, 0), k(0, 1)], [k(1, 0), k(1, 1), k(0, 1)]] {
                    let t = c.map(|k| grid.p[k]);
                    if (t[1] - t[0]).cross(t[2] - t[0]).length_squared() > 0.0 {
                        tris.push(t);
                        if varying {
                            tags.push(VARYING | table.len() as u32);
                            table.push(VaryingTriangle {
                                object: o,
                                st: c.map(st),
                                alpha: c.map(corner_alpha),
                            });
                        } else {
                            tags.push(o);
                        }
                    }
                }
            }
        }
    }
    Tessellation {
        triangles: tris,
        tags,
        varying: table,
        error_px,
    }
}

/// Distance from the eye to the nearest control point (the primitive's own scale of detail).
fn nearest(p: &Primitive) -> f32 {
    p.hull()
        .iter()
        .map(|q| q.length())
        .fold(f32::INFINITY, f32::min)
}

/// Segments per side that keep `p` within `tolerance_px` pixels of its triangles.
fn needed_rate(p: &Primitive, scene: &Surfaces, tolerance_px: f32) -> usize {
    let tol = tolerance_px * footprint(scene.camera, nearest(p));
    let displaced = if p.attributes().displacement_bound > 0.0 {
        let (lu, lv) = p.net_lengths(scene.camera);
        (lu.max(lv) / DISPLACED_EDGE_PX).ceil()
    } else {
        1.0
    };
    let e1 = chord_error(p, 1);
    // The error falls as 1/n².
    let curved = if e1 > tol {
        (e1 / tol).sqrt().ceil()
    } else {
        1.0
    };
    // NaN (a degenerate projection) takes the most.
    let n = curved.max(displaced);
    if n.is_nan() {
        MAX_RATE
    } else {
        (n as usize).clamp(1, MAX_RATE)
    }
}

/// Bound on the distance between `p` and its `n` × `n` triangulation (first motion key).
fn chord_error(p: &Primitive, n: usize) -> f32 {
    let n2 = (n * n) as f32;
    match p {
        Primitive::Bicubic(b) => {
            let k = &b.keys[0];
            let at = |i: usize, j: usize| k[j * 4 + i];
            let mut mu = 0.0f32;
            let mut mv = 0.0f32;
            for a in 0..4 {
                for s in 0..2 {
                    mu = mu.max((at(s + 2, a) - 2.0 * at(s + 1, a) + at(s, a)).length());
                    mv = mv.max((at(a, s + 2) - 2.0 * at(a, s + 1) + at(a, s)).length());
                }
            }
            let twist = (at(0, 0) - at(3, 0) - at(0, 3) + at(3, 3)).length();
            (0.75 * (mu + mv) + 0.25 * twist) / n2
        }
        Primitive::Bilinear(b) => non_planarity(&b.keys[0]) / n2,
    }
}

/// Bound on the distance between the bilinear patch with corners `k` and its two triangles
/// (split along the diagonal k₁–k₂): the patch is k₀₀ + u·Δu + v·Δv + uv·T with the twist
/// T = k₀ − k₁ − k₂ + k₃, so it leaves each triangle's plane by at most ¼ of T's component
/// along that plane's normal. A planar patch (a triangle, a flat quad) is its triangles: 0.
fn non_planarity(k: &[Vec3; 4]) -> f32 {
    let twist = k[0] - k[1] - k[2] + k[3];
    let normal = |a: Vec3, b: Vec3, c: Vec3| (b - a).cross(c - a).normalize_or_zero();
    let n0 = normal(k[0], k[1], k[2]);
    let n1 = normal(k[1], k[3], k[2]);
    if n0 == Vec3::ZERO && n1 == Vec3::ZERO {
        // Both triangles degenerate: a line or a point, nothing to bound against.
        return 0.25 * twist.length();
    }
    0.25 * twist.dot(n0).abs().max(twist.dot(n1).abs())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::{Attributes, BilinearPatch, DiceRate};

    fn bilinear(c: [Vec3; 4]) -> Primitive {
        let cam = Camera::test_perspective(64, 64, 60.0);
        let attr = Attributes::new(0, [0.0, 1.0, 0.0, 1.0], [Vec2::ZERO; 4], false);
        Primitive::Bilinear(BilinearPatch::new(
            vec![c],
            None,
            attr,
            &cam,
            DiceRate::new(1.0),
        ))
    }

    #[test]
    fn planar_polygons_are_their_own_triangles() {
        let (a, b, c) = (
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::new(3.0, 0.5, 6.0),
            Vec3::new(0.5, 2.0, 7.0),
        );
        // A triangle (collapsed at its last corner) and a skewed planar quad: no error at all.
        assert_eq!(chord_error(&bilinear([a, b, c, c]), 1), 0.0);
        let d = b + (c - a) * 1.5;
        assert!(chord_error(&bilinear([a, b, c, d]), 1) < 1e-6);
        // The hyperbolic paraboloid z = 5 + x·y over [-1, 1]²: the patch's middle is 1 from
        // the triangles' planes there, and the bound says at least that.
        let twisted = [
            Vec3::new(-1.0, -1.0, 6.0),
            Vec3::new(1.0, -1.0, 4.0),
            Vec3::new(-1.0, 1.0, 4.0),
            Vec3::new(1.0, 1.0, 6.0),
        ];
        let e = chord_error(&bilinear(twisted), 1);
        let middle = Vec3::new(0.0, 0.0, 5.0);
        let plane_n = (twisted[1] - twisted[0])
            .cross(twisted[2] - twisted[0])
            .normalize();
        let off = (middle - twisted[0]).dot(plane_n).abs();
        assert!(e >= off - 1e-5 && e < 2.0 * off, "{e} vs {off}");
        // Halving the segments' length quarters the bound.
        assert!((chord_error(&bilinear(twisted), 2) - e / 4.0).abs() < 1e-6);
    }
}
