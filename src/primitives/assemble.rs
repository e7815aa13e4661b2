//! Assembling a grid from a surface's values at the grid's parameters: what every primitive's
//! `dice` shares (boundary vertices placed on the shared edges, parameters, texture
//! coordinates, vertex colours, normals).
//!
//! A grid's interior vertices are at uniform parameters; its side vertices are where the side's
//! shared edge puts them ([`super::edge::anchor_vertices`]): at the side's anchors and spaced
//! between them, their parameters moved alike, so a vertex two neighbours share has the same
//! parameters (and texture coordinates) in both.

use glam::{Vec2, Vec3};

use super::edge::{anchor_vertices, Anchor, EdgeRef};
use super::Attributes;
use crate::grid::{side_index, Grid};

/// What a surface type provides for dicing: its values at the grid's parameters.
pub struct DicedSurface<F: Fn(f32, f32) -> (Vec3, Vec3)> {
    /// Positions for motion key 0, row by row, at uniform parameters.
    pub p: Vec<Vec3>,
    /// Positions for the later motion keys.
    pub motion_p: Vec<Vec<Vec3>>,
    /// Derivatives along the local u and v parameters (0..1 over the primitive), key 0, at
    /// uniform parameters.
    pub dpdu: Vec<Vec3>,
    /// See `dpdu`.
    pub dpdv: Vec<Vec3>,
    /// Derivatives at any local (u, v): at side vertices moved along their side, and to find a
    /// normal where the grid's are degenerate.
    pub derivatives_at: F,
    /// Shading normals at the corners (0,0), (1,0), (0,1), (1,1), interpolated bilinearly (a
    /// polygon's own normals), if the surface has them.
    pub corner_normals: Option<[Vec3; 4]>,
}

/// One side of a grid as its shared edge lays it out.
struct SideLayout<'e> {
    edge: &'e EdgeRef,
    anchors: Vec<Anchor>,
    /// The side vertex of each anchor.
    at: Vec<usize>,
}

impl<'e> SideLayout<'e> {
    fn new(edge: &'e EdgeRef, n: usize) -> Self {
        let mut anchors = edge.anchors();
        if anchors.len() - 1 > n {
            // Coarser than the shared polyline (a shadow tessellation, not a grid the dice
            // decision sized): vertices on the polyline at uniform parameters.
            anchors = (0..=n)
                .map(|i| Anchor {
                    param: i as f32 / n as f32,
                    vertex: None,
                })
                .collect();
        }
        let at = anchor_vertices(&anchors, n);
        SideLayout { edge, anchors, at }
    }

    /// The side parameter of each of its `n + 1` vertices: the anchors', and evenly spaced
    /// between them.
    fn params(&self) -> Vec<f32> {
        let n = *self.at.last().expect("two anchors at least");
        let mut p = vec![0.0; n + 1];
        for (k, w) in self.at.windows(2).enumerate() {
            let (p0, p1) = (self.anchors[k].param, self.anchors[k + 1].param);
            let span = (w[1] - w[0]) as f32;
            for (i, x) in p[w[0]..=w[1]].iter_mut().enumerate() {
                *x = p0 + (p1 - p0) * (i as f32 / span);
            }
        }
        p
    }

