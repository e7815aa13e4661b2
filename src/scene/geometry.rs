//! Described primitives → camera-space renderer primitives.

use std::borrow::Cow;

use glam::{Mat3, Mat4, Vec2, Vec3};
use reyes_scene::basis::{MeshAxis, PatchMeshLayout};
use reyes_scene::time::{normals_at, transform_at};
use reyes_scene::{deformation, Basis, Object, Primitive as Desc};

use super::shape::KeyedPoints;
use super::subdivision::{subdivision_primitives, PatchTables, SubdivisionStats};
use crate::camera::Camera;
use crate::primitives::basis::patch_to_bezier;
use crate::primitives::{Attributes, BicubicPatch, BilinearPatch, DiceRate, Primitive};

const UNIT_ST: [Vec2; 4] = [Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE];

/// Object to camera space at each of `times` (the object's motion keys): the object's and the
/// camera's transforms at that time, so camera motion and object motion blur alike.
pub fn object_to_camera(obj: &Object, camera: &Camera, times: &[f32]) -> Vec<Mat4> {
    times
        .iter()
        .map(|&t| camera.world_to_camera_at(t) * transform_at(&obj.object_to_world, t))
        .collect()
}

/// Appends the primitives of `obj` (object number `index`) to `out`, in camera space, one
/// control net per motion key (`times`, with `to_camera` from [`object_to_camera`]): the
/// object's points at each key (its deformation's, or its primitive's own) through that key's
/// matrix, a polygon mesh's normals at the first key. A subdivision mesh adds its figures and
/// warnings to `subdivision`, its patch table kept in (or taken from) `tables`.
#[allow(clippy::too_many_arguments)]
pub fn primitives(
    obj: &Object,
    index: u32,
    times: &[f32],
    to_camera: &[Mat4],
    camera: &Camera,
    rate: DiceRate,
    out: &mut Vec<Primitive>,
    subdivision: &mut (SubdivisionStats, Vec<String>),
    tables: &mut PatchTables,
) -> Result<(), String> {
    if obj.object_to_world.is_empty() {
        return Err("no transform samples".into());
    }
    deformation::check(&obj.primitive, &obj.deformation).map_err(|e| e.to_string())?;
    let shape = KeyedPoints::of(obj, times, to_camera);
    let flip = to_camera[0].determinant() < 0.0;
    let attr = |uv: [f32; 4], st: [Vec2; 4]| Attributes::new(index, uv, st, flip);
    // One bicubic patch, its net taken by `net` from each key's points.
    let bicubic = |net: &dyn Fn(&[Vec3]) -> [Vec3; 16], u_basis, v_basis, uv: [f32; 4]| {
        let keys = shape.per_key(|p| patch_to_bezier(&net(p), u_basis, v_basis));
        let st = [
            Vec2::new(uv[0], uv[2]),
            Vec2::new(uv[1], uv[2]),
            Vec2::new(uv[0], uv[3]),
            Vec2::new(uv[1], uv[3]),
        ];
        Primitive::Bicubic(BicubicPatch::new(keys, attr(uv, st), camera, rate))
    };
    match &obj.primitive {
        Desc::BicubicPatches {
            u_basis,
            v_basis,
            points,
        } => {
            if points.len() % 16 != 0 {
                return Err(format!(
                    "{} control points is not a multiple of 16",
                    points.len()
                ));
            }
            for k in 0..points.len() / 16 {
                let net = |p: &[Vec3]| std::array::from_fn(|i| p[16 * k + i]);
                out.push(bicubic(&net, *u_basis, *v_basis, [0.0, 1.0, 0.0, 1.0]));
            }
        }
        Desc::BicubicPatchMesh {
            u_basis,
            v_basis,
            nu,
            nv,
            u_wrap,
            v_wrap,
            points,
        } => {
            let axis = |points: usize, basis: Basis, wrap: bool| MeshAxis {
                points,
                basis,
                wrap,
            };
            let layout = PatchMeshLayout::new(
                axis(*nu, *u_basis, *u_wrap),
                axis(*nv, *v_basis, *v_wrap),
                points.len(),
            )
            .map_err(|e| e.message)?;
            let [pu, pv] = layout.patches;
            for j in 0..pv {
                for i in 0..pu {
                    let uv = layout.patch(points, i, j).1;
                    let net = |p: &[Vec3]| layout.patch(p, i, j).0;
                    out.push(bicubic(&net, *u_basis, *v_basis, uv));
                }
            }
        }
        Desc::BilinearPatches { points } => {
            if points.len() % 4 != 0 {
                return Err(format!(
                    "{} corner points is not a multiple of 4",
                    points.len()
                ));
            }
            for c in 0..points.len() / 4 {
                let keys = shape.per_key(|p| std::array::from_fn(|k| p[4 * c + k]));
                let a = attr([0.0, 1.0, 0.0, 1.0], UNIT_ST);
                out.push(Primitive::Bilinear(BilinearPatch::new(
                    keys, None, a, camera, rate,
                )));
            }
        }
        Desc::PolygonMesh {
            points,
            face_vertex_counts,
            face_vertex_indices,
            normals,
            st,
            st_indices,
            st1,
            colors,
        } => {
            let normal_matrix = Mat3::from_mat4(to_camera[0]).inverse().transpose();
            let per_point = |n: usize| n == points.len();
            // Shading happens at the first key: the deformation's normals there, else the mesh's.
            let normals = normals_at(&obj.deformation, times[0])
                .or_else(|| normals.as_deref().map(Cow::Borrowed))
                .filter(|n| per_point(n.len()));
            let st1 = st1.as_ref().filter(|s| per_point(s.len()));
            let colors = colors.as_ref().filter(|c| per_point(c.len()));
            // The st of face-vertex `k` (vertex `v`): indexed, face-varying or per point.
            let st_at = |k: usize, v: usize| -> Option<Vec2> {
                let st = st.as_ref()?;
                let i = match st_indices {
                    Some(ix) => *ix.get(k)? as usize,
                    None if st.len() == points.len() => v,
                    None if st.len() == face_vertex_indices.len() => k,
                    None => return None,
                };
                st.get(i).map(|&x| Vec2::from_array(x))
            };
            let mut start = 0usize;
            for &count in face_vertex_counts {
                let count = count as usize;
                let face = face_vertex_indices
                    .get(start..start + count)
                    .ok_or("face vertex counts run past the indices")?;
                let first = start;
                start += count;
                if count < 3 {
                    return Err(format!("a face has {count} vertices"));
                }
                if let Some(&bad) = face.iter().find(|&&i| i as usize >= points.len()) {
                    return Err(format!(
                        "vertex index {bad} past the {} points",
                        points.len()
                    ));
                }
                // Quads stay quads; other polygons become triangles, each a bilinear patch
                // whose last two corners coincide. Corners are positions in the face.
                let corners: Vec<[usize; 4]> = if count == 4 {
                    vec![[0, 1, 3, 2]]
                } else {
                    polygon_triangles(count)
                        .map(|[a, b, c]| [a, b, c, c])
                        .collect()
                };
                for c in corners {
                    let at = |c: [usize; 4]| c.map(|k| face[k] as usize);
                    let c = shortest_base_first(
                        c,
                        |c| shape.per_key(|p| at(c).map(|i| p[i]))[0],
                        camera,
                    );
                    let vertex = at(c);
                    let keys = shape.per_key(|p| vertex.map(|i| p[i]));
                    let n = normals
                        .as_ref()
                        .map(|n| vertex.map(|i| (normal_matrix * n[i]).normalize_or_zero()));
                    let tex: Option<Vec<Vec2>> =
                        (0..4).map(|j| st_at(first + c[j], vertex[j])).collect();
                    let tex = tex.map_or(UNIT_ST, |t| [t[0], t[1], t[2], t[3]]);
                    let mut a = attr([0.0, 1.0, 0.0, 1.0], tex);
                    a.triangle = c[2] == c[3];
                    a.st1 = st1.map(|s| vertex.map(|i| Vec2::from_array(s[i])));
                    a.color = colors.map(|col| vertex.map(|i| col[i]));
                    out.push(Primitive::Bilinear(BilinearPatch::new(
                        keys, n, a, camera, rate,
                    )));
                }
            }
        }
        Desc::SubdivisionMesh(mesh) => {
            let (stats, warnings) =
                subdivision_primitives(mesh, &shape, flip, index, camera, rate, tables, out)?;
            subdivision.0.add(&stats);
            subdivision
                .1
                .extend(warnings.into_iter().map(|w| format!("{}: {w}", obj.name)));
        }
    }
    Ok(())
}

