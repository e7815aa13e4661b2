//! The grid: a primitive diced into `nu` × `nv` micropolygons, held as structure-of-arrays.
//!
//! Vertex (i, j) — i along u in `0..=nu`, j along v in `0..=nv` — is at index `j·(nu+1) + i` of
//! every array. Primitives make grids ([`crate::primitives::Primitive::dice`]); displacement and
//! shading are data-parallel loops over their arrays; the hider receives them projected. A
//! ground type: it depends on no stage.

use glam::{Vec2, Vec3, Vec4};

/// A diced grid with everything shading needs, per vertex.
#[derive(Debug, Clone, Default)]
pub struct Grid {
    /// Micropolygons along u.
    pub nu: usize,
    /// Micropolygons along v.
    pub nv: usize,
    /// Scene object the grid belongs to.
    pub object: u32,
    /// Camera-space position at the shading key (the object's first motion key, the middle of
    /// the shutter), where shading happens.
    pub p: Vec<Vec3>,
    /// Positions at the other motion keys (empty when the grid does not move).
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
    /// Vertex colours (linear RGB and alpha); empty when the primitive has none.
    pub color: Vec<Vec4>,
    /// Step in u between neighbouring vertices (RenderMan's `du`).
    pub du: f32,
    /// Step in v between neighbouring vertices (RenderMan's `dv`).
    pub dv: f32,
    /// For each side (v = 0, u = 1, v = 1, u = 0), which of its vertices (numbered along the
    /// side, see [`side_index`]) are vertices of the shared edge polyline, ascending (see
    /// `EdgeRef::anchors` in `primitives::edge`).
    pub polylines: [Vec<usize>; 4],
}

