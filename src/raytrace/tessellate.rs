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
//! the surface).
//!
//! Each primitive takes its own rate inside, and each of its edges a rate worked out from that
//! edge's control points alone, so the patch across the edge finds the same count and puts the
//! same vertices on it: the triangles have no cracks for rays to leak through, and a
//! subdivision surface's flat patches are not diced as finely as its most curved one
//! (`stitch` joins the edges to the inside). A displaced object's primitives all take the
//! object's largest rate, inside and on every edge, since its edges' shapes are not in their
//! control points. The triangles are written as meshes whose triangles share each grid's
//! vertices, opaque ones and see-through ones apart (the shadow scene's two geometries), by as
//! many threads as the render has.
//!
//! A triangle's tag is its object's index, or, for an object whose opacity varies over its
//! surface, [`VARYING`] plus an index into a table of those triangles' objects and corner
//! texture coordinates (so scenes without such objects store nothing more).

use glam::{Vec2, Vec3};

use super::shadow_scene::Mesh;
use super::stitch::{self, EdgeRates};
use super::{Surfaces, OPAQUE};
use crate::camera::{Camera, Projection};
use crate::grid::Grid;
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

/// The scene's triangles as the shadow scene takes them: a mesh of the opaque ones (whose first
/// hit blocks a ray) and one of those that let light through, each grid's triangles sharing
/// its vertices.
pub struct Tessellation {
    /// Triangles of objects whose opacity is 1 everywhere.
    pub opaque: Mesh,
    /// Triangles that let light through (opacity below 1, or varying over the surface).
    pub see_through: Mesh,
    /// Per see-through triangle, its object's index, or [`VARYING`] plus its entry in
    /// `varying`.
    pub see_through_tags: Vec<u32>,
    /// Per triangle whose opacity varies.
    pub varying: Vec<VaryingTriangle>,
    /// The largest distance from the surface found among them, in pixels at its depth.
    pub error_px: f32,
}

impl Tessellation {
    /// No triangles.
    fn empty() -> Tessellation {
        Tessellation {
            opaque: Mesh::default(),
            see_through: Mesh::default(),
            see_through_tags: Vec::new(),
            varying: Vec::new(),
            error_px: 0.0,
        }
    }

    /// Adds `other`'s triangles after this one's.
    fn append(&mut self, other: Tessellation) {
        let varying = self.varying.len() as u32;
        self.see_through_tags
            .extend(other.see_through_tags.iter().map(|&tag| {
                if tag & VARYING != 0 {
                    tag + varying
                } else {
                    tag
                }
            }));
        self.varying.extend(other.varying);
        self.opaque.append(other.opaque);
        self.see_through.append(other.see_through);
        self.error_px = self.error_px.max(other.error_px);
    }

    /// Every triangle's corners, the opaque ones first.
    pub fn triangles(&self) -> impl Iterator<Item = [Vec3; 3]> + '_ {
        self.opaque.triangles().chain(self.see_through.triangles())
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.opaque.indices.len() + self.see_through.indices.len()
    }

    /// Whether there are no triangles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Metres one pixel spans at `distance` from the eye.
pub fn footprint(camera: &Camera, distance: f32) -> f32 {
    match camera.projection {
        Projection::Perspective { focal_px } => distance.max(camera.near) / focal_px,
        Projection::Orthographic { px_per_unit } => 1.0 / px_per_unit,
    }
}

/// Triangles of the scene, tagged (see [`Tessellation`]), made on `threads` threads (each a
/// run of the primitives; the runs are joined in order, so the result does not depend on the
/// count); `varies` says per object what its opacity varies with. Public for
/// `examples/bench_bvh.rs`, which starts its rays on them.
pub fn triangles(scene: &Surfaces, varies: &[Varies], threads: usize) -> Tessellation {
    let rates = rates(scene);
    let run = scene.primitives.len().div_ceil(threads.max(1)).max(1);
    let parts: Vec<Tessellation> = std::thread::scope(|s| {
        let runs: Vec<_> = scene
            .primitives
            .chunks(run)
            .zip(rates.chunks(run))
            .map(|(primitives, rates)| {
                s.spawn(move || tessellate(scene, varies, primitives, rates))
            })
            .collect();
        runs.into_iter()
            .map(|r| r.join().expect("a tessellation thread panicked"))
            .collect()
    });
    let mut parts = parts.into_iter();
    let mut out = parts.next().unwrap_or_else(Tessellation::empty);
    for part in parts {
        out.append(part);
    }
    out
}

