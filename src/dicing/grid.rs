//! The grid: a primitive diced into `nu` × `nv` micropolygons, held as structure-of-arrays.
//!
//! Vertex (i, j) — i along u in `0..=nu`, j along v in `0..=nv` — is at index `j·(nu+1) + i` of
//! every array. Shading and displacement are data-parallel loops over these arrays.

use glam::{Vec2, Vec3};

use crate::primitives::edge::EdgeRef;
use crate::primitives::Attributes;

/// A diced grid with everything shading needs, per vertex.
#[derive(Debug, Clone, Default)]
pub struct Grid {
    /// Micropolygons along u.
    pub nu: usize,
    /// Micropolygons along v.
    pub nv: usize,
    /// Scene object the grid belongs to.
    pub object: u32,
    /// Camera-space position at shutter open (where shading happens).
    pub p: Vec<Vec3>,
    /// Positions at the later motion keys (empty when the grid does not move).
    pub motion_p: Vec<Vec<Vec3>>,
    /// Shading normal (unit length; user normals when the primitive has them).
    pub n: Vec<Vec3>,
    /// Geometric normal (unit length), dPdu × dPdv.
    pub ng: Vec<Vec3>,
    /// Derivative of position along the surface's u parameter.
    pub dpdu: Vec<Vec3>,
    /// Derivative of position along the surface's v parameter.
    pub dpdv: Vec<Vec3>,
    /// Surface parameter u.
    pub u: Vec<f32>,
    /// Surface parameter v.
    pub v: Vec<f32>,
    /// Texture coordinate s.
    pub s: Vec<f32>,
    /// Texture coordinate t.
    pub t: Vec<f32>,
    /// The second texture coordinate set (glTF's `TEXCOORD_1`); empty when the primitive has
    /// none.
    pub st1: Vec<Vec2>,
    /// Vertex colours (linear RGB); empty when the primitive has none.
    pub color: Vec<Vec3>,
    /// Step in u between neighbouring vertices (RenderMan's `du`).
    pub du: f32,
    /// Step in v between neighbouring vertices (RenderMan's `dv`).
    pub dv: f32,
    /// For each side (v = 0, u = 1, v = 1, u = 0), which of its vertices are vertices of the
    /// shared edge polyline: `(first, stride)` (see [`EdgeRef::polyline_vertices`]).
    pub polylines: [Option<(usize, usize)>; 4],
}

/// What a surface type provides for dicing: its values at the grid's parameters.
pub struct DicedSurface<F: Fn(f32, f32) -> (Vec3, Vec3)> {
    /// Positions for motion key 0, row by row.
    pub p: Vec<Vec3>,
    /// Positions for the later motion keys.
    pub motion_p: Vec<Vec<Vec3>>,
    /// Derivatives along the local u and v parameters (0..1 over the primitive), key 0.
    pub dpdu: Vec<Vec3>,
    /// See `dpdu`.
    pub dpdv: Vec<Vec3>,
    /// Derivatives at any local (u, v), to find a normal where the grid's are degenerate.
    pub derivatives_at: F,
}

impl Grid {
    /// Number of vertices.
    pub fn len(&self) -> usize {
        (self.nu + 1) * (self.nv + 1)
    }

    /// Whether the grid has no vertices (never true of a diced grid).
    pub fn is_empty(&self) -> bool {
        self.p.is_empty()
    }

    /// Micropolygon count.
    pub fn micropolygons(&self) -> usize {
        self.nu * self.nv
    }

    /// Builds a grid from a surface's values: boundary vertices are moved onto the shared edges,
    /// parameters and texture coordinates are filled in, derivatives are rescaled to the
    /// surface's global parameters and normals are computed (with a fallback at degenerate
    /// points such as a patch edge collapsed to a pole).
    pub fn assemble<F: Fn(f32, f32) -> (Vec3, Vec3)>(
        nu: usize,
        nv: usize,
        attr: &Attributes,
        edges: &[EdgeRef; 4],
        mut surface: DicedSurface<F>,
    ) -> Grid {
        snap_boundary(&mut surface.p, nu, nv, edges, 0);
        for (k, p) in surface.motion_p.iter_mut().enumerate() {
            snap_boundary(p, nu, nv, edges, k + 1);
        }
        let [u0, u1, v0, v1] = attr.uv;
        let (su, sv) = (1.0 / (u1 - u0), 1.0 / (v1 - v0));
        let count = (nu + 1) * (nv + 1);
        let mut g = Grid {
            nu,
            nv,
            object: attr.object,
            du: (u1 - u0) / nu as f32,
            dv: (v1 - v0) / nv as f32,
            polylines: [nu, nv, nu, nv]
                .iter()
                .zip(edges)
                .map(|(&n, e)| e.polyline_vertices(n))
                .collect::<Vec<_>>()
                .try_into()
                .expect("four sides"),
            u: Vec::with_capacity(count),
            v: Vec::with_capacity(count),
            s: Vec::with_capacity(count),
            t: Vec::with_capacity(count),
            n: Vec::with_capacity(count),
            ..Grid::default()
        };
        let [st00, st10, st01, st11] = attr.st;
        let bilerp =
            |c: [Vec3; 4], lu: f32, lv: f32| c[0].lerp(c[2], lv).lerp(c[1].lerp(c[3], lv), lu);
        for j in 0..=nv {
            let lv = j as f32 / nv as f32;
            let st0 = st00.lerp(st01, lv);
            let st1 = st10.lerp(st11, lv);
            for i in 0..=nu {
                let lu = i as f32 / nu as f32;
                g.u.push(u0 + (u1 - u0) * lu);
                g.v.push(v0 + (v1 - v0) * lv);
                let st: Vec2 = st0.lerp(st1, lu);
                g.s.push(st.x);
                g.t.push(st.y);
                if let Some(c) = attr.st1 {
                    let c = c.map(|x| x.extend(0.0));
                    g.st1.push(bilerp(c, lu, lv).truncate());
                }
                if let Some(c) = attr.color {
                    g.color.push(bilerp(c, lu, lv));
                }
                let idx = j * (nu + 1) + i;
                let mut n = surface.dpdu[idx].cross(surface.dpdv[idx]);
                let threshold = 1e-24 * scale2(surface.dpdu[idx], surface.dpdv[idx]);
                let len2 = n.length_squared();
                if len2.is_nan() || len2 <= threshold {
                    // Degenerate: take the normal just inside the patch, towards its centre.
                    let nudge = |x: f32| x + (0.5 - x) * 1e-3;
                    let (a, b) = (surface.derivatives_at)(nudge(lu), nudge(lv));
                    n = a.cross(b);
                }
                let n = n.normalize_or_zero();
                g.n.push(if attr.flip_normals { -n } else { n });
            }
        }
        g.ng = g.n.clone();
        g.dpdu = surface.dpdu.iter().map(|d| *d * su).collect();
        g.dpdv = surface.dpdv.iter().map(|d| *d * sv).collect();
        g.p = surface.p;
        g.motion_p = surface.motion_p;
        g
    }