/// The index in a `nu` × `nv` grid's arrays of vertex `i` along side `side` (v = 0, u = 1,
/// v = 1, u = 0; each side numbered from its start at u = 0 or v = 0).
#[inline]
pub fn side_index(nu: usize, nv: usize, side: usize, i: usize) -> usize {
    let w = nu + 1;
    match side {
        0 => i,
        1 => i * w + nu,
        2 => nv * w + i,
        _ => i * w,
    }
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

    /// Whether micropolygon (`i`, `j`) faces away from the eye (looking down +z from the
    /// origin, or along +z everywhere when `orthographic`): its geometric normal, the mean of
    /// its corners' (which keeps the surface's orientation), points away from the view. What a
    /// single-sided surface does not render.
    #[inline]
    pub fn micropolygon_faces_away(&self, i: usize, j: usize, orthographic: bool) -> bool {
        let w = self.nu + 1;
        let k = [
            j * w + i,
            j * w + i + 1,
            (j + 1) * w + i,
            (j + 1) * w + i + 1,
        ];
        let ng: Vec3 = k.iter().map(|&k| self.ng[k]).sum();
        let centre: Vec3 = k.iter().map(|&k| self.p[k]).sum::<Vec3>() * 0.25;
        let to_eye = if orthographic {
            -Vec3::Z
        } else {
            (-centre).normalize_or_zero()
        };
        ng.dot(to_eye) < 0.0
    }

    /// Whether every micropolygon faces away from the eye throughout the shutter
    /// ([`Grid::back_faces`]): on a single-sided surface such a grid shows nothing, so it need
    /// not be shaded.
    pub fn faces_away(&self, orthographic: bool) -> bool {
        if self.motion_p.is_empty() {
            (0..self.nv)
                .all(|j| (0..self.nu).all(|i| self.micropolygon_faces_away(i, j, orthographic)))
        } else {
            self.back_faces(orthographic).iter().all(|&away| away)
        }
    }

    /// Which micropolygons, row by row, face away from the eye at the shading key
    /// ([`Grid::micropolygon_faces_away`]) and have no corner that faces it at another motion
    /// key ([`Grid::faces_eye_at_other_keys`]): what a single-sided surface does not render. A
    /// grid that turns within the shutter so keeps what the camera sees of it at any time.
    pub fn back_faces(&self, orthographic: bool) -> Vec<bool> {
        let later = self.faces_eye_at_other_keys(orthographic);
        let w = self.nu + 1;
        let mut away = Vec::with_capacity(self.micropolygons());
        for j in 0..self.nv {
            for i in 0..self.nu {
                let a = j * w + i;
                let seen_later =
                    !later.is_empty() && [a, a + 1, a + w, a + w + 1].iter().any(|&k| later[k]);
                away.push(!seen_later && self.micropolygon_faces_away(i, j, orthographic));
            }
        }
        away
    }

    /// For each vertex of a grid that moves, whether it faces the eye at some motion key other
    /// than the shading key ([`Grid::facing_at_other_keys`]); empty for a grid that does not
    /// move. Culling keeps the micropolygons of a single-sided surface with such a corner (a
    /// turning object's limb, seen from the front at another time of the shutter).
    pub fn faces_eye_at_other_keys(&self, orthographic: bool) -> Vec<bool> {
        if self.motion_p.is_empty() {
            return Vec::new();
        }
        let mut faces = vec![false; self.len()];
        self.facing_at_other_keys(orthographic, |k, f| faces[k] |= f);
        faces
    }

    /// Whether some micropolygon's triangle faces the eye at another motion key otherwise than
    /// at the shading key: a double-sided grid that does shows the camera both its sides within
    /// the shutter, so both are shaded. It is the test the hider makes per sample (a triangle's
    /// winding against the shading key's, the same triangles (a, b, d) and (a, d, c) of
    /// corners a, b, c, d), made at the keys: a limb turning into view within a micropolygon or
    /// two of a grid's edge, where no vertex normal yet turns, is seen from its outer side too.
    /// A triangle with no area at the shading key, or one that turns and turns back between
    /// two keys, is not counted.
    pub fn turns_within_shutter(&self, orthographic: bool) -> bool {
        if self.motion_p.is_empty() {
            return false;
        }
        // Twice the triangle's area seen from the eye: its sign is its winding in raster.
        let facing = |p: &[Vec3], [a, b, c]: [usize; 3]| {
            let to_eye = if orthographic { -Vec3::Z } else { -p[a] };
            (p[b] - p[a]).cross(p[c] - p[a]).dot(to_eye)
        };
        let w = self.nu + 1;
        (0..self.nv).any(|j| {
            (0..self.nu).any(|i| {
                let a = j * w + i;
                let (b, c, d) = (a + 1, a + w, a + w + 1);
                [[a, b, d], [a, d, c]].into_iter().any(|tri| {
                    let then = facing(&self.p, tri);
                    self.motion_p
                        .iter()
                        .any(|key| then * facing(key, tri) < 0.0)
                })
            })
        })
    }

    /// Calls `visit` with each vertex and whether it faces the eye, at every motion key other
    /// than the shading key (each key's positions are in that key's camera space, the eye at
    /// the origin). A key's normals are taken by differences across its positions
    /// ([`Grid::difference_normals`]), each turned to the side the geometric normal has at the
    /// shading key.
    fn facing_at_other_keys(&self, orthographic: bool, mut visit: impl FnMut(usize, bool)) {
        let side: Vec<f32> = self
            .difference_normals(&self.p)
            .iter()
            .zip(&self.ng)
            .map(|(d, ng)| if d.dot(*ng) < 0.0 { -1.0 } else { 1.0 })
            .collect();
        for key in &self.motion_p {
            let normals = self.difference_normals(key);
            for k in 0..key.len() {
                let to_eye = if orthographic { -Vec3::Z } else { -key[k] };
                visit(k, side[k] * normals[k].dot(to_eye) > 0.0);
            }
        }
    }

    /// Bytes held, for the memory statistics.
    pub fn bytes(&self) -> usize {
        let vec3s = self.p.len() * 5 + self.motion_p.iter().map(Vec::len).sum::<usize>();
        let floats = self.u.len() + self.v.len() + self.s.len() + self.t.len();
        std::mem::size_of::<Self>()
            + vec3s * 12
            + floats * 4
            + self.st1.len() * 8
            + self.color.len() * 16
            + self.polylines.iter().map(Vec::len).sum::<usize>() * 8
    }

    /// Puts every boundary vertex that lies between two vertices of its side's shared polyline
    /// back on the straight line between them (at every motion key), after displacement has
    /// moved each vertex on its own. The polyline vertices themselves are displaced alike by the
    /// grids on both sides of the edge, so a grid diced more finely along an edge than its
    /// neighbour keeps meeting it: no crack opens at a T-junction.
    pub fn follow_boundary_polylines(&mut self) {
        let (nu, nv) = (self.nu, self.nv);
        for (side, vertices) in self.polylines.iter().enumerate() {
            for pair in vertices.windows(2) {
                let (k0, k1) = (pair[0], pair[1]);
                let (a, b) = (side_index(nu, nv, side, k0), side_index(nu, nv, side, k1));
                for i in k0 + 1..k1 {
                    let f = (i - k0) as f32 / (k1 - k0) as f32;
                    let at = side_index(nu, nv, side, i);
                    self.p[at] = self.p[a].lerp(self.p[b], f);
                    for key in &mut self.motion_p {
                        key[at] = key[a].lerp(key[b], f);
                    }
                }
            }
        }
    }

    /// Recomputes the geometric normals from the positions by differences across the grid
    /// (after displacement has moved them), and makes them the shading normals too.
    pub fn recompute_normals_from_positions(&mut self) {
        let normals = self.difference_normals(&self.p);
        for (ng, n) in self.ng.iter_mut().zip(normals) {
            // Keep the orientation the surface had.
            *ng = if n.dot(*ng) < 0.0 { -n } else { n };
        }
        self.n.clone_from(&self.ng);
    }

    /// Unit normals of positions `p` laid out as this grid's vertices, by central differences
    /// across the grid (one-sided at its edges); zero where the differences are degenerate.
    pub fn difference_normals(&self, p: &[Vec3]) -> Vec<Vec3> {
        let (nu, nv) = (self.nu, self.nv);
        let w = nu + 1;
        let mut normals = Vec::with_capacity(p.len());
        for j in 0..=nv {
            for i in 0..=nu {
                let (i0, i1) = (i.saturating_sub(1), (i + 1).min(nu));
                let (j0, j1) = (j.saturating_sub(1), (j + 1).min(nv));
                let du = p[j * w + i1] - p[j * w + i0];
                let dv = p[j1 * w + i] - p[j0 * w + i];
                normals.push(du.cross(dv).normalize_or_zero());
            }
        }
        normals
    }
}
