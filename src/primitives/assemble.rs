//! Assembling a grid from a surface's values at the grid's parameters: what every primitive's
//! `dice` shares (boundary vertices snapped to the shared edges, parameters, texture
//! coordinates, vertex colours, normals).

use glam::{Vec2, Vec3};

use super::edge::EdgeRef;
use super::Attributes;
use crate::grid::Grid;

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
    let bilerp = |c: [Vec3; 4], lu: f32, lv: f32| c[0].lerp(c[2], lv).lerp(c[1].lerp(c[3], lv), lu);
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