/// The triangles of `primitives` (of `scene`), diced at `rates` (one per primitive).
fn tessellate(
    scene: &Surfaces,
    varies: &[Varies],
    primitives: &[Primitive],
    rates: &[(usize, EdgeRates)],
) -> Tessellation {
    let mut out = Tessellation::empty();
    for (p, &(asked, edges)) in primitives.iter().zip(rates) {
        let attributes = p.attributes();
        let o = attributes.object;
        let v = varies[o as usize];
        // Only primitives whose colours have alpha below 1 carry it (no work where none has).
        let alpha = v.alpha
            && attributes
                .color
                .is_some_and(|c| c.iter().any(|c| c.w < 1.0));
        out.error_px = out
            .error_px
            .max(chord_error(p, asked) / footprint(scene.camera, nearest(p)));
        let n = stitch::inner_rate(asked, edges);
        let mut grids = vec![(p.dice(n, n), None)];
        if edges != [n; 4] {
            // Each edge's vertices from a grid one segment across at the edge's own count;
            // (grid, which vertices of it, in the edge's order).
            for (side, &e) in edges.iter().enumerate() {
                let (grid, pick): (_, fn(usize, usize) -> usize) = match side {
                    0 => (p.dice(e, 1), |_, t| t),
                    1 => (p.dice(1, e), |_, t| 2 * t + 1),
                    2 => (p.dice(e, 1), |e, t| e + 1 + t),
                    _ => (p.dice(1, e), |_, t| 2 * t),
                };
                grids.push((grid, Some((e, pick))));
            }
        }
        for (grid, _) in &mut grids {
            (scene.displace)(grid);
        }
        // Every vertex in stitch's order: (its grid, its index there).
        let corners: Vec<(&Grid, usize)> = grids
            .iter()
            .flat_map(|(grid, pick)| {
                let count = pick.map_or(grid.p.len(), |(e, _)| e + 1);
                (0..count).map(move |t| (grid, pick.map_or(t, |(e, pick)| pick(e, t))))
            })
            .collect();
        let varying = (v.st || alpha) && grids.iter().all(|(g, _)| g.s.len() == g.p.len());
        let clear = varying || scene.transmission[o as usize].max_element() > OPAQUE;
        let mesh = if clear {
            &mut out.see_through
        } else {
            &mut out.opaque
        };
        // Each vertex a triangle uses, in the mesh once (a polygon's triangle leaves its
        // collapsed corner out).
        let mut index = vec![u32::MAX; corners.len()];
        for c in stitch::triangles(n, edges) {
            let t = c.map(|i| corners[i as usize]);
            let [a, b, d] = t.map(|(g, k)| g.p[k]);
            if (b - a).cross(d - a).length_squared() == 0.0 {
                continue;
            }
            let c = c.map(|i| {
                let i = i as usize;
                if index[i] == u32::MAX {
                    index[i] = mesh.vertices.len() as u32;
                    mesh.vertices.push(corners[i].0.p[corners[i].1].to_array());
                }
                index[i]
            });
            mesh.indices.push(c);
            if !clear {
                continue;
            }
            if varying {
                out.see_through_tags
                    .push(VARYING | out.varying.len() as u32);
                out.varying.push(VaryingTriangle {
                    object: o,
                    st: t.map(|(g, k)| Vec2::new(g.s[k], g.t[k])),
                    alpha: t.map(|(g, k)| if alpha { g.color[k].w } else { 1.0 }),
                });
            } else {
                out.see_through_tags.push(o);
            }
        }
    }
    out
}

/// Per primitive, its segments per side inside and along each edge ([`stitch`]'s bottom,
/// right, top, left). A displaced primitive takes its object's largest rate inside and on every
/// edge (the displacement's detail is not in the edges' control points, so two neighbours
/// could not agree on an edge from them); the others their own, each edge's from the edge
/// alone. Rates are lowered alike everywhere when the scene would pass [`MAX_TRIANGLES`].
fn rates(scene: &Surfaces) -> Vec<(usize, EdgeRates)> {
    let displaced = |p: &Primitive| p.attributes().displacement_bound > 0.0;
    let mut object_rate = vec![1usize; scene.transmission.len()];
    for p in scene.primitives.iter().filter(|p| displaced(p)) {
        let o = p.attributes().object as usize;
        object_rate[o] = object_rate[o].max(needed_rate(p, scene, TOLERANCE_PX));
    }
    let mut rates: Vec<(usize, EdgeRates)> = scene
        .primitives
        .iter()
        .map(|p| {
            if displaced(p) {
                let n = object_rate[p.attributes().object as usize];
                (n, [n; 4])
            } else {
                (
                    needed_rate(p, scene, TOLERANCE_PX),
                    edge_rates(p, scene, TOLERANCE_PX),
                )
            }
        })
        .collect();
    let total: usize = rates.iter().map(|(n, _)| 2 * n * n).sum();
    if total > MAX_TRIANGLES {
        let shrink = (MAX_TRIANGLES as f32 / total as f32).sqrt();
        let lower = |r: &mut usize| *r = ((*r as f32 * shrink) as usize).max(1);
        for (n, edges) in &mut rates {
            lower(n);
            edges.iter_mut().for_each(lower);
        }
    }
    rates
}