/// A triangle's corners (`[a, b, c, c]`, positions in its face) turned, keeping its winding, so
/// that its base a → b is its shortest side on screen (`points` gives the corners' camera-space
/// positions). A triangle is diced as a patch collapsed at c: as many micropolygons along u as
/// its base needs and along v as its longer other side, so the shortest base dices the fewest
/// (a long thin triangle diced from its long side would have many times its area in
/// micropolygons). Quads are returned as they are.
fn shortest_base_first(
    c: [usize; 4],
    points: impl Fn([usize; 4]) -> [Vec3; 4],
    camera: &Camera,
) -> [usize; 4] {
    if c[2] != c[3] {
        return c;
    }
    let p = points(c);
    let tri = [c[0], c[1], c[2]];
    let base = |r: usize| camera.raster_polyline_length(&[p[r], p[(r + 1) % 3]]);
    let r = (1..3).fold(0, |best, r| if base(r) < base(best) { r } else { best });
    let t = |k: usize| tri[(r + k) % 3];
    [t(0), t(1), t(2), t(2)]
}

/// Most vertices of a polygon triangulated as a fan from its first vertex; larger ones are
/// triangulated by halving (see [`polygon_triangles`]).
const MAX_FAN_VERTICES: usize = 16;

/// The triangles (corner positions in the face, in its winding) of a convex polygon of `count`
/// vertices, in time linear in `count`. Up to [`MAX_FAN_VERTICES`] a fan from the first vertex,
/// as renderers usually cut polygons; beyond, the polygon is halved along the diagonal to its
/// middle vertex again and again (an explicit stack, no recursion): a fan of a large polygon
/// is all slivers as long as the polygon, each diced into as many micropolygons as it is long
/// (a 2,000-gon made 850,000 micropolygons in 3,000 pixels), while halving keeps triangles
/// about as long as they are wide, their lengths adding up to the perimeter per level.
fn polygon_triangles(count: usize) -> Box<dyn Iterator<Item = [usize; 3]>> {
    if count <= MAX_FAN_VERTICES {
        return Box::new((1..count.saturating_sub(1)).map(|k| [0, k, k + 1]));
    }
    // The outer triangle, then each boundary run (a..=b, closed by the chord b–a) halved.
    let third = count / 3;
    let mut stack = vec![(0, third), (third, 2 * third), (2 * third, count)];
    let mut triangles = vec![[0, third, 2 * third]];
    while let Some((a, b)) = stack.pop() {
        if b - a < 2 {
            continue;
        }
        let m = (a + b) / 2;
        triangles.push([a, m, b % count]);
        stack.push((a, m));
        stack.push((m, b));
    }
    Box::new(triangles.into_iter())
}

