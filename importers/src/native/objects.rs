//! Conversion and validation of the `objects` entries: material references, `include`d asset
//! files and the primitives themselves.

use super::arrays::Array;
use super::raw::{RawObject, RawPrimitive, RawPrimitiveKind};
use super::{at, file_key, idx, is_native, parse_in, Ctx, Res, MAX_INCLUDE_DEPTH};
use crate::patches;
use crate::scene::basis::patch_mesh_patches;
use crate::scene::limits::Cost;
use crate::scene::{Basis, Material, Object, Primitive, SceneDescription, TimeSample};
use glam::{Mat4, Vec3};
use std::collections::HashMap;
use std::path::Path;
use std::rc::Rc;

impl Ctx {
    pub(super) fn object(
        &mut self,
        o: RawObject,
        loc: &str,
        index: usize,
        materials: &HashMap<String, usize>,
    ) -> Res<Object> {
        let material = self.material_ref(o.material.as_deref(), loc, materials)?;
        let object_to_world = self.transform_samples(o.transform, o.transform_samples, loc)?;
        let Some(mut primitive) = o.primitive else {
            return Err(self.err(
                loc,
                "missing field `primitive` (or `include` to place an asset file)",
            ));
        };
        let ploc = at(loc, "primitive");
        let samples = primitive.point_samples.take();
        let primitive = self.primitive(primitive, &ploc)?;
        let deformation = self.point_samples(samples, &primitive, &at(&ploc, "point_samples"))?;
        Ok(Object {
            name: o.name.unwrap_or_else(|| format!("object{index}")),
            material,
            object_to_world,
            primitive,
            deformation,
        })
    }

    /// Resolves an object's `material` name to its index in the scene's own materials.
    pub(super) fn material_ref(
        &self,
        name: Option<&str>,
        loc: &str,
        materials: &HashMap<String, usize>,
    ) -> Res<Option<usize>> {
        Ok(match name {
            None => None,
            Some(name) => Some(*materials.get(name).ok_or_else(|| {
                let mut known: Vec<&str> = materials.keys().map(String::as_str).collect();
                known.sort_unstable();
                self.err(
                    at(loc, "material"),
                    format!(
                        "unknown material `{name}` (defined: {})",
                        if known.is_empty() {
                            "none".to_string()
                        } else {
                            known.join(", ")
                        }
                    ),
                )
            })?),
        })
    }

    /// Places an asset file (`include`): its objects are appended to `objects`, placed by the
    /// entry's transform and named `<name>/<asset object>`, and its materials to `materials`
    /// (indices remapped) unless the entry's `material` overrides them all. The asset's camera,
    /// lights and options are not used.
    pub(super) fn include(
        &mut self,
        o: RawObject,
        loc: &str,
        index: usize,
        names: &HashMap<String, usize>,
        materials: &mut Vec<Material>,
        objects: &mut Vec<Object>,
    ) -> Res<()> {
        let file = o.include.unwrap_or_default();
        let iloc = at(loc, "include");
        if o.primitive.is_some() {
            return Err(self.err(
                loc,
                "give either `include` (an asset file) or `primitive`, not both",
            ));
        }
        if file.is_empty() {
            return Err(self.err(iloc, "the include path must not be empty"));
        }
        let material = self.material_ref(o.material.as_deref(), loc, names)?;
        let timed = o.transform_samples.is_some();
        let placement = self.transform_samples(o.transform, o.transform_samples, loc)?;
        let path = self.dir.join(&file);
        let (asset, cost) = self.included(&path, &file, &iloc)?;
        self.spend(cost, &iloc)?;
        let prefix = o.name.unwrap_or_else(|| format!("object{index}"));
        let offset = materials.len();
        if material.is_none() {
            materials.extend(asset.materials.iter().cloned());
        }
        objects.reserve(asset.objects.len());
        for a in asset.objects.iter().cloned() {
            let object_to_world = if timed {
                // One sample per placement time; the asset's own motion is not kept.
                let first = a
                    .object_to_world
                    .first()
                    .map_or(Mat4::IDENTITY, |s| s.value);
                placement
                    .iter()
                    .map(|p| TimeSample {
                        time: p.time,
                        value: p.value * first,
                    })
                    .collect()
            } else {
                a.object_to_world
                    .iter()
                    .map(|s| TimeSample {
                        time: s.time,
                        value: placement[0].value * s.value,
                    })
                    .collect()
            };
            objects.push(Object {
                name: format!("{prefix}/{}", a.name),
                material: material.or(a.material.map(|m| m + offset)),
                object_to_world,
                primitive: a.primitive,
                deformation: a.deformation,
            });
        }
        Ok(())
    }

