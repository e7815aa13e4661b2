//! Subdivision meshes in the readers: the native `subdivision_mesh` primitive and its errors,
//! OBJ `t` tags and glTF extras turning meshes into cages, and the `Subdivision` choice.

mod common;

use reyes_importers::scene::{
    FaceVaryingInterpolation, InterpolateBoundary, Primitive, SubdivisionMesh,
};
use reyes_importers::subdivision::Subdivision;
use reyes_importers::{load_scene_str, load_scene_with, LoadOptions};
use std::path::{Path, PathBuf};

const FILE: &str = "scenes/x.json";

fn with_primitive(primitive: &str) -> String {
    format!(r#"{{"format": "reyes-scene/1", "objects": [{{"primitive": {primitive}}}]}}"#)
}

const CUBE: &str = r#""points": [[-1,-1,1],[1,-1,1],[-1,1,1],[1,1,1],[-1,1,-1],[1,1,-1],[-1,-1,-1],[1,-1,-1]],
    "face_vertex_counts": [4,4,4,4,4,4],
    "face_vertex_indices": [0,1,3,2, 2,3,5,4, 4,5,7,6, 6,7,1,0, 1,7,5,3, 6,0,2,4]"#;

fn mesh(extra: &str) -> Result<SubdivisionMesh, String> {
    let json = with_primitive(&format!(r#"{{"type": "subdivision_mesh", {CUBE}{extra}}}"#));
    let scene = load_scene_str(&json, Path::new(FILE)).map_err(|e| e.to_string())?;
    match &scene.objects[0].primitive {
        Primitive::SubdivisionMesh(m) => Ok(m.clone()),
        other => panic!("{}", other.type_name()),
    }
}

#[test]
fn native_subdivision_mesh_reads_every_field() {
    let m = mesh(
        r#", "crease_indices": [0,1,3, 4,5], "crease_lengths": [3, 2],
        "crease_sharpnesses": [2.5, 10], "corner_indices": [6], "corner_sharpnesses": [3],
        "hole_indices": [2], "interpolate_boundary": "edge-only",
        "face_varying_linear_interpolation": "all",
        "st": [[0,0],[1,0],[0,1],[1,1]], "st_indices": [0,1,3,2, 0,1,3,2, 0,1,3,2, 0,1,3,2, 0,1,3,2, 0,1,3,2]"#,
    )
    .unwrap();
    // One sharpness per chain, spread over its edges.
    assert_eq!(
        m.creases,
        vec![([0, 1], 2.5), ([1, 3], 2.5), ([4, 5], 10.0)]
    );
    assert_eq!(m.corners, vec![(6, 3.0)]);
    assert_eq!(m.holes, vec![2]);
    assert_eq!(m.interpolate_boundary, InterpolateBoundary::EdgeOnly);
    assert_eq!(m.face_varying_interpolation, FaceVaryingInterpolation::All);
    assert_eq!(m.st_indices.as_ref().map(Vec::len), Some(24));
    // Colours laid out as st: per face (indexed by face), per point, per face-vertex.
    let m = mesh(
        r#", "colors": [[1,0,0],[0,1,0,0.5],[0,0,1],[1,1,0],[0,1,1],[1,0,1]],
        "color_indices": [0,0,0,0, 1,1,1,1, 2,2,2,2, 3,3,3,3, 4,4,4,4, 5,5,5,5]"#,
    )
    .unwrap();
    assert_eq!(
        m.colors.as_ref().unwrap()[1],
        glam::Vec4::new(0.0, 1.0, 0.0, 0.5)
    );
    assert_eq!(m.color_indices.as_ref().unwrap()[5], 1);
    let per_point = mesh(&format!(r#", "colors": [{}]"#, ["[1,1,1]"; 8].join(","))).unwrap();
    assert_eq!(per_point.colors.map(|c| c.len()), Some(8));
    assert_eq!(per_point.color_indices, None);
    // One sharpness per edge.
    let m =
        mesh(r#", "crease_indices": [0,1,3], "crease_lengths": [3], "crease_sharpnesses": [1, 2]"#)
            .unwrap();
    assert_eq!(m.creases, vec![([0, 1], 1.0), ([1, 3], 2.0)]);
    // Defaults as USD's.
    let m = mesh("").unwrap();
    assert_eq!(m.interpolate_boundary, InterpolateBoundary::EdgeAndCorner);
    assert_eq!(
        m.face_varying_interpolation,
        FaceVaryingInterpolation::CornersPlus1
    );
}

#[test]
fn native_subdivision_mesh_errors_name_the_field() {
    for (extra, want) in [
        (
            r#", "crease_indices": [0,1], "crease_lengths": [3], "crease_sharpnesses": [1]"#,
            "crease_lengths",
        ),
        (
            r#", "crease_indices": [0], "crease_lengths": [1], "crease_sharpnesses": [1]"#,
            "at least 2",
        ),
        (
            r#", "crease_indices": [0,9], "crease_lengths": [2], "crease_sharpnesses": [1]"#,
            "out of range",
        ),
        (
            r#", "crease_indices": [0,1], "crease_lengths": [2], "crease_sharpnesses": [-1]"#,
            "≥ 0",
        ),
        (
            r#", "crease_indices": [0,1], "crease_lengths": [2], "crease_sharpnesses": [1, 2, 3]"#,
            "per chain",
        ),
        (r#", "crease_indices": [0,1]"#, "crease_sharpnesses"),
        (
            r#", "corner_indices": [0, 1], "corner_sharpnesses": [1]"#,
            "per corner",
        ),
        (r#", "hole_indices": [6]"#, "hole_indices"),
        (
            r#", "interpolate_boundary": "sharp""#,
            "interpolate_boundary",
        ),
        (
            r#", "face_varying_linear_interpolation": "linear""#,
            "face_varying_linear_interpolation",
        ),
        (r#", "st": [[0,0]]"#, "st"),
        (r#", "st": [[0,0]], "st_indices": [0]"#, "st_indices"),
        (r#", "st_indices": [0]"#, "st_indices"),
        (
            r#", "colors": [[0,0,0]]"#,
            "one colour per point (8) or per face-vertex (24)",
        ),
        (
            r#", "colors": [[0,0,0]], "color_indices": [1]"#,
            "color_indices",
        ),
        (
            r#", "color_indices": [0]"#,
            "`color_indices` needs `colors`",
        ),
        (
            r#", "colors": [[0,0,-1]], "color_indices": [0,0,0,0, 0,0,0,0, 0,0,0,0, 0,0,0,0, 0,0,0,0, 0,0,0,0]"#,
            "colors[0]",
        ),
        (r#", "normals": [[0,0,1]]"#, "normals"),
        (r#", "crease_sharpnesses": [1e40]"#, "finite"),
    ] {
        let e = mesh(extra).expect_err(extra);
        assert!(e.starts_with("scenes/x.json: "), "{e}");
        assert!(e.contains(want), "`{want}` not in: {e}");
    }
}

fn cages() -> PathBuf {
    common::shared_path("assets/obj/opensubdiv/control_cages")
}

fn first_cage(path: &Path, subdivision: Subdivision) -> Primitive {
    let options = LoadOptions {
        subdivision,
        ..Default::default()
    };
    let (scene, _) = load_scene_with(path, &options).unwrap_or_else(|e| panic!("{e}"));
    scene.objects[0].primitive.clone()
}

#[test]
fn obj_tags_make_cages_with_the_files_creases_corners_and_holes() {
    if common::shared("assets").is_none() {
        return;
    }
    // catmark_cube_creases1: semi-sharp creases on a cube.
    let path = cages().join("catmark_cube_creases1.obj");
    let Primitive::SubdivisionMesh(m) = first_cage(&path, Subdivision::Auto) else {
        panic!("tags make a subdivision mesh");
    };
    assert_eq!(m.points.len(), 8);
    assert_eq!(m.face_vertex_counts.len(), 6);
    let text = std::fs::read_to_string(&path).unwrap();
    let crease_edges: usize = text
        .lines()
        .filter(|l| l.starts_with("t crease"))
        .map(|l| {
            l.split_whitespace()
                .nth(2)
                .unwrap()
                .split('/')
                .next()
                .unwrap()
                .parse::<usize>()
                .unwrap()
                / 2
        })
        .sum();
    assert_eq!(m.creases.len(), crease_edges);
    // Tag vertex indices are the file's; the cage's points are those positions.
    let positions: Vec<[f32; 3]> = text
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|r| {
            let c: Vec<f32> = r.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [c[0], c[1], c[2]]
        })
        .collect();
    let first = text.lines().find(|l| l.starts_with("t crease")).unwrap();
    let ints: Vec<usize> = first
        .split_whitespace()
        .skip(3)
        .take(2)
        .map(|x| x.parse().unwrap())
        .collect();
    let [a, b] = m.creases[0].0;
    assert_eq!(m.points[a as usize].to_array(), positions[ints[0]]);
    assert_eq!(m.points[b as usize].to_array(), positions[ints[1]]);
    assert_eq!(m.interpolate_boundary, InterpolateBoundary::EdgeOnly);

    // Holes, and the boundary rules in OpenSubdiv's numbering (1 edge-and-corner, 2 edge-only).
    let Primitive::SubdivisionMesh(m) =
        first_cage(&cages().join("catmark_hole_test1.obj"), Subdivision::Auto)
    else {
        panic!();
    };
    assert!(!m.holes.is_empty());
    let Primitive::SubdivisionMesh(m) =
        first_cage(&cages().join("catmark_edgeonly.obj"), Subdivision::Auto)
    else {
        panic!();
    };
    assert_eq!(m.interpolate_boundary, InterpolateBoundary::EdgeOnly);
    let corner = cages().join("catmark_edgecorner.obj");
    let Primitive::SubdivisionMesh(m) = first_cage(&corner, Subdivision::Auto) else {
        panic!();
    };
    assert_eq!(m.interpolate_boundary, InterpolateBoundary::EdgeAndCorner);

    // A cage without tags stays polygons unless asked; "off" turns tagged cages into polygons.
    let plain = cages().join("catmark_cube.obj");
    assert!(matches!(
        first_cage(&plain, Subdivision::Auto),
        Primitive::PolygonMesh { .. }
    ));
    assert!(matches!(
        first_cage(&plain, Subdivision::CatmullClark),
        Primitive::SubdivisionMesh(_)
    ));
    assert!(matches!(
        first_cage(&path, Subdivision::Off),
        Primitive::PolygonMesh { .. }
    ));
}

#[test]
fn gltf_extras_ask_for_subdivision() {
    let dir = tempfile::tempdir().unwrap();
    // One quad (two triangles) whose mesh extras ask for Catmull-Clark.
    let positions: Vec<f32> = vec![0., 0., 0., 1., 0., 0., 1., 1., 0., 0., 1., 0.];
    let indices: Vec<u16> = vec![0, 1, 2, 0, 2, 3];
    let mut bytes: Vec<u8> = positions.iter().flat_map(|f| f.to_le_bytes()).collect();
    bytes.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    std::fs::write(dir.path().join("quad.bin"), &bytes).unwrap();
    let gltf = |mesh_extras: &str, node_extras: &str| {
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
            "nodes": [{{"mesh": 0 {node_extras}}}],
            "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}] {mesh_extras}}}],
            "buffers": [{{"uri": "quad.bin", "byteLength": 60}}],
            "bufferViews": [{{"buffer": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 12}}],
            "accessors": [
              {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
              {{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#
        )
    };
    let ask = r#", "extras": {"subdivision": "catmullClark"}"#;
    for (mesh_extras, node_extras, want) in [("", "", false), (ask, "", true), ("", ask, true)] {
        let path = dir.path().join("quad.gltf");
        std::fs::write(&path, gltf(mesh_extras, node_extras)).unwrap();
        let p = first_cage(&path, Subdivision::Auto);
        assert_eq!(
            matches!(p, Primitive::SubdivisionMesh(_)),
            want,
            "{mesh_extras} {node_extras}"
        );
        if let Primitive::SubdivisionMesh(m) = p {
            assert_eq!(m.points.len(), 4);
            assert_eq!(m.face_vertex_counts, vec![3, 3]);
        }
    }
}