    /// The side vertices that are vertices of the shared polyline.
    fn polyline_vertices(&self) -> Vec<usize> {
        self.anchors
            .iter()
            .zip(&self.at)
            .filter_map(|(a, &i)| a.vertex.map(|_| i))
            .collect()
    }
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
    let sides: [SideLayout; 4] =
        std::array::from_fn(|s| SideLayout::new(&edges[s], if s % 2 == 0 { nu } else { nv }));
    snap_boundary(&mut surface.p, nu, nv, &sides, 0);
    for (k, p) in surface.motion_p.iter_mut().enumerate() {
        snap_boundary(p, nu, nv, &sides, k + 1);
    }
    let w = nu + 1;
    let count = w * (nv + 1);
    // Local parameters of every vertex: uniform inside, the sides' own along the sides.
    let mut local: Vec<Vec2> = (0..count)
        .map(|k| Vec2::new((k % w) as f32 / nu as f32, (k / w) as f32 / nv as f32))
        .collect();
    for (s, side) in sides.iter().enumerate() {
        for (i, p) in side.params().into_iter().enumerate() {
            let at = side_index(nu, nv, s, i);
            let uniform = local[at];
            local[at] = if s % 2 == 0 {
                Vec2::new(p, uniform.y)
            } else {
                Vec2::new(uniform.x, p)
            };
            if local[at] != uniform {
                (surface.dpdu[at], surface.dpdv[at]) =
                    (surface.derivatives_at)(local[at].x, local[at].y);
            }
        }
    }
    let [u0, u1, v0, v1] = attr.uv;
    let (su, sv) = (1.0 / (u1 - u0), 1.0 / (v1 - v0));
    let mut g = Grid {
        nu,
        nv,
        object: attr.object,
        du: (u1 - u0) / nu as f32,
        dv: (v1 - v0) / nv as f32,
        polylines: sides.each_ref().map(SideLayout::polyline_vertices),
        u: Vec::with_capacity(count),
        v: Vec::with_capacity(count),
        s: Vec::with_capacity(count),
        t: Vec::with_capacity(count),
        n: Vec::with_capacity(count),
        ..Grid::default()
    };
    let st = attr.st.map(|x| x.extend(0.0));
    let mut ng = Vec::with_capacity(count);
    for (idx, &Vec2 { x: lu, y: lv }) in local.iter().enumerate() {
        g.u.push(u0 + (u1 - u0) * lu);
        g.v.push(v0 + (v1 - v0) * lv);
        let st = bilerp(st, lu, lv);
        g.s.push(st.x);
        g.t.push(st.y);
        if let Some(c) = attr.st1 {
            let c = c.map(|x| x.extend(0.0));
            g.st1.push(bilerp(c, lu, lv).truncate());
        }
        if let Some(c) = attr.color {
            g.color.push(bilerp(c, lu, lv));
        }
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
        let n = if attr.flip_normals { -n } else { n };
        ng.push(n);
        let shading = surface
            .corner_normals
            .map(|c| bilerp(c, lu, lv).normalize_or_zero())
            .filter(|s| *s != Vec3::ZERO);
        g.n.push(shading.unwrap_or(n));
    }
    g.ng = ng;
    g.dpdu = surface.dpdu.iter().map(|d| *d * su).collect();
    g.dpdv = surface.dpdv.iter().map(|d| *d * sv).collect();
    g.p = surface.p;
    g.motion_p = surface.motion_p;
    g
}

/// The bilinear interpolation at local (`lu`, `lv`) of values at the corners (0,0), (1,0),
/// (0,1), (1,1), as glam's `lerp` computes each step.
fn bilerp<T>(c: [T; 4], lu: f32, lv: f32) -> T
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f32, Output = T>,
{
    let lerp = |a: T, b: T, s: f32| a * (1.0 - s) + b * s;
    lerp(lerp(c[0], c[2], lv), lerp(c[1], c[3], lv), lu)
}

fn scale2(a: Vec3, b: Vec3) -> f32 {
    a.length_squared() * b.length_squared()
}

/// Moves the boundary vertices of one motion key onto the shared edge polylines: each side's
/// anchors onto their points, the vertices between two anchors evenly along the straight piece
/// of polyline joining them. A corner takes its position from the side on which it lies inside
/// the shared curve (a T-junction), so it sits on the polyline the neighbour across that side
/// draws.
fn snap_boundary(p: &mut [Vec3], nu: usize, nv: usize, sides: &[SideLayout; 4], key: usize) {
    let corner = |along_u: &SideLayout, pu: f32, along_v: &SideLayout, pv: f32| {
        if along_u.edge.is_curve_end(pu) {
            along_v.edge.point(key, pv)
        } else {
            along_u.edge.point(key, pu)
        }
    };
    // Corners (0,0), (1,0), (0,1), (1,1).
    let corners = [
        corner(&sides[0], 0.0, &sides[3], 0.0),
        corner(&sides[0], 1.0, &sides[1], 0.0),
        corner(&sides[2], 0.0, &sides[3], 1.0),
        corner(&sides[2], 1.0, &sides[1], 1.0),
    ];
    // Each side's (start, end) corner, in the side's direction.
    let ends = [(0, 1), (1, 3), (2, 3), (0, 2)];
    for (s, side) in sides.iter().enumerate() {
        let last = side.anchors.len() - 1;
        let point = |k: usize| match k {
            0 => corners[ends[s].0],
            k if k == last => corners[ends[s].1],
            k => side.edge.anchor_point(key, &side.anchors[k]),
        };
        let mut a = point(0);
        for k in 0..last {
            let b = point(k + 1);
            let (i0, i1) = (side.at[k], side.at[k + 1]);
            p[side_index(nu, nv, s, i0)] = a;
            for i in i0 + 1..i1 {
                let f = (i - i0) as f32 / (i1 - i0) as f32;
                p[side_index(nu, nv, s, i)] = a.lerp(b, f);
            }
            a = b;
        }
        p[side_index(nu, nv, s, side.at[last])] = a;
    }
}
