//! The mesh → primitive policy for Catmull-Clark subdivision.
//!
//! Polygon meshes stay polygons unless something asks for a subdivision surface: a native
//! scene's `subdivision_mesh`, an OBJ file with OpenSubdiv `t` tags (creases, corners, holes,
//! interpolateboundary), glTF extras `"subdivision": "catmullClark"` on the mesh or its node, or
//! the [`Subdivision`] choice of the command line (`--subdivide`) or a reference case.
//!
//! Importers split vertices where texture coordinates or normals differ (glTF always, OBJ
//! through `tobj`), which would cut the cage apart along every UV seam. [`cage_from_polygons`]
//! therefore welds vertices with bit-identical positions back into one and keeps the texture
//! coordinates face-varying (`st_indices`), so OpenSubdiv sees the modeller's topology and the
//! seams stay seams only in st.

use std::collections::HashMap;

use glam::Vec3;

use crate::scene::{Deformation, Object, Primitive, SceneDescription, SubdivisionMesh, TimeSample};

/// Which meshes become Catmull-Clark cages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Subdivision {
    /// `"auto"`: as the file says (scene primitives, OBJ tags, glTF extras).
    #[default]
    Auto,
    /// `"off"`: every mesh is a polygon mesh (subdivision meshes render their cage).
    Off,
    /// `"catmullClark"` / `--subdivide`: every polygon mesh is a cage too.
    CatmullClark,
}

/// A polygon mesh welded into a cage, with the maps OBJ tags need.
#[derive(Debug, Clone)]
pub struct Welded {
    /// The cage.
    pub mesh: SubdivisionMesh,
    /// The cage vertex of each vertex of the polygon mesh.
    pub vertex_map: Vec<u32>,
    /// The cage face of each face of the polygon mesh (`None`: dropped as degenerate).
    pub face_map: Vec<Option<u32>>,
    /// The polygon mesh vertex at each face-vertex of the cage: what indexes the mesh's
    /// per-vertex values (st, colours) made face-varying.
    pub corners: Vec<u32>,
}

fn key(p: Vec3) -> [u32; 3] {
    // +0 and -0 weld together.
    (p + Vec3::ZERO).to_array().map(f32::to_bits)
}

/// Welds the vertices of a polygon mesh that share a position and makes its per-vertex `st`
/// face-varying. Faces that lose a vertex to welding (two corners at one position) are
/// dropped; `warnings` says how many.
pub fn cage_from_polygons(
    points: &[Vec3],
    face_vertex_counts: &[u32],
    face_vertex_indices: &[u32],
    st: Option<&[[f32; 2]]>,
    warnings: &mut Vec<String>,
) -> Welded {
    let mut index: HashMap<[u32; 3], u32> = HashMap::with_capacity(points.len());
    let mut cage_points = Vec::new();
    let vertex_map: Vec<u32> = points
        .iter()
        .map(|&p| {
            *index.entry(key(p)).or_insert_with(|| {
                cage_points.push(p);
                (cage_points.len() - 1) as u32
            })
        })
        .collect();
    let st = st.filter(|s| s.len() == points.len());
    let mut mesh = SubdivisionMesh {
        points: cage_points,
        ..Default::default()
    };
    let mut corners = Vec::new();
    let mut face_map = Vec::with_capacity(face_vertex_counts.len());
    let mut start = 0usize;
    let mut dropped = 0usize;
    for &count in face_vertex_counts {
        let face = &face_vertex_indices[start..start + count as usize];
        start += count as usize;
        let welded: Vec<u32> = face.iter().map(|&v| vertex_map[v as usize]).collect();
        let degenerate = welded
            .iter()
            .enumerate()
            .any(|(k, v)| welded[..k].contains(v));
        if degenerate {
            dropped += 1;
            face_map.push(None);
            continue;
        }
        face_map.push(Some(mesh.face_vertex_counts.len() as u32));
        mesh.face_vertex_counts.push(count);
        mesh.face_vertex_indices.extend(&welded);
        corners.extend(face);
    }
    if dropped > 0 {
        warnings.push(format!(
            "{dropped} degenerate face(s) (two corners at one position) left out of the \
             subdivision cage"
        ));
    }
    if let Some(st) = st {
        mesh.st = Some(st.to_vec());
        mesh.st_indices = Some(corners.clone());
    }
    Welded {
        mesh,
        vertex_map,
        face_map,
        corners,
    }
}

