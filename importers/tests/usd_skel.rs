//! UsdSkel in the USD converter (`tools/usd_skin.py`): skinned meshes posed at each motion key
//! inside the shutter are the points (and normals) usd-core's own UsdSkel gives at those
//! times. The ground truth is `UsdSkel.BakeSkinning` run on the stage by the same Python (a
//! path through UsdSkel separate from the converter's `SkinningQuery.ComputeSkinnedPoints`
//! and `BlendShapeQuery` calls: it bakes blend shapes, LBS points and normals into the
//! meshes), read back in world space. Needs the README's `.venv-usd` (or `REYES_PYTHON`).

mod common;

use glam::{Mat3, Mat4, Vec3};
use reyes_importers::scene::{Primitive, SceneDescription};
use reyes_importers::usd::{convert, python, UsdOptions};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The skinned column of the `usd-skinned-motion-blur` case: the tip joint turns 15° a frame
/// and a blend shape lengthens the top 0.4 × 0.125 a frame; flat face-varying normals (Y-up,
/// metres).
fn bending_column() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/cases/scenes/usd-skinned-bend.usda")
}

/// Bakes the stage's skinning over the time codes asked for (every authored frame between the
/// first and the last) into its session layer and prints, per time code, the mesh's points per
/// face-vertex and its normals in USD world space (normals by the inverse transpose,
/// normalised).
const BAKED: &str = r#"
import json, sys
import numpy as np
from pxr import Gf, Usd, UsdGeom, UsdSkel
path, mesh_path = sys.argv[1], sys.argv[2]
stage = Usd.Stage.Open(path)
mesh = UsdGeom.Mesh(stage.GetPrimAtPath(mesh_path))
codes = [float(c) for c in sys.argv[3:]]
stage.SetEditTarget(stage.GetSessionLayer())
assert UsdSkel.BakeSkinning(stage.Traverse(), Gf.Interval(min(codes), max(codes)))
out = {}
for code in codes:
    t = Usd.TimeCode(code)
    m = np.array(UsdGeom.Xformable(mesh).ComputeLocalToWorldTransform(t), float)
    p = np.c_[np.array(mesh.GetPointsAttr().Get(t), float), np.ones(len(mesh.GetPointsAttr().Get(t)))] @ m
    fvi = np.array(mesh.GetFaceVertexIndicesAttr().Get(t))
    n = mesh.GetNormalsAttr().Get(t)
    if n:
        n = np.array(n, float) @ np.linalg.inv(m[:3, :3]).T
        n = (n / np.linalg.norm(n, axis=1, keepdims=True)).tolist()
    out[str(code)] = {"face_vertex_points": p[fvi, :3].tolist(), "normals": n or None}
print(json.dumps(out))
"#;

/// usd-core's baked pose of `mesh` at each code, as world-space JSON (see [`BAKED`]).
fn baked(stage: &Path, mesh: &str, codes: &[f64]) -> Value {
    let out = Command::new(python())
        .arg("-c")
        .arg(BAKED)
        .arg(stage)
        .arg(mesh)
        .args(codes.iter().map(|c| format!("{c:?}")))
        .output()
        .expect("the USD venv's Python runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn vec3s(value: &Value) -> Vec<Vec3> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let c: Vec<f32> = p
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap() as f32)
                .collect();
            Vec3::new(c[0], c[1], c[2])
        })
        .collect()
}

/// The stage converted with `options`: its scene as the renderer reads it.
fn converted(stage: &Path, options: &UsdOptions) -> SceneDescription {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("scene.json");
    let report = convert(stage, &out, options)
        .unwrap_or_else(|e| panic!("{} does not convert: {e}", stage.display()));
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
    reyes_importers::load_scene(&out).unwrap()
}

/// USD world (Y-up, metres: the column's stage) to the scene's world is the identity, so the
/// converted points, placed by the object's transform, must be usd-core's.
fn assert_close(what: &str, ours: &[Vec3], theirs: &[Vec3], tolerance: f32) {
    assert_eq!(ours.len(), theirs.len(), "{what}: counts");
    let worst = ours
        .iter()
        .zip(theirs)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0f32, f32::max);
    assert!(worst <= tolerance, "{what}: off by up to {worst}");
}