#[cfg(test)]
mod polygon_tests {
    use super::polygon_triangles;

    /// Twice the signed area of triangle `t` of the regular polygon with `n` vertices.
    fn area2(t: [usize; 3], n: usize) -> f64 {
        let p = |k: usize| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            (a.cos(), a.sin())
        };
        let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
        (b.0 - a.0) * (c.1 - a.1) - (c.0 - a.0) * (b.1 - a.1)
    }

    #[test]
    fn polygons_become_n_minus_2_triangles_covering_them_once() {
        for n in [3, 5, 16, 17, 100, 1001, 200_000] {
            let triangles: Vec<[usize; 3]> = polygon_triangles(n).collect();
            assert_eq!(triangles.len(), n - 2, "{n}-gon");
            // Every triangle keeps the polygon's winding and together they cover its area.
            let total: f64 = triangles.iter().map(|&t| area2(t, n)).sum();
            let polygon = n as f64 * (std::f64::consts::TAU / n as f64).sin();
            assert!(
                triangles.iter().all(|&t| area2(t, n) > 0.0),
                "{n}-gon winding"
            );
            assert!(
                (total - polygon).abs() < 1e-6 * polygon,
                "{n}-gon: {total} vs {polygon}"
            );
            assert!(triangles.iter().flatten().all(|&k| k < n));
        }
    }
}