    /// Puts every boundary vertex that lies between two vertices of its side's shared polyline
    /// back on the straight line between them (at every motion key), after displacement has
    /// moved each vertex on its own. The polyline vertices themselves are displaced alike by the
    /// grids on both sides of the edge, so a grid diced more finely along an edge than its
    /// neighbour keeps meeting it: no crack opens at a T-junction.
    pub fn follow_boundary_polylines(&mut self) {
        let (nu, nv) = (self.nu, self.nv);
        let w = nu + 1;
        let index = |side: usize, i: usize| match side {
            0 => i,
            1 => i * w + nu,
            2 => nv * w + i,
            _ => i * w,
        };
        for (side, spacing) in self.polylines.into_iter().enumerate() {
            let Some((first, stride)) = spacing else {
                continue;
            };
            let n = if side % 2 == 0 { nu } else { nv };
            let mut k0 = first;
            while k0 + stride <= n {
                let k1 = k0 + stride;
                let (a, b) = (index(side, k0), index(side, k1));
                for i in k0 + 1..k1 {
                    let f = (i - k0) as f32 / stride as f32;
                    let at = index(side, i);
                    self.p[at] = self.p[a].lerp(self.p[b], f);
                    for key in &mut self.motion_p {
                        key[at] = key[a].lerp(key[b], f);
                    }
                }
                k0 = k1;
            }
        }
    }

    /// Recomputes the geometric normals from the positions by differences across the grid
    /// (after displacement has moved them), and makes them the shading normals too.
    pub fn recompute_normals_from_positions(&mut self) {
        let (nu, nv) = (self.nu, self.nv);
        let w = nu + 1;
        for j in 0..=nv {
            for i in 0..=nu {
                let (i0, i1) = (i.saturating_sub(1), (i + 1).min(nu));
                let (j0, j1) = (j.saturating_sub(1), (j + 1).min(nv));
                let du = self.p[j * w + i1] - self.p[j * w + i0];
                let dv = self.p[j1 * w + i] - self.p[j0 * w + i];
                let n = du.cross(dv).normalize_or_zero();
                // Keep the orientation the surface had.
                let idx = j * w + i;
                let n = if n.dot(self.ng[idx]) < 0.0 { -n } else { n };
                self.ng[idx] = n;
            }
        }
        self.n.clone_from(&self.ng);
    }
}

fn scale2(a: Vec3, b: Vec3) -> f32 {
    a.length_squared() * b.length_squared()
}

/// Moves the boundary vertices of one motion key onto the shared edge polylines. A corner takes
/// its position from the side on which it lies inside the shared curve (a T-junction), so it
/// sits on the polyline the neighbour across that side draws.
fn snap_boundary(p: &mut [Vec3], nu: usize, nv: usize, edges: &[EdgeRef; 4], key: usize) {
    let w = nu + 1;
    for i in 1..nu {
        let x = i as f32 / nu as f32;
        p[i] = edges[0].point(key, x);
        p[nv * w + i] = edges[2].point(key, x);
    }
    for j in 1..nv {
        let y = j as f32 / nv as f32;
        p[j * w] = edges[3].point(key, y);
        p[j * w + nu] = edges[1].point(key, y);
    }
    let corner = |along_u: &EdgeRef, pu: f32, along_v: &EdgeRef, pv: f32| {
        if along_u.is_curve_end(pu) {
            along_v.point(key, pv)
        } else {
            along_u.point(key, pu)
        }
    };
    p[0] = corner(&edges[0], 0.0, &edges[3], 0.0);
    p[nu] = corner(&edges[0], 1.0, &edges[1], 0.0);
    p[nv * w] = corner(&edges[2], 0.0, &edges[3], 1.0);
    p[nv * w + nu] = corner(&edges[2], 1.0, &edges[1], 1.0);
}