#[test]
fn skinned_points_and_normals_inside_the_shutter_are_usd_skels_pose_at_each_key() {
    let stage = bending_column();
    // Frame 5 with the shutter a frame either side: keys at time codes 4, 5 and 6 (the
    // shutter's ends and the authored sample between), tip angles 45°, 60° and 75°. The
    // face-varying normals give each face-vertex its own point, in the file's order.
    let scene = converted(
        &stage,
        &UsdOptions {
            frame: Some(5.0),
            shutter: Some([-1.0, 1.0]),
            ..Default::default()
        },
    );
    let codes = [4.0, 5.0, 6.0];
    let truth = baked(&stage, "/World/Rig/Column", &codes);
    assert_eq!(scene.objects.len(), 1);
    let object = &scene.objects[0];
    assert_eq!(
        object.object_to_world.len(),
        1,
        "the skeleton does not move"
    );
    let to_world: Mat4 = object.object_to_world[0].value;
    let normal_to_world = Mat3::from_mat4(to_world).inverse().transpose();
    assert_eq!(object.deformation.len(), 3);
    let mut corners = Vec::new();
    for (key, code) in object.deformation.iter().zip(codes) {
        assert!((key.time as f64 - code / 24.0).abs() < 1e-6, "{}", key.time);
        let sample = &truth[format!("{code:?}")];
        let points: Vec<Vec3> = key
            .value
            .points
            .iter()
            .map(|p| to_world.transform_point3(*p))
            .collect();
        assert_close(
            &format!("points at {code}"),
            &points,
            &vec3s(&sample["face_vertex_points"]),
            1e-5,
        );
        let normals: Vec<Vec3> = key
            .value
            .normals
            .as_ref()
            .expect("skinned normals in every key")
            .iter()
            .map(|n| (normal_to_world * *n).normalize())
            .collect();
        assert_close(
            &format!("normals at {code}"),
            &normals,
            &vec3s(&sample["normals"]),
            1e-4,
        );
        corners.push(points[points.len() - 1]);
    }
    // The pose really changes between keys (a top corner swings by about 0.3 m a frame), so
    // matching at every key is matching the motion, not a still mesh.
    assert!((corners[0] - corners[1]).length() > 0.2 && (corners[1] - corners[2]).length() > 0.2);
}

#[test]
fn skinned_assets_convert_to_usd_skels_rest_pose_in_metres() {
    let Some(assets) = common::shared("assets") else {
        return;
    };
    // skintest.usda: Z-up centimetres, the skeleton under a translated SkelRoot and the mesh
    // under a counter-translated Xform, posed by its restTransforms; blendshape.usda: a cube
    // whose blend shape's animated weight is 0. Still stages: the frame's pose alone.
    for (file, mesh) in [
        ("skintest.usda", "/root/Armature/Grid/Grid"),
        ("skintest.usdc", "/root/Armature/Grid/Grid"),
        ("blendshape.usda", "/root/Cube/Cube"),
    ] {
        let stage = assets.join("usd/tinyusdz/models").join(file);
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("scene.json");
        convert(&stage, &out, &UsdOptions::default()).unwrap();
        let scene = reyes_importers::load_scene(&out).unwrap();
        let object = scene
            .objects
            .iter()
            .find(|o| o.name == mesh)
            .unwrap_or_else(|| panic!("{file}: no object {mesh}"));
        assert!(object.deformation.is_empty(), "{file}: nothing moves");
        let truth = baked(&stage, mesh, &[1.0]);
        let to_world = object.object_to_world[0].value;
        let Primitive::PolygonMesh {
            points,
            face_vertex_indices,
            ..
        } = &object.primitive
        else {
            panic!("{file}: not a polygon mesh");
        };
        // Face-varying normals (both files) unweld the points: one per face-vertex, in the
        // file's face-vertex order.
        let ours: Vec<Vec3> = face_vertex_indices
            .iter()
            .map(|&i| to_world.transform_point3(points[i as usize]))
            .collect();
        // USD world (Z-up, cm) to the scene's (Y-up, m): (x, y, z) -> (x, z, -y) / 100.
        let theirs: Vec<Vec3> = vec3s(&truth["1.0"]["face_vertex_points"])
            .into_iter()
            .map(|p| Vec3::new(p.x, p.z, -p.y) * 0.01)
            .collect();
        assert_close(file, &ours, &theirs, 1e-6);
    }
}

#[test]
fn a_skin_usd_skel_cannot_pose_is_a_warning_naming_the_prim_and_the_mesh_stays_at_rest() {
    // The column with a joint index past its skeleton's two joints.
    let text = std::fs::read_to_string(bending_column()).unwrap();
    let broken = text.replacen(
        "int[] primvars:skel:jointIndices = [0, 1,",
        "int[] primvars:skel:jointIndices = [0, 7,",
        1,
    );
    assert_ne!(broken, text);
    let dir = tempfile::tempdir().unwrap();
    let stage = dir.path().join("broken.usda");
    std::fs::write(&stage, broken).unwrap();
    let out = dir.path().join("scene.json");
    let options = UsdOptions {
        frame: Some(5.0),
        shutter: Some([-0.5, 0.5]),
        ..Default::default()
    };
    let report = convert(&stage, &out, &options).unwrap();
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.starts_with("/World/Rig/Column: UsdSkel cannot skin")),
        "{:?}",
        report.warnings
    );
    let scene = reyes_importers::load_scene(&out).unwrap();
    let object = &scene.objects[0];
    assert!(object.deformation.is_empty());
    // At rest the column is upright: no point leaves x, z in [-0.2, 0.2].
    let Primitive::PolygonMesh { points, .. } = &object.primitive else {
        panic!("a polygon mesh");
    };
    assert!(points
        .iter()
        .all(|p| p.x.abs() <= 0.2 + 1e-6 && p.z.abs() <= 0.2 + 1e-6));
}