/// Segments along each of `p`'s edges (bottom, right, top, left) that keep the edge within
/// `tolerance_px` pixels of its polyline, from the edge's own four control points (taken in one
/// order whichever way the patch runs, as the camera's edge curves are), so the patch across it
/// finds the same count: a bilinear patch's edges are straight, one segment.
fn edge_rates(p: &Primitive, scene: &Surfaces, tolerance_px: f32) -> EdgeRates {
    let Primitive::Bicubic(b) = p else {
        return [1; 4];
    };
    let k = &b.keys[0];
    let at = |i: usize, j: usize| k[j * 4 + i];
    let edge = |mut c: [Vec3; 4]| {
        // In one order whichever way the patch runs along it, so both sides round alike.
        if c.iter()
            .rev()
            .map(|p| p.to_array())
            .lt(c.iter().map(|p| p.to_array()))
        {
            c.reverse();
        }
        let near = c.iter().map(|q| q.length()).fold(f32::INFINITY, f32::min);
        let tol = tolerance_px * footprint(scene.camera, near);
        let bend = (c[0] - 2.0 * c[1] + c[2])
            .length()
            .max((c[1] - 2.0 * c[2] + c[3]).length());
        segments(curve_segments(0.75 * bend, tol))
    };
    [
        edge(std::array::from_fn(|i| at(i, 0))),
        edge(std::array::from_fn(|j| at(3, j))),
        edge(std::array::from_fn(|i| at(i, 3))),
        edge(std::array::from_fn(|j| at(0, j))),
    ]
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
    segments(curve_segments(chord_error(p, 1), tol).max(displaced))
}

/// Segments (a whole number, unclamped) that bring a one-segment error `e1` within `tol`: the
/// error falls as 1/n². A NaN error (NaN control points) gives one segment: its triangles
/// cover nothing either way.
fn curve_segments(e1: f32, tol: f32) -> f32 {
    if e1 > tol {
        (e1 / tol).sqrt().ceil()
    } else {
        1.0
    }
}

/// `n` segments as a count from 1 to [`MAX_RATE`]; NaN (a degenerate projection) takes the most.
fn segments(n: f32) -> usize {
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
    use crate::primitives::{Attributes, BicubicPatch, BilinearPatch, DiceRate};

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

    /// A bicubic patch over x in [x0, x0 + 1], y in [-0.5, 0.5] at depth 5, its control point
    /// (i, j) pushed towards the eye by `bulge(i, j)`.
    fn bicubic(cam: &Camera, x0: f32, bulge: impl Fn(usize, usize) -> f32) -> Primitive {
        let net = std::array::from_fn(|k| {
            let (i, j) = (k % 4, k / 4);
            Vec3::new(x0 + i as f32 / 3.0, j as f32 / 3.0 - 0.5, 5.0 - bulge(i, j))
        });
        let attr = Attributes::new(0, [0.0, 1.0, 0.0, 1.0], [Vec2::ZERO; 4], false);
        Primitive::Bicubic(BicubicPatch::new(vec![net], attr, cam, DiceRate::new(1.0)))
    }

    #[test]
    fn neighbours_curved_unlike_share_their_edge_vertices() {
        let cam = Camera::test_perspective(64, 64, 60.0);
        let middle = |j: usize| if j == 1 || j == 2 { 0.3 } else { 0.0 };
        // They share the curve x = 0 (the left one's u = 1, the right one's u = 0), bent
        // towards the eye; the right one bulges more inside.
        let left = bicubic(&cam, -1.0, |i, j| if i == 3 { middle(j) } else { 0.0 });
        let right = bicubic(&cam, 0.0, |i, j| {
            if i == 0 {
                middle(j)
            } else if i < 3 {
                3.0 * middle(j)
            } else {
                0.0
            }
        });
        let primitives = [left, right];
        let no_displacement = |_: &mut Grid| {};
        let surfaces = Surfaces {
            primitives: &primitives,
            transmission: vec![Vec3::ZERO],
            shaders: Vec::new(),
            camera: &cam,
            displace: &no_displacement,
        };
        let rates = rates(&surfaces);
        let varies = [Varies::default()];
        let each: Vec<Tessellation> = (0..2)
            .map(|k| tessellate(&surfaces, &varies, &primitives[k..=k], &rates[k..=k]))
            .collect();
        // The shared edge has more than one segment, the same count on both sides, and the
        // right patch is diced finer inside than the left.
        assert!(
            rates[0].1[1] > 1 && rates[0].1[1] == rates[1].1[3],
            "{rates:?}"
        );
        assert!(rates[1].0 > rates[0].0, "{rates:?}");
        assert!(each[1].len() > each[0].len());
        let on_edge = |t: &Tessellation| {
            let mut v: Vec<[u32; 3]> = t
                .opaque
                .vertices
                .iter()
                .filter(|p| p[0] == 0.0)
                .map(|p| p.map(f32::to_bits))
                .collect();
            // The corners are in two edges' vertices each.
            v.sort_unstable();
            v.dedup();
            v
        };
        assert_eq!(on_edge(&each[0]).len(), rates[0].1[1] + 1);
        assert_eq!(on_edge(&each[0]), on_edge(&each[1]));
        // Both threads' runs joined: every triangle of both, indices into the joined vertices.
        let both = triangles(&surfaces, &varies, 2);
        assert_eq!(both.len(), each[0].len() + each[1].len());
        let joined: Vec<[Vec3; 3]> = both.triangles().collect();
        let apart: Vec<[Vec3; 3]> = each.iter().flat_map(|t| t.triangles()).collect();
        assert_eq!(joined, apart);
    }
}