    /// The scene an `include` names, with what its objects cost: read once per load (later
    /// includes of the same file share it). A native scene is checked for include cycles and
    /// depth; assets are read with the load's references and budget.
    pub(super) fn included(
        &self,
        path: &Path,
        file: &str,
        iloc: &str,
    ) -> Res<(Rc<SceneDescription>, Cost)> {
        let key = file_key(path);
        if let Some(found) = self.limits.included.borrow().get(&key) {
            return Ok(found.clone());
        }
        let asset = if is_native(path) {
            if let Some(start) = self.chain.iter().position(|k| *k == key) {
                let cycle: Vec<String> = self.chain[start..]
                    .iter()
                    .chain([&key])
                    .map(|k| k.display().to_string())
                    .collect();
                return Err(self.err(iloc, format!("include cycle: {}", cycle.join(" includes "))));
            }
            if self.chain.len() >= MAX_INCLUDE_DEPTH {
                return Err(self.err(
                    iloc,
                    format!("includes nest more than {MAX_INCLUDE_DEPTH} files deep: refused"),
                ));
            }
            patches::read_text(path)
                .and_then(|text| parse_in(&text, path, self.chain.clone(), None, &self.limits))
        } else {
            // Warnings about what the asset reader skipped have nowhere to go from here.
            let options = crate::LoadOptions {
                references: self.limits.references,
                budget: self.limits.budget,
                ..Default::default()
            };
            crate::load_scene_with(path, &options).map(|(s, _)| s)
        }
        .map_err(|e| self.err(iloc, format!("cannot read `{file}`: {e}")))?;
        let cost = Cost::of_scene(&asset);
        let entry = (Rc::new(asset), cost);
        self.limits.included.borrow_mut().insert(key, entry.clone());
        Ok(entry)
    }

    /// The required `points`, `face_vertex_counts` and `face_vertex_indices` of a mesh, checked:
    /// counts of at least 3 adding up to the indices, indices within the points.
    pub(super) fn faces(
        &mut self,
        points: Option<Array<Vec3>>,
        counts: Option<Array<u32>>,
        indices: Option<Array<u32>>,
        loc: &str,
        kind: RawPrimitiveKind,
    ) -> Res<(Vec<Vec3>, Vec<u32>, Vec<u32>)> {
        let required = |field: &str| {
            self.err(
                loc,
                format!("missing field `{field}` ({} primitive)", kind.name()),
            )
        };
        let points_raw = points.ok_or_else(|| required("points"))?;
        let counts_raw = counts.ok_or_else(|| required("face_vertex_counts"))?;
        let indices_raw = indices.ok_or_else(|| required("face_vertex_indices"))?;
        let ploc = at(loc, "points");
        let points = self.array(points_raw, &ploc)?;
        self.check(!points.is_empty(), || ploc.clone(), "a mesh needs points")?;
        let cloc = at(loc, "face_vertex_counts");
        let face_vertex_counts = self.array(counts_raw, &cloc)?;
        self.check(
            !face_vertex_counts.is_empty(),
            || cloc.clone(),
            "a mesh needs at least one face",
        )?;
        let mut total: u64 = 0;
        for (i, &c) in face_vertex_counts.iter().enumerate() {
            self.check(
                c >= 3,
                || idx(&cloc, i),
                &format!("a face needs at least 3 vertices, got {c}"),
            )?;
            total += u64::from(c);
        }
        let iloc = at(loc, "face_vertex_indices");
        let face_vertex_indices = self.array(indices_raw, &iloc)?;
        self.check(
            face_vertex_indices.len() as u64 == total,
            || iloc.clone(),
            &format!(
                "the face vertex counts add up to {total} but there are {} indices",
                face_vertex_indices.len()
            ),
        )?;
        for (i, &v) in face_vertex_indices.iter().enumerate() {
            self.check(
                (v as usize) < points.len(),
                || idx(&iloc, i),
                &format!(
                    "vertex index {v} is out of range: there are {} points",
                    points.len()
                ),
            )?;
        }
        Ok((points, face_vertex_counts, face_vertex_indices))
    }