/// The object with its primitive as a subdivision cage (a polygon mesh is welded; others are
/// kept), or `None` when nothing of it is left. A deformation follows the weld: each cage
/// vertex takes the points of the first mesh vertex welded into it (welding is decided on the
/// mesh's own points), and normals are dropped, as the cage's surface has its own. Vertex
/// colours become face-varying, as st does.
pub fn to_cage(object: Object, warnings: &mut Vec<String>) -> Option<Object> {
    let Primitive::PolygonMesh {
        points,
        face_vertex_counts,
        face_vertex_indices,
        st,
        colors,
        ..
    } = &object.primitive
    else {
        return Some(object);
    };
    let mut w = cage_from_polygons(
        points,
        face_vertex_counts,
        face_vertex_indices,
        st.as_deref(),
        warnings,
    );
    if let Some(c) = colors.as_ref().filter(|c| c.len() == points.len()) {
        w.mesh.colors = Some(c.clone());
        w.mesh.color_indices = Some(std::mem::take(&mut w.corners));
    }
    if w.mesh.face_vertex_counts.is_empty() {
        return None;
    }
    let mut source = vec![0usize; w.mesh.points.len()];
    for (v, &k) in w.vertex_map.iter().enumerate().rev() {
        source[k as usize] = v;
    }
    let deformation = object
        .deformation
        .into_iter()
        .map(|s| TimeSample {
            time: s.time,
            value: Deformation {
                // A list too short to map (an unchecked description) is left for the
                // renderer's check to report.
                points: source
                    .iter()
                    .map(|&v| s.value.points.get(v).copied())
                    .collect::<Option<_>>()
                    .unwrap_or(s.value.points),
                normals: None,
            },
        })
        .collect();
    Some(Object {
        primitive: Primitive::SubdivisionMesh(w.mesh),
        deformation,
        ..object
    })
}

/// The cage of a subdivision mesh as a polygon mesh (for `Subdivision::Off`), its st (per
/// vertex, face-varying or indexed) kept, and its colours where they are one per point (a
/// polygon mesh has no face-varying colours; others are dropped with a warning).
fn to_polygons(mesh: SubdivisionMesh, warnings: &mut Vec<String>) -> Primitive {
    let per_point = mesh.color_indices.is_none()
        && mesh
            .colors
            .as_ref()
            .is_some_and(|c| c.len() == mesh.points.len());
    if mesh.colors.is_some() && !per_point {
        warnings.push("face-varying colours are not carried by the cage's polygons".into());
    }
    Primitive::PolygonMesh {
        points: mesh.points,
        face_vertex_counts: mesh.face_vertex_counts,
        face_vertex_indices: mesh.face_vertex_indices,
        normals: None,
        st: mesh.st,
        st_indices: mesh.st_indices,
        st1: None,
        colors: mesh.colors.filter(|_| per_point),
    }
}

/// Applies the command line's or case's choice to every object of `scene`.
pub fn apply(scene: &mut SceneDescription, policy: Subdivision, warnings: &mut Vec<String>) {
    match policy {
        Subdivision::Auto => {}
        Subdivision::Off => {
            for o in &mut scene.objects {
                if let Primitive::SubdivisionMesh(m) = &mut o.primitive {
                    let mut w = Vec::new();
                    o.primitive = to_polygons(std::mem::take(m), &mut w);
                    warnings.extend(w.into_iter().map(|m| format!("{}: {m}", o.name)));
                }
            }
        }
        Subdivision::CatmullClark => {
            let objects = std::mem::take(&mut scene.objects);
            for o in objects {
                let mut w = Vec::new();
                let name = o.name.clone();
                if let Some(o) = to_cage(o, &mut w) {
                    scene.objects.push(o);
                }
                warnings.extend(w.into_iter().map(|m| format!("{name}: {m}")));
            }
        }
    }
}

