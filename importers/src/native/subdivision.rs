//! The `subdivision_mesh` primitive: a Catmull-Clark cage with creases, corners, holes, boundary
//! and face-varying rules, checked field by field (docs/scene-format.md).

use super::arrays::{Array, Elem};
use super::raw::{RawPrimitive, RawPrimitiveKind};
use super::{at, idx, Ctx, Res};
use crate::scene::{FaceVaryingInterpolation, InterpolateBoundary, SubdivisionMesh};

/// A face-varying channel as the mesh holds it: its values and their indices, if any.
type FaceVarying<T> = (Option<Vec<T>>, Option<Vec<u32>>);

impl Ctx {
    pub(super) fn subdivision_mesh(&mut self, p: RawPrimitive, loc: &str) -> Res<SubdivisionMesh> {
        let (points, face_vertex_counts, face_vertex_indices) = self.faces(
            p.points,
            p.face_vertex_counts,
            p.face_vertex_indices,
            loc,
            RawPrimitiveKind::SubdivisionMesh,
        )?;
        let n = points.len();
        let in_points = |v: u32| (v as usize) < n;
        let mut mesh = SubdivisionMesh {
            points,
            face_vertex_counts,
            face_vertex_indices,
            ..Default::default()
        };

        // Creases: chains of vertices, one sharpness per chain or per edge.
        match (p.crease_indices, p.crease_lengths, p.crease_sharpnesses) {
            (None, None, None) => {}
            (Some(ci), Some(cl), Some(cs)) => {
                let iloc = at(loc, "crease_indices");
                let lloc = at(loc, "crease_lengths");
                let sloc = at(loc, "crease_sharpnesses");
                let indices = self.array(ci, &iloc)?;
                let lengths = self.array(cl, &lloc)?;
                let sharp = self.array(cs, &sloc)?;
                let mut total = 0u64;
                for (i, &l) in lengths.iter().enumerate() {
                    self.check(
                        l >= 2,
                        || idx(&lloc, i),
                        &format!("a crease chain needs at least 2 vertices, got {l}"),
                    )?;
                    total += u64::from(l);
                }
                self.check(
                    total == indices.len() as u64,
                    || lloc.clone(),
                    &format!(
                        "the crease lengths add up to {total} but there are {} crease indices",
                        indices.len()
                    ),
                )?;
                for (i, &v) in indices.iter().enumerate() {
                    self.check(
                        in_points(v),
                        || idx(&iloc, i),
                        &format!("vertex index {v} is out of range: there are {n} points"),
                    )?;
                }
                let edges = total - lengths.len() as u64;
                let per_edge = sharp.len() as u64 == edges;
                self.check(
                    sharp.len() == lengths.len() || per_edge,
                    || sloc.clone(),
                    &format!(
                        "needs one sharpness per chain ({}) or per crease edge ({edges}), got {}",
                        lengths.len(),
                        sharp.len()
                    ),
                )?;
                for (i, &s) in sharp.iter().enumerate() {
                    self.check(
                        s >= 0.0,
                        || idx(&sloc, i),
                        &format!("a sharpness must be ≥ 0, got {s}"),
                    )?;
                }
                let mut start = 0usize;
                for (c, &l) in lengths.iter().enumerate() {
                    let chain = &indices[start..start + l as usize];
                    for pair in chain.windows(2) {
                        let e = mesh.creases.len();
                        let s = if per_edge { sharp[e] } else { sharp[c] };
                        mesh.creases.push(([pair[0], pair[1]], s));
                    }
                    start += l as usize;
                }
            }
            _ => {
                return Err(self.err(
                    loc,
                    "creases need all of `crease_indices`, `crease_lengths` and \
                     `crease_sharpnesses`",
                ))
            }
        }

        match (p.corner_indices, p.corner_sharpnesses) {
            (None, None) => {}
            (Some(ci), Some(cs)) => {
                let iloc = at(loc, "corner_indices");
                let sloc = at(loc, "corner_sharpnesses");
                let indices = self.array(ci, &iloc)?;
                let sharp = self.array(cs, &sloc)?;
                self.check(
                    indices.len() == sharp.len(),
                    || sloc.clone(),
                    &format!(
                        "needs one sharpness per corner ({}), got {}",
                        indices.len(),
                        sharp.len()
                    ),
                )?;
                for (i, (&v, &s)) in indices.iter().zip(&sharp).enumerate() {
                    self.check(
                        in_points(v),
                        || idx(&iloc, i),
                        &format!("vertex index {v} is out of range: there are {n} points"),
                    )?;
                    self.check(
                        s >= 0.0,
                        || idx(&sloc, i),
                        &format!("a sharpness must be ≥ 0, got {s}"),
                    )?;
                    mesh.corners.push((v, s));
                }
            }
            _ => {
                return Err(self.err(
                    loc,
                    "corners need both `corner_indices` and `corner_sharpnesses`",
                ))
            }
        }

        if let Some(h) = p.hole_indices {
            let hloc = at(loc, "hole_indices");
            let holes = self.array(h, &hloc)?;
            let faces = mesh.face_vertex_counts.len();
            for (i, &f) in holes.iter().enumerate() {
                self.check(
                    (f as usize) < faces,
                    || idx(&hloc, i),
                    &format!("face index {f} is out of range: there are {faces} faces"),
                )?;
            }
            mesh.holes = holes;
        }

        if let Some(b) = p.interpolate_boundary {
            mesh.interpolate_boundary = match b.as_str() {
                "none" => InterpolateBoundary::None,
                "edge-only" => InterpolateBoundary::EdgeOnly,
                "edge-and-corner" => InterpolateBoundary::EdgeAndCorner,
                other => {
                    return Err(self.err(
                        at(loc, "interpolate_boundary"),
                        format!(
                            "unknown rule `{other}` (expected \"none\", \"edge-only\" or \
                             \"edge-and-corner\")"
                        ),
                    ))
                }
            };
        }
        if let Some(f) = p.face_varying_linear_interpolation {
            use FaceVaryingInterpolation as F;
            mesh.face_varying_interpolation = match f.as_str() {
                "none" => F::None,
                "corners-only" => F::CornersOnly,
                "corners-plus1" => F::CornersPlus1,
                "corners-plus2" => F::CornersPlus2,
                "boundaries" => F::Boundaries,
                "all" => F::All,
                other => {
                    return Err(self.err(
                        at(loc, "face_varying_linear_interpolation"),
                        format!(
                            "unknown rule `{other}` (expected \"none\", \"corners-only\", \
                             \"corners-plus1\", \"corners-plus2\", \"boundaries\" or \"all\")"
                        ),
                    ))
                }
            };
        }

        let st_fields = ["st", "st_indices"];
        (mesh.st, mesh.st_indices) =
            self.face_varying(p.st, p.st_indices, st_fields, "st pair", &mesh, loc)?;
        let color_fields = ["colors", "color_indices"];
        (mesh.colors, mesh.color_indices) = self.face_varying(
            p.colors,
            p.color_indices,
            color_fields,
            "colour",
            &mesh,
            loc,
        )?;
        if let Some(colors) = &mesh.colors {
            self.check_colors(colors, &at(loc, "colors"))?;
        }
        Ok(mesh)
    }