    pub(super) fn primitive(&mut self, p: RawPrimitive, loc: &str) -> Res<Primitive> {
        use RawPrimitiveKind as K;
        let allowed: &[&str] = match p.kind {
            K::BicubicPatches => &["basis", "u_basis", "v_basis", "points"],
            K::BicubicPatchMesh => &[
                "basis", "u_basis", "v_basis", "nu", "nv", "u_wrap", "v_wrap", "points",
            ],
            K::BilinearPatches => &["points"],
            K::PolygonMesh => &[
                "points",
                "face_vertex_counts",
                "face_vertex_indices",
                "normals",
                "st",
                "st_indices",
                "colors",
            ],
            K::PatchFile => &["path"],
            K::SubdivisionMesh => &[
                "points",
                "face_vertex_counts",
                "face_vertex_indices",
                "crease_indices",
                "crease_lengths",
                "crease_sharpnesses",
                "corner_indices",
                "corner_sharpnesses",
                "hole_indices",
                "interpolate_boundary",
                "face_varying_linear_interpolation",
                "st",
                "st_indices",
                "colors",
                "color_indices",
            ],
        };
        let present = [
            ("basis", p.basis.is_some()),
            ("u_basis", p.u_basis.is_some()),
            ("v_basis", p.v_basis.is_some()),
            ("nu", p.nu.is_some()),
            ("nv", p.nv.is_some()),
            ("u_wrap", p.u_wrap.is_some()),
            ("v_wrap", p.v_wrap.is_some()),
            ("points", p.points.is_some()),
            ("face_vertex_counts", p.face_vertex_counts.is_some()),
            ("face_vertex_indices", p.face_vertex_indices.is_some()),
            ("normals", p.normals.is_some()),
            ("st", p.st.is_some()),
            ("st_indices", p.st_indices.is_some()),
            ("colors", p.colors.is_some()),
            ("color_indices", p.color_indices.is_some()),
            ("path", p.path.is_some()),
            ("st_indices", p.st_indices.is_some()),
            ("crease_indices", p.crease_indices.is_some()),
            ("crease_lengths", p.crease_lengths.is_some()),
            ("crease_sharpnesses", p.crease_sharpnesses.is_some()),
            ("corner_indices", p.corner_indices.is_some()),
            ("corner_sharpnesses", p.corner_sharpnesses.is_some()),
            ("hole_indices", p.hole_indices.is_some()),
            ("interpolate_boundary", p.interpolate_boundary.is_some()),
            (
                "face_varying_linear_interpolation",
                p.face_varying_linear_interpolation.is_some(),
            ),
        ];
        self.only_fields(&present, allowed, p.kind.name(), "primitive", loc)?;
        let (u_basis, v_basis) = match (p.basis, p.u_basis, p.v_basis) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                return Err(self.err(loc, "give either `basis` or `u_basis`/`v_basis`, not both"))
            }
            (Some(b), None, None) => (Basis::from(b), Basis::from(b)),
            (None, u, v) => (
                u.map_or(Basis::Bezier, Basis::from),
                v.map_or(Basis::Bezier, Basis::from),
            ),
        };
        let kind = p.kind;
        let required = |field: &str| {
            self.err(
                loc,
                format!("missing field `{field}` ({} primitive)", kind.name()),
            )
        };
        match p.kind {
            K::BicubicPatches => {
                let ploc = at(loc, "points");
                let points_raw = p.points.ok_or_else(|| required("points"))?;
                let points = self.array(points_raw, &ploc)?;
                self.check(
                    !points.is_empty() && points.len() % 16 == 0,
                    || ploc.clone(),
                    &format!(
                        "bicubic patches need a positive multiple of 16 points, got {}",
                        points.len()
                    ),
                )?;
                Ok(Primitive::BicubicPatches {
                    u_basis,
                    v_basis,
                    points,
                })
            }
            K::BicubicPatchMesh => {
                let nu = p.nu.ok_or_else(|| required("nu"))? as usize;
                let nv = p.nv.ok_or_else(|| required("nv"))? as usize;
                let u_wrap = p.u_wrap.unwrap_or(false);
                let v_wrap = p.v_wrap.unwrap_or(false);
                patch_mesh_patches(nu, u_basis, u_wrap).map_err(|m| self.err(at(loc, "nu"), m))?;
                patch_mesh_patches(nv, v_basis, v_wrap).map_err(|m| self.err(at(loc, "nv"), m))?;
                let ploc = at(loc, "points");
                let points_raw = p.points.ok_or_else(|| required("points"))?;
                let points = self.array(points_raw, &ploc)?;
                // nu and nv are u32, so the product fits in u64.
                let want = nu as u64 * nv as u64;
                self.check(
                    points.len() as u64 == want,
                    || ploc.clone(),
                    &format!(
                        "a {nu} × {nv} mesh needs {want} points, got {}",
                        points.len()
                    ),
                )?;
                Ok(Primitive::BicubicPatchMesh {
                    u_basis,
                    v_basis,
                    nu,
                    nv,
                    u_wrap,
                    v_wrap,
                    points,
                })
            }
            K::BilinearPatches => {
                let ploc = at(loc, "points");
                let points_raw = p.points.ok_or_else(|| required("points"))?;
                let points = self.array(points_raw, &ploc)?;
                self.check(
                    !points.is_empty() && points.len() % 4 == 0,
                    || ploc.clone(),
                    &format!(
                        "bilinear patches need a positive multiple of 4 points, got {}",
                        points.len()
                    ),
                )?;
                Ok(Primitive::BilinearPatches { points })
            }
            K::PolygonMesh => {
                let (points, face_vertex_counts, face_vertex_indices) = self.faces(
                    p.points,
                    p.face_vertex_counts,
                    p.face_vertex_indices,
                    loc,
                    kind,
                )?;
                let normals = match p.normals {
                    None => None,
                    Some(n) => {
                        let nloc = at(loc, "normals");
                        let normals = self.array(n, &nloc)?;
                        self.check(
                            normals.len() == points.len(),
                            || nloc.clone(),
                            &format!(
                                "needs one normal per point ({}), got {}",
                                points.len(),
                                normals.len()
                            ),
                        )?;
                        Some(normals)
                    }
                };
                let st = match p.st {
                    None => None,
                    Some(s) => Some(self.array(s, &at(loc, "st"))?),
                };
                let st_indices = match p.st_indices {
                    None => None,
                    Some(s) => {
                        let xloc = at(loc, "st_indices");
                        let st_indices = self.array(s, &xloc)?;
                        self.check(
                            st_indices.len() == face_vertex_indices.len(),
                            || xloc.clone(),
                            &format!(
                                "needs one index per face-vertex ({}), got {}",
                                face_vertex_indices.len(),
                                st_indices.len()
                            ),
                        )?;
                        let count = st.as_ref().map_or(0, Vec::len);
                        if let Some(i) = st_indices.iter().position(|&k| k as usize >= count) {
                            return Err(self.err(
                                idx(&xloc, i),
                                format!(
                                    "st index {} is out of range: there are {count} st values",
                                    st_indices[i]
                                ),
                            ));
                        }
                        Some(st_indices)
                    }
                };
                if let (Some(st), None) = (&st, &st_indices) {
                    self.check(
                        st.len() == points.len() || st.len() == face_vertex_indices.len(),
                        || at(loc, "st"),
                        &format!(
                            "needs one st pair per point ({}) or per face-vertex ({}), got {}",
                            points.len(),
                            face_vertex_indices.len(),
                            st.len()
                        ),
                    )?;
                }
                let colors = match p.colors {
                    None => None,
                    Some(c) => {
                        let cloc = at(loc, "colors");
                        let colors = self.array(c, &cloc)?;
                        self.check_colors(&colors, &cloc)?;
                        self.check(
                            colors.len() == points.len(),
                            || cloc.clone(),
                            &format!(
                                "needs one colour per point ({}), got {}",
                                points.len(),
                                colors.len()
                            ),
                        )?;
                        Some(colors)
                    }
                };
                Ok(Primitive::PolygonMesh {
                    points,
                    face_vertex_counts,
                    face_vertex_indices,
                    normals,
                    st,
                    st_indices,
                    st1: None,
                    colors,
                })
            }
            K::SubdivisionMesh => self
                .subdivision_mesh(p, loc)
                .map(Primitive::SubdivisionMesh),
            K::PatchFile => {
                let rel = p.path.ok_or_else(|| required("path"))?;
                if rel.is_empty() {
                    return Err(self.err(at(loc, "path"), "the path must not be empty"));
                }
                let points = patches::read_patch_file(&self.dir.join(&rel))?;
                Ok(Primitive::BicubicPatches {
                    u_basis: Basis::Bezier,
                    v_basis: Basis::Bezier,
                    points,
                })
            }
        }
    }
}