/// Whether glTF extras (of a mesh or a node) ask for a Catmull-Clark surface:
/// `{"subdivision": "catmullClark"}`.
pub fn extras_ask(extras: Option<&str>) -> bool {
    extras
        .and_then(|text| serde_json::from_str::<serde_json::Value>(text).ok())
        .is_some_and(|v| v.get("subdivision").and_then(|s| s.as_str()) == Some("catmullClark"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welding_joins_split_vertices_and_keeps_st_face_varying() {
        // Two quads sharing an edge whose vertices were split for different st.
        let points = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ];
        let st: Vec<[f32; 2]> = (0..8).map(|i| [i as f32, 0.0]).collect();
        let mut warnings = Vec::new();
        let w = cage_from_polygons(
            &points,
            &[4, 4],
            &[0, 1, 2, 3, 4, 5, 6, 7],
            Some(&st),
            &mut warnings,
        );
        assert_eq!(w.mesh.points.len(), 6);
        assert_eq!(w.mesh.face_vertex_indices, vec![0, 1, 2, 3, 1, 4, 5, 2]);
        assert_eq!(w.mesh.st_indices, Some(vec![0, 1, 2, 3, 4, 5, 6, 7]));
        assert!(warnings.is_empty());
    }

    #[test]
    fn degenerate_faces_are_dropped_with_a_warning() {
        let points = [Vec3::ZERO, Vec3::X, Vec3::X, Vec3::Y];
        let mut warnings = Vec::new();
        let w = cage_from_polygons(&points, &[3, 3], &[0, 1, 2, 0, 1, 3], None, &mut warnings);
        assert_eq!(w.mesh.face_vertex_counts, vec![3]);
        assert_eq!(w.face_map, vec![None, Some(0)]);
        assert_eq!(warnings.len(), 1);
    }

    #[test]
    fn a_deformation_follows_the_weld_and_loses_its_normals() {
        // A quad split into two triangles whose shared corners are duplicated, moving up.
        let points = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X, Vec3::ONE, Vec3::Y];
        let lifted = |z: f32| TimeSample {
            time: z,
            value: Deformation {
                points: points.iter().map(|p| *p + z * Vec3::Z).collect(),
                normals: Some(vec![Vec3::Z; 6]),
            },
        };
        let object = Object {
            name: "quad".into(),
            material: None,
            object_to_world: crate::scene::static_samples(glam::Mat4::IDENTITY),
            primitive: Primitive::PolygonMesh {
                points: points.clone(),
                face_vertex_counts: vec![3, 3],
                face_vertex_indices: vec![0, 1, 2, 3, 4, 5],
                normals: None,
                st: None,
                st_indices: None,
                st1: None,
                colors: None,
            },
            deformation: vec![lifted(0.0), lifted(1.0)],
        };
        let cage = to_cage(object, &mut Vec::new()).expect("a cage");
        let Primitive::SubdivisionMesh(mesh) = &cage.primitive else {
            panic!("not a cage")
        };
        assert_eq!(mesh.points.len(), 4);
        for s in &cage.deformation {
            assert_eq!(s.value.normals, None);
            let want: Vec<Vec3> = mesh.points.iter().map(|p| *p + s.time * Vec3::Z).collect();
            assert_eq!(s.value.points, want);
        }
        crate::scene::deformation::check(&cage.primitive, &cage.deformation).unwrap();
    }

    #[test]
    fn extras_are_read() {
        assert!(extras_ask(Some(r#"{"subdivision": "catmullClark"}"#)));
        assert!(!extras_ask(Some(r#"{"subdivision": "loop"}"#)));
        assert!(!extras_ask(None));
    }
}