    /// A face-varying channel of `mesh` from its fields `names` (values, indices), `what` one
    /// value is for messages: values one per point or one per face-vertex, or any number
    /// indexed by one index per face-vertex.
    fn face_varying<T: Elem>(
        &mut self,
        values: Option<Array<T>>,
        indices: Option<Array<u32>>,
        [field, index_field]: [&str; 2],
        what: &str,
        mesh: &SubdivisionMesh,
        loc: &str,
    ) -> Res<FaceVarying<T>> {
        let (n, face_vertices) = (mesh.points.len(), mesh.face_vertex_indices.len());
        let Some(values) = values else {
            return match indices {
                None => Ok((None, None)),
                Some(_) => Err(self.err(
                    at(loc, index_field),
                    format!("`{index_field}` needs `{field}`"),
                )),
            };
        };
        let vloc = at(loc, field);
        let values = self.array(values, &vloc)?;
        let Some(ix) = indices else {
            self.check(
                values.len() == n || values.len() == face_vertices,
                || vloc.clone(),
                &format!(
                    "needs one {what} per point ({n}) or per face-vertex ({face_vertices}), got {}",
                    values.len()
                ),
            )?;
            return Ok((Some(values), None));
        };
        let iloc = at(loc, index_field);
        let ix = self.array(ix, &iloc)?;
        self.check(
            ix.len() == face_vertices,
            || iloc.clone(),
            &format!(
                "needs one index per face-vertex ({face_vertices}), got {}",
                ix.len()
            ),
        )?;
        for (i, &k) in ix.iter().enumerate() {
            self.check(
                (k as usize) < values.len(),
                || idx(&iloc, i),
                &format!(
                    "{field} index {k} is out of range: there are {} {field}",
                    values.len()
                ),
            )?;
        }
        Ok((Some(values), Some(ix)))
    }
}
