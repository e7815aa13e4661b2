//! The USD converter (`tools/usd2reyes.py` through `reyes_importers::usd::convert`), checked
//! on its JSON output: every USD asset converts or names the failing prim; subdivision tags,
//! units, axes, time samples, cameras, lights, materials and instancing come through with the
//! values the files hold. Needs the README's `.venv-usd` (or `REYES_PYTHON`).

mod common;

use reyes_importers::usd::{convert, UsdOptions};
use reyes_importers::ImportError;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn assets() -> PathBuf {
    common::shared_path("assets/usd")
}

/// A converted scene: its JSON and the folder its buffers are in.
struct Converted {
    json: Value,
    dir: tempfile::TempDir,
    report: reyes_importers::usd::StageReport,
}

fn convert_with(path: &Path, options: &UsdOptions) -> Converted {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("scene.json");
    let report = convert(path, &out, options)
        .unwrap_or_else(|e| panic!("{} does not convert: {e}", path.display()));
    let json = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    Converted { json, dir, report }
}

/// The stage at `path` converted at time code `frame` with the shutter `shutter` (time codes
/// from it).
fn convert_at(path: &Path, frame: f64, shutter: [f64; 2]) -> Converted {
    convert_with(
        path,
        &UsdOptions {
            frame: Some(frame),
            shutter: Some(shutter),
            ..Default::default()
        },
    )
}

fn converted(relative: &str) -> Converted {
    convert_with(&assets().join(relative), &UsdOptions::default())
}

impl Converted {
    fn object(&self, name: &str) -> &Value {
        self.json["objects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["name"] == name)
            .unwrap_or_else(|| panic!("no object {name}"))
    }

    /// The little-endian 4-byte words of a buffer reference whose elements are `per` words.
    fn words(&self, reference: &Value, per: usize) -> Vec<[u8; 4]> {
        let bytes = std::fs::read(self.dir.path().join(reference["buffer"].as_str().unwrap()))
            .expect("the buffer file");
        let start = reference["byte_offset"].as_u64().unwrap() as usize;
        let count = reference["count"].as_u64().unwrap() as usize;
        bytes[start..start + 4 * count * per]
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect()
    }

    fn u32s(&self, reference: &Value) -> Vec<u32> {
        self.words(reference, 1)
            .into_iter()
            .map(u32::from_le_bytes)
            .collect()
    }

    fn f32s(&self, reference: &Value) -> Vec<f32> {
        self.floats(reference, 1)
    }

    /// A vec3 array as flat floats.
    fn vec3s(&self, reference: &Value) -> Vec<f32> {
        self.floats(reference, 3)
    }

    fn floats(&self, reference: &Value, per: usize) -> Vec<f32> {
        self.words(reference, per)
            .into_iter()
            .map(f32::from_le_bytes)
            .collect()
    }
}

/// The numbers of `name = [ ... ]` in a .usda file's text, tuples flattened (ground truth
/// independent of pxr).
fn usda_array(path: &Path, prim: &str, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let at = text
        .find(&format!("\"{prim}\""))
        .unwrap_or_else(|| panic!("no prim {prim}"));
    let rest = &text[at..];
    let start = rest.find(&format!("{name} = [")).unwrap() + name.len() + 4;
    let end = start + rest[start..].find(']').unwrap();
    rest[start..end]
        .split(',')
        .map(|s| s.trim().trim_matches(['(', ')']).parse().unwrap())
        .collect()
}

fn matrix(object: &Value) -> Vec<f64> {
    object["transform"]["matrix"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn every_usd_asset_converts_or_names_the_prim() {
    if common::shared("assets").is_none() {
        return;
    }
    let mut files = Vec::new();
    let mut stack = vec![assets()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if reyes_importers::usd::is_usd(&path) {
                files.push(path);
            }
        }
    }
    files.sort();
    assert!(files.len() >= 70, "found only {} USD files", files.len());
    let dir = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for (i, file) in files.iter().enumerate() {
        let out = dir.path().join(format!("{i}/scene.json"));
        match convert(file, &out, &UsdOptions::default()) {
            Ok(report) => {
                let json: Value =
                    serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
                assert_eq!(json["format"], "reyes-scene/1");
                assert_eq!(
                    json["objects"].as_array().unwrap().len(),
                    report.objects,
                    "{}",
                    file.display()
                );
                for w in &report.warnings {
                    assert!(w.starts_with('/') || w.starts_with("stage"), "{w}");
                }
            }
            Err(ImportError::Invalid { location, .. }) if location.starts_with('/') => {
                failures.push(file.clone())
            }
            Err(e) => panic!("{}: an error that names no prim: {e}", file.display()),
        }
    }
    // Every asset converts today; a regression that makes one fail must at least name its prim.
    assert!(failures.is_empty(), "failed: {failures:?}");
}

#[test]
fn subdivision_tags_keep_their_values() {
    if common::shared("assets").is_none() {
        return;
    }
    let c = converted("openusd/usdImagingGL-testenv/testUsdImagingGLBasicDrawing/subdivTags.usda");
    let cube2 = &c.object("/Geom/xform2/cube2")["primitive"];
    assert_eq!(cube2["type"], "subdivision_mesh");
    assert_eq!(c.u32s(&cube2["crease_indices"]), [0, 1, 1, 2, 2, 3, 3, 0]);
    assert_eq!(c.u32s(&cube2["crease_lengths"]), [2, 2, 2, 2]);
    assert_eq!(c.f32s(&cube2["crease_sharpnesses"]), [2.0, 2.0, 5.0, 5.0]);
    let cube3 = &c.object("/Geom/xform3/cube3")["primitive"];
    assert_eq!(c.u32s(&cube3["corner_indices"]), [0, 1, 2, 3]);
    assert_eq!(c.f32s(&cube3["corner_sharpnesses"]), [5.0, 5.0, 3.0, 3.0]);
    assert!(cube3.get("crease_indices").is_none());
    let cube1 = &c.object("/Geom/xform1/cube1")["primitive"];
    assert_eq!(c.u32s(&cube1["face_vertex_counts"]), [4; 6]);
    assert_eq!(cube1["points"]["count"], 8);

    // A production mesh: every crease chain and sharpness as the file has them.
    let file = assets().join("openusd/usdcompress-testenv/testCreases/MeshWithCreases.usda");
    let c = convert_with(&file, &UsdOptions::default());
    let mesh = &c.object("/xform/bottomPanel")["primitive"];
    let as_u32 = |v: Vec<f64>| v.into_iter().map(|x| x as u32).collect::<Vec<_>>();
    let lengths = as_u32(usda_array(&file, "bottomPanel", "creaseLengths"));
    assert!(lengths.len() > 50);
    assert_eq!(c.u32s(&mesh["crease_lengths"]), lengths);
    assert_eq!(
        c.u32s(&mesh["crease_indices"]),
        as_u32(usda_array(&file, "bottomPanel", "creaseIndices"))
    );
    let sharp: Vec<f32> = usda_array(&file, "bottomPanel", "creaseSharpnesses")
        .into_iter()
        .map(|x| x as f32)
        .collect();
    assert_eq!(c.f32s(&mesh["crease_sharpnesses"]), sharp);
    assert!(
        mesh.get("interpolate_boundary").is_none(),
        "edgeAndCorner is the default"
    );

    let holes = converted("openusd/usdImagingGL-testenv/testUsdImagingGLHoleFaces/holeFaces.usda");
    assert_eq!(c_u32(&holes, "/pPlane1", "hole_indices"), [1]);
    assert_eq!(c_u32(&holes, "/pPlane2", "hole_indices"), [2]);
}

fn c_u32(c: &Converted, object: &str, field: &str) -> Vec<u32> {
    c.u32s(&c.object(object)["primitive"][field])
}

#[test]
fn left_handed_meshes_flip_their_winding() {
    if common::shared("assets").is_none() {
        return;
    }
    let file = assets()
        .join("openusd/usdImagingGL-testenv/testUsdImagingGLSubdivisionOsd3/lefthandedMesh.usda");
    let c = convert_with(&file, &UsdOptions::default());
    let authored: Vec<u32> = usda_array(&file, "bottomPanel", "faceVertexIndices")
        .into_iter()
        .map(|x| x as u32)
        .collect();
    let counts = c.u32s(&c.json["objects"][0]["primitive"]["face_vertex_counts"]);
    let written = c.u32s(&c.json["objects"][0]["primitive"]["face_vertex_indices"]);
    assert_eq!(written.len(), authored.len());
    let mut start = 0;
    for n in counts {
        let n = n as usize;
        let face = &authored[start..start + n];
        // Corner j becomes corner (n − j) mod n: the first vertex stays, the rest reverse.
        let flipped: Vec<u32> = (0..n).map(|j| face[(n - j) % n]).collect();
        assert_eq!(&written[start..start + n], &flipped[..]);
        start += n;
    }
}

#[test]
fn subdivision_schemes_choose_the_primitive() {
    if common::shared("assets").is_none() {
        return;
    }
    let meshes = "usd-wg-assets/test_assets/schemaTests/usdGeom/meshes";
    for (file, expected, warned) in [
        (
            "subdiv_catmullClark/subdiv_catmullClark.usda",
            "subdivision_mesh",
            false,
        ),
        ("quad_mesh/quads.usda", "subdivision_mesh", false), // untagged: catmullClark
        (
            "subdiv_bilinear/subdiv_bilinear.usda",
            "polygon_mesh",
            false,
        ),
        ("subdiv_none/subdiv_none.usda", "polygon_mesh", false),
        (
            "subdiv_loop_triangles/subdiv_loop_triangles.usda",
            "polygon_mesh",
            true,
        ),
    ] {
        let c = converted(&format!("{meshes}/{file}"));
        let objects = c.json["objects"].as_array().unwrap();
        assert!(!objects.is_empty(), "{file}");
        for o in objects {
            assert_eq!(o["primitive"]["type"], expected, "{file}");
        }
        let loop_warning = c.report.warnings.iter().any(|w| w.contains("loop"));
        assert_eq!(loop_warning, warned, "{file}: {:?}", c.report.warnings);
    }
}

#[test]
fn z_up_centimetre_stages_land_upright_in_metres() {
    if common::shared("assets").is_none() {
        return;
    }
    // subdivTags.usda: upAxis Z, metersPerUnit unauthored (0.01); xform2 translates by (3, 0, 0).
    let c = converted("openusd/usdImagingGL-testenv/testUsdImagingGLBasicDrawing/subdivTags.usda");
    assert_eq!(c.report.up_axis, "Z");
    assert!(!c.report.meters_per_unit_authored);
    assert_eq!(c.report.meters_per_unit, 0.01);
    let m = matrix(c.object("/Geom/xform2/cube2"));
    // Column-major: USD x stays x, USD z becomes +Y, USD y becomes −Z, all × 0.01.
    let expected = [
        0.01, 0.0, 0.0, 0.0, //
        0.0, 0.0, -0.01, 0.0, //
        0.0, 0.01, 0.0, 0.0, //
        0.03, 0.0, 0.0, 1.0,
    ];
    for (a, b) in m.iter().zip(expected) {
        assert!(close(*a, b), "{m:?}");
    }
    // xform4: xformOpOrder [rotateX 45, translate (0, 0, -3)]: the translation is turned,
    // to USD (0, 3 sin 45°, −3 cos 45°) cm, which is (0, −0.0212, −0.0212) m Y-up.
    let m = matrix(c.object("/Geom/xform4/plane1"));
    let d = 0.03 * std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        close(m[12], 0.0) && close(m[13], -d) && close(m[14], -d),
        "{m:?}"
    );

    // A Y-up centimetre stage: only the scale.
    let c = converted("usd-wg-assets/test_assets/schemaTests/usdGeom/meshes/quad_mesh/quads.usda");
    assert_eq!(c.report.up_axis, "Y");
    let m = matrix(&c.json["objects"][0]);
    assert!(close(m[0], c.report.meters_per_unit) && close(m[5], c.report.meters_per_unit));
    assert!(close(m[6], 0.0) && close(m[9], 0.0));
}

#[test]
fn animated_transforms_equal_the_file_at_chosen_times() {
    if common::shared("assets").is_none() {
        return;
    }
    // translate.timeSamples = {0: (0, 0, 0), 100: (100, 0, 0)}, centimetres, Y-up.
    let file = assets().join("usd-wg-assets/test_assets/_common/animated_cube_translation.usda");
    for (frame, x_cm) in [(0.0, 0.0), (25.0, 25.0), (100.0, 100.0)] {
        let c = convert_with(
            &file,
            &UsdOptions {
                frame: Some(frame),
                ..Default::default()
            },
        );
        assert_eq!(c.report.frame, Some(frame));
        let m = matrix(c.object("/World/animatedCube"));
        assert!(close(m[12], x_cm * 0.01), "frame {frame}: {m:?}");
    }
    // A shutter over the frame samples both ends, at seconds = time code / 24.
    let c = convert_at(&file, 50.0, [0.0, 0.5]);
    let samples = c.object("/World/animatedCube")["transform_samples"]
        .as_array()
        .unwrap()
        .clone();
    assert_eq!(samples.len(), 2);
    let times: Vec<f64> = samples
        .iter()
        .map(|s| s["time"].as_f64().unwrap())
        .collect();
    assert!(
        close(times[0], 50.0 / 24.0) && close(times[1], 50.5 / 24.0),
        "{times:?}"
    );
    let x: Vec<f64> = samples
        .iter()
        .map(|s| s["matrix"][12].as_f64().unwrap())
        .collect();
    assert!(close(x[0], 0.5) && close(x[1], 0.505), "{x:?}");
    assert_eq!(c.json["camera"]["shutter"][0].as_f64(), Some(50.0 / 24.0));
    // The camera does not move: one transform, rigid, in metres.
    let cam = &c.json["camera"];
    let m: Vec<f64> = cam["transform"]["matrix"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(close(m[0], 1.0) && close(m[12], 0.5) && close(m[14], 11.290351765518724));
    assert!(close(cam["focal_length_mm"].as_f64().unwrap(), 218.12926));
    assert!(close(cam["fstop"].as_f64().unwrap(), 5.6));
    assert!(close(cam["focus_distance"].as_f64().unwrap(), 11.290352));
    assert!(close(cam["near"].as_f64().unwrap(), 0.01));

    // The stage's time line is reported.
    let c = converted("openusd/usdrecord-testenv/RecordTest/AnimCube.usda");
    assert_eq!(
        (c.report.start_time_code, c.report.end_time_code),
        (1.0, 10.0)
    );
    assert_eq!(c.report.time_codes_per_second, 24.0);
    // Deforming points without a shutter: posed at the frame asked for, as the file's sample,
    // with no point samples.
    let file = assets().join("openusd/usdrecord-testenv/RecordTest/AnimCube.usda");
    let c = convert_with(
        &file,
        &UsdOptions {
            frame: Some(1.0),
            ..Default::default()
        },
    );
    let primitive = &c.object("/AnimCube/Geom/Cube")["primitive"];
    let points = c.vec3s(&primitive["points"]);
    assert_eq!(&points[..6], &[-0.5, -0.5, 0.5, 0.5, -0.5, 0.5]);
    assert!(primitive.get("point_samples").is_none());
}

#[test]
fn time_sampled_points_and_normals_inside_the_shutter_become_point_samples() {
    let Some(_) = common::shared("assets") else {
        return;
    };
    // Points and face-varying normals sampled at every time code 1 to 10; the normals being
    // face-varying, each face-vertex is its own point (24), in every sample alike.
    let file = assets().join("openusd/usdrecord-testenv/RecordTest/AnimCube.usda");
    let c = convert_at(&file, 2.0, [0.0, 1.5]);
    assert!(c.report.warnings.is_empty(), "{:?}", c.report.warnings);
    let primitive = &c.object("/AnimCube/Geom/Cube")["primitive"];
    let samples = primitive["point_samples"]
        .as_array()
        .expect("point samples");
    // The shutter's ends (time codes 2 and 3.5) and the sample between (3), in seconds.
    let times: Vec<f64> = samples
        .iter()
        .map(|s| s["time"].as_f64().unwrap())
        .collect();
    assert!(
        times.len() == 3
            && close(times[0], 2.0 / 24.0)
            && close(times[1], 3.0 / 24.0)
            && close(times[2], 3.5 / 24.0),
        "{times:?}"
    );
    // At the open, the frame's shape; at 3.5 the file's points interpolated halfway between
    // its samples 3 and 4 (face-vertex 0 is cage point 0).
    assert_eq!(
        c.vec3s(&samples[0]["points"]),
        c.vec3s(&primitive["points"])
    );
    let last = c.vec3s(&samples[2]["points"]);
    let y = 0.5 * (-0.569_247_07 - 0.642_257_6);
    assert!(
        close(last[0] as f64, -0.5) && close(last[1] as f64, y) && close(last[2] as f64, 0.5),
        "{:?}",
        &last[..3]
    );
    for s in samples {
        assert_eq!(s["points"]["count"], 24);
        let normals = c.vec3s(&s["normals"]);
        assert_eq!(normals.len(), 72);
        for n in normals.chunks_exact(3) {
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((len - 1.0).abs() < 1e-3, "{n:?}");
        }
    }
    // The native reader takes them as the object's deformation.
    let scene = reyes_importers::load_scene(&c.dir.path().join("scene.json")).unwrap();
    let d = &scene.objects[0].deformation;
    assert_eq!(d.len(), 3);
    assert!(d.iter().all(|s| s.value.normals.is_some()));
}

#[test]
fn a_deforming_cage_gets_point_samples_and_a_changing_count_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    // A Catmull-Clark quad whose corner 3 rises between time codes 0 and 10, and a mesh whose
    // point count changes (which cannot be blurred).
    let stage = r#"#usda 1.0
(
    upAxis = "Y"
    metersPerUnit = 1
)
def Mesh "cage"
{
    int[] faceVertexCounts = [4]
    int[] faceVertexIndices = [0, 1, 2, 3]
    point3f[] points.timeSamples = {
        0: [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)],
        10: [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 2)],
    }
}
def Mesh "growing"
{
    uniform token subdivisionScheme = "none"
    int[] faceVertexCounts = [3]
    int[] faceVertexIndices = [0, 1, 2]
    point3f[] points.timeSamples = {
        0: [(0, 0, 0), (1, 0, 0), (0, 1, 0)],
        10: [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)],
    }
}
"#;
    let file = dir.path().join("cage.usda");
    std::fs::write(&file, stage).unwrap();
    let c = convert_at(&file, 0.0, [0.0, 10.0]);
    let primitive = &c.object("/cage")["primitive"];
    assert_eq!(primitive["type"], "subdivision_mesh");
    let samples = primitive["point_samples"].as_array().unwrap();
    assert_eq!(samples.len(), 2);
    assert!(samples.iter().all(|s| s.get("normals").is_none()));
    assert_eq!(&c.vec3s(&samples[1]["points"])[9..], &[0.0, 1.0, 2.0]);
    assert!(c.object("/growing")["primitive"]
        .get("point_samples")
        .is_none());
    assert!(
        c.report
            .warnings
            .iter()
            .any(|w| w.starts_with("/growing: ") && w.contains("posed at the frame only")),
        "{:?}",
        c.report.warnings
    );
}

#[test]
fn lights_cameras_and_materials_convert_to_scene_units() {
    if common::shared("assets").is_none() {
        return;
    }
    let c = converted("usd-wg-assets/test_assets/_common/animated_cube_translation.usda");
    let film = &c.json["camera"]["film_back_mm"];
    assert!(close(film[0].as_f64().unwrap(), 24.051996));
    assert!(close(film[1].as_f64().unwrap(), 20.955));
    // The image keeps the aperture's aspect.
    let res = &c.json["options"]["resolution"];
    assert_eq!(res[0], 640);
    assert_eq!(res[1], (640.0f64 * 20.955 / 24.051996).round() as u64);

    let c = converted("openusd/usdImagingGL-testenv/testUsdImagingGLUsdLux/usdLux.usda");
    let lights = c.json["lights"].as_array().unwrap();
    assert!(!lights.is_empty());
    for light in lights {
        assert!(
            ["distant", "point", "spot", "sphere", "rect", "disk", "dome"]
                .contains(&light["type"].as_str().unwrap()),
            "{light}"
        );
    }

    // A textured .usdz: the texture is extracted beside the scene and referenced relatively.
    let c = converted("tinyusdz/models/texture-cat-plane.usdz");
    let material = &c.json["materials"][0];
    let path = material["base_color_texture"]["path"].as_str().unwrap();
    assert!(Path::new(path).is_relative());
    let texture = c.dir.path().join(path);
    assert!(
        std::fs::metadata(&texture).unwrap().len() > 1000,
        "{}",
        texture.display()
    );
    assert_eq!(material["base_color_texture"]["color_space"], "srgb");
    let mesh = &c.json["objects"][0]["primitive"];
    assert!(mesh.get("st").is_some(), "{mesh}");

    // A UsdPrimvarReader on displayColor takes the gprim's colour (Teapot's "Ceramic").
    let c = converted("usd-wg-assets/full_assets/Teapot/Teapot.usd");
    let m = &c.json["materials"][0];
    assert!(m["name"]
        .as_str()
        .unwrap()
        .starts_with("/Teapot/Materials/Ceramic"));
    let base: Vec<f64> = m["base_color"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(base != [0.18, 0.18, 0.18] && base.iter().all(|&x| (0.0..=1.0).contains(&x)));
    assert!(close(m["roughness"].as_f64().unwrap(), 0.125));

    // No material: displayColor is the surface; USD's default is single-sided.
    let c = converted(
        "usd-wg-assets/test_assets/schemaTests/usdGeom/meshes/singleSided/singleSided.usda",
    );
    assert!(c.json["materials"]
        .as_array()
        .unwrap()
        .iter()
        .any(|m| m["double_sided"] == false));
}

#[test]
fn a_mesh_without_normals_or_display_color_is_smooth_and_grey_as_blender_reads_it() {
    if common::shared("assets").is_none() {
        return;
    }
    let c = converted("usd-wg-assets/test_assets/_common/animated_cube_translation.usda");
    let cube = c.object("/World/animatedCube");
    let mesh = &cube["primitive"];
    let points = c.vec3s(&mesh["points"]);
    let normals = c.vec3s(&mesh["normals"]);
    assert_eq!(normals.len(), points.len(), "one normal per point");
    // The cube's corners at ±0.5: each smooth normal is its corner's diagonal, outwards.
    for (p, n) in points.chunks(3).zip(normals.chunks(3)) {
        for axis in 0..3 {
            let want = p[axis].signum() / 3f32.sqrt();
            assert!((n[axis] - want).abs() < 1e-5, "point {p:?}: normal {n:?}");
        }
    }
    let material = &c.json["materials"][0];
    let base: Vec<f64> = material["base_color"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(base, [0.8, 0.8, 0.8], "{material}");
}

#[test]
fn instances_share_their_arrays() {
    if common::shared("assets").is_none() {
        return;
    }
    // 1000 instanceable teapots: one mesh in the buffer, referenced by every object.
    let c = converted("usd-wg-assets/intent-vfx/scenes/teapotScene_layout.usd");
    let objects = c.json["objects"].as_array().unwrap();
    assert!(objects.len() >= 494, "{}", objects.len());
    let first = &objects[0]["primitive"]["points"];
    let shared = objects
        .iter()
        .filter(|o| o["primitive"]["points"] == *first)
        .count();
    assert_eq!(shared, objects.len());
    let distinct: std::collections::HashSet<String> = objects
        .iter()
        .map(|o| o["transform"]["matrix"].to_string())
        .collect();
    assert_eq!(
        distinct.len(),
        objects.len(),
        "each instance has its own place"
    );
}

#[test]
fn invisible_proxy_and_guide_prims_are_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("purposes.usda");
    std::fs::write(
        &file,
        r#"#usda 1.0
def Xform "W"
{
    def Mesh "shown"
    {
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
    }
    def Mesh "hidden"
    {
        token visibility = "invisible"
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
    }
    def Xform "guides"
    {
        uniform token purpose = "guide"
        def Mesh "g"
        {
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
        }
    }
    def Mesh "proxy"
    {
        uniform token purpose = "proxy"
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
    }
    def Mesh "render"
    {
        uniform token purpose = "render"
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
    }
}
"#,
    )
    .unwrap();
    let c = convert_with(&file, &UsdOptions::default());
    let names: Vec<&str> = c.json["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["/W/shown", "/W/render"]);
}

#[test]
fn conversion_errors_name_the_prim() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.usda");
    std::fs::write(
        &file,
        "#usda 1.0\ndef Xform \"World\" {\n def Mesh \"bad\" {\n  int[] faceVertexCounts = [3]\n  \
         int[] faceVertexIndices = [0, 1, 7]\n  point3f[] points = [(0,0,0), (1,0,0), (0,1,0)]\n }\n}\n",
    )
    .unwrap();
    let err = convert(&file, &dir.path().join("out.json"), &UsdOptions::default()).unwrap_err();
    match &err {
        ImportError::Invalid {
            path,
            location,
            message,
        } => {
            assert_eq!(path, &file);
            assert_eq!(location, "/World/bad");
            assert!(message.contains("faceVertexIndices[2] = 7"), "{message}");
        }
        e => panic!("{e}"),
    }
    // A camera the stage does not have.
    let good = assets().join("usd-wg-assets/test_assets/_common/animated_cube_translation.usda");
    let options = UsdOptions {
        camera: Some("nope".into()),
        ..Default::default()
    };
    let err = convert(&good, &dir.path().join("out.json"), &options).unwrap_err();
    assert!(
        err.to_string()
            .contains("stage: no camera 'nope': the stage's cameras are /World/camera"),
        "{err}"
    );
    // A file that is not USD at all names the stage.
    std::fs::write(&file, "not usd").unwrap();
    let err = convert(&file, &dir.path().join("out.json"), &UsdOptions::default()).unwrap_err();
    assert!(
        err.to_string().contains("stage: cannot open the stage"),
        "{err}"
    );
}

#[test]
fn a_python_without_pxr_names_the_install_command() {
    if common::shared("assets").is_none() {
        return;
    }
    // `python3 -S` has no site-packages, so neither usd-core nor numpy.
    let dir = tempfile::tempdir().unwrap();
    let wrapper = dir.path().join("python-without-site");
    std::fs::write(&wrapper, "#!/bin/sh\nexec python3 -S \"$@\"\n").unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&wrapper, std::fs::Permissions::from_mode(0o755)).unwrap();
    std::env::set_var("REYES_PYTHON", &wrapper);
    let file = assets().join("tinyusdz/models/translated-cube.usda");
    let err = convert(&file, &dir.path().join("out.json"), &UsdOptions::default()).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("pip install usd-core"), "{text}");
    assert!(text.contains("has no usd-core"), "{text}");
}

#[test]
fn a_shutter_in_seconds_becomes_time_codes_at_the_stages_rate() {
    let Some(_) = common::shared("assets") else {
        return;
    };
    use reyes_importers::{load_scene_with, LoadOptions};
    // translate.timeSamples = {0: (0, 0, 0), 100: (100, 0, 0)} cm, 24 time codes a second.
    let file = assets().join("usd-wg-assets/test_assets/_common/animated_cube_translation.usda");
    let options = LoadOptions {
        shutter: Some([2.0, 2.5]),
        ..Default::default()
    };
    let (scene, _) = load_scene_with(&file, &options).unwrap();
    // Without a frame the shutter's open is the frame: time codes 48 to 60.
    let cube = &scene.objects[0].object_to_world;
    let times: Vec<f32> = cube.iter().map(|s| s.time).collect();
    assert_eq!(times, [2.0, 2.5]);
    let x: Vec<f32> = cube
        .iter()
        .map(|s| s.value.transform_point3(glam::Vec3::ZERO).x)
        .collect();
    assert!(
        (x[0] - 0.48).abs() < 1e-5 && (x[1] - 0.6).abs() < 1e-5,
        "{x:?}"
    );
    assert_eq!(scene.camera.shutter, [2.0, 2.5]);

    // With a frame the shutter is still absolute seconds; the report says it relative.
    let out = tempfile::tempdir().unwrap();
    let report = reyes_importers::usd::convert_with_shutter_seconds(
        &file,
        &out.path().join("scene.json"),
        &UsdOptions {
            frame: Some(50.0),
            ..Default::default()
        },
        Some([2.0, 2.5]),
    )
    .unwrap();
    assert_eq!(report.frame, Some(50.0));
    assert_eq!(report.shutter, [-2.0, 10.0]);
    assert_eq!(
        reyes_importers::usd::shutter_seconds(&report),
        Some([2.0, 2.5])
    );
}

#[test]
fn point_instancers_are_held_to_the_object_budget_before_expanding() {
    let dir = tempfile::tempdir().unwrap();
    let stage = dir.path().join("instances.usda");
    let positions: Vec<String> = (0..10).map(|i| format!("({i}, 0, 0)")).collect();
    std::fs::write(
        &stage,
        format!(
            r#"#usda 1.0
def PointInstancer "field"
{{
    rel prototypes = [</field/protos/cube>]
    int[] protoIndices = [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    point3f[] positions = [{}]
    def Scope "protos"
    {{
        def Cube "cube"
        {{
            double size = 0.5
        }}
    }}
}}
"#,
            positions.join(", ")
        ),
    )
    .unwrap();
    let out = dir.path().join("scene.json");
    let budget = |n: u64| UsdOptions {
        max_objects: Some(n),
        ..Default::default()
    };
    let report = convert(&stage, &out, &budget(10)).expect("ten instances fit ten objects");
    assert_eq!(report.objects, 10);
    let err = convert(&stage, &out, &budget(5)).unwrap_err().to_string();
    assert!(
        err.contains("--max-objects") && err.contains("/field"),
        "{err}"
    );
}

/// The material named by an object, from the converted scene.
fn material_of<'a>(c: &'a Converted, object: &Value) -> &'a Value {
    c.json["materials"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == object["material"])
        .unwrap_or_else(|| panic!("no material {}", object["material"]))
}

#[test]
fn display_colors_are_carried_as_authored_uniform_face_varying_and_vertex() {
    // The stage of the usd-display-colors case, in this repository.
    let stage =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/cases/scenes/usd-display-colors.usda");
    let c = convert_with(&stage, &UsdOptions::default());
    let authored = |prim: &str| usda_array(&stage, prim, "color3f[] primvars:displayColor");
    let colors_of = |name: &str| {
        let object = c.object(name);
        let material = material_of(&c, object);
        // Varying colours multiply a white base colour, so they are the surface's colour.
        assert_eq!(
            material["base_color"],
            serde_json::json!([1.0, 1.0, 1.0]),
            "{name}"
        );
        let mesh = &object["primitive"];
        let colors = c.vec3s(&mesh["colors"]);
        assert_eq!(
            colors.len(),
            c.vec3s(&mesh["points"]).len(),
            "{name}: one per point"
        );
        (c.u32s(&mesh["face_vertex_indices"]), colors)
    };
    let rgb = |values: &[f32], i: usize| [0, 1, 2].map(|k| f64::from(values[3 * i + k]));
    let near = |a: [f64; 3], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6);

    // Uniform: each of the cube's six faces (four corners each, in face order) has its colour.
    let faces = authored("Cube");
    let (indices, colors) = colors_of("/World/Cube");
    assert_eq!(indices.len(), 24);
    for (corner, &point) in indices.iter().enumerate() {
        let face = corner / 4;
        assert!(
            near(rgb(&colors, point as usize), &faces[3 * face..3 * face + 3]),
            "cube face {face}"
        );
    }

    // Indexed face-varying: corner i has the value its index names, not an average.
    let values = authored("Ground");
    let corner_index = usda_array(&stage, "Ground", "int[] primvars:displayColor:indices");
    let (indices, colors) = colors_of("/World/Ground");
    assert_eq!(indices.len(), corner_index.len());
    for (corner, &point) in indices.iter().enumerate() {
        let v = corner_index[corner] as usize;
        assert!(
            near(rgb(&colors, point as usize), &values[3 * v..3 * v + 3]),
            "ground corner {corner}"
        );
    }

    // Vertex: the panel's six points keep their own colours, shared by both faces.
    let values = authored("Panel");
    let (indices, colors) = colors_of("/World/Panel");
    assert_eq!(colors.len(), 3 * 6);
    for &point in &indices {
        let p = point as usize;
        assert!(
            near(rgb(&colors, p), &values[3 * p..3 * p + 3]),
            "panel point {p}"
        );
    }

    // Constant: the ball's colour is its material's base colour, with no per-point colours.
    let ball = c.object("/World/Ball");
    assert!(
        ball["primitive"].get("colors").is_none(),
        "{}",
        ball["primitive"]
    );
    let base = &material_of(&c, ball)["base_color"];
    assert_eq!(*base, serde_json::json!([0.95, 0.55, 0.2]));
}

#[test]
fn gprims_with_neither_material_nor_display_color_are_grey_0_8() {
    let stage = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/cases/scenes/usd-no-display-color.usda");
    let c = convert_with(&stage, &UsdOptions::default());
    for name in [
        "/World/Ground",
        "/World/MeshCube",
        "/World/Block",
        "/World/Ball",
    ] {
        let object = c.object(name);
        assert!(object["primitive"].get("colors").is_none(), "{name}");
        let material = material_of(&c, object);
        assert_eq!(
            material["base_color"],
            serde_json::json!([0.8, 0.8, 0.8]),
            "{name}"
        );
        assert_eq!(material["roughness"], 0.5, "{name}");
    }
}

#[test]
fn subdivision_meshes_carry_display_colors_face_varying_as_authored() {
    // The stage of the usd-subdivision-display-colors case, in this repository.
    let stage = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/cases/scenes/usd-subdivision-display-colors.usda");
    let c = convert_with(&stage, &UsdOptions::default());
    for (name, prim) in [
        ("/World/UniformCube", "UniformCube"),
        ("/World/FaceVaryingCube", "FaceVaryingCube"),
    ] {
        let object = c.object(name);
        let mesh = &object["primitive"];
        assert_eq!(mesh["type"], "subdivision_mesh", "{name}");
        assert_eq!(
            material_of(&c, object)["base_color"],
            serde_json::json!([1.0, 1.0, 1.0]),
            "{name}"
        );
        // Six values, every corner of face f indexing value f (uniform: by its face;
        // faceVarying: through the authored indices, which say the same).
        let values = c.vec3s(&mesh["colors"]);
        let authored = usda_array(&stage, prim, "color3f[] primvars:displayColor");
        assert_eq!(values.len(), authored.len(), "{name}");
        for (v, a) in values.iter().zip(&authored) {
            assert!((f64::from(*v) - a).abs() < 1e-6, "{name}");
        }
        let indices = c.u32s(&mesh["color_indices"]);
        let want: Vec<u32> = (0..24).map(|k| k / 4).collect();
        assert_eq!(indices, want, "{name}");
    }
    // The constant floor keeps its colour in the material.
    let floor = c.object("/World/Floor");
    assert!(floor["primitive"].get("colors").is_none());
    assert_eq!(
        material_of(&c, floor)["base_color"],
        serde_json::json!([0.5, 0.5, 0.5])
    );
}

#[test]
fn textures_named_with_windows_separators_are_found_beside_the_layer() {
    if common::shared("assets").is_none() {
        return;
    }
    // tinyusdz's cubes name their textures `.\textures\checkerboard.png` and `.\textures\01.jpg`.
    for (file, texture) in [
        ("texturedcube.usda", "textures/checkerboard.png"),
        ("texturedcube.usdc", "textures/01.jpg"),
    ] {
        let c = converted(&format!("tinyusdz/models/{file}"));
        let material = &c.json["materials"][0];
        let path = material["base_color_texture"]["path"]
            .as_str()
            .unwrap_or_else(|| panic!("{file}: no base colour texture in {material}"));
        assert!(path.ends_with(texture), "{file}: {path}");
        assert!(Path::new(path).is_file(), "{file}: {path}");
        let warned = c.report.warnings.iter().any(|w| w.contains("backslashes"));
        assert!(
            warned,
            "{file}: the reading of backslashes is said: {:?}",
            c.report.warnings
        );
    }
}

/// USD's velocity blur: the test stage pairs each object whose motion is authored as dense
/// time samples (`Reference`) with one whose motion comes from velocities, accelerations or
/// angular velocities (`Pointer`); over the shutter both must move alike.
#[test]
fn velocities_accelerations_and_spins_move_meshes_and_instances_over_the_shutter() {
    let Some(_) = common::shared("assets") else {
        return;
    };
    let file =
        assets().join("openusd/usdImagingGL-testenv/testUsdImagingGLVelocityMotion/scene.usda");
    let c = convert_at(&file, 1.0, [0.0, 0.5]);
    assert!(c.report.warnings.is_empty(), "{:?}", c.report.warnings);
    // Each sample's time (seconds) and what it places: an instance's matrix, or a mesh's first
    // two points.
    let motion = |name: &str| -> Vec<(f64, Vec<f64>)> {
        let object = c.object(name);
        if let Some(samples) = object["transform_samples"].as_array() {
            return samples
                .iter()
                .map(|s| {
                    let m = s["matrix"].as_array().unwrap();
                    (
                        s["time"].as_f64().unwrap(),
                        m.iter().map(|v| v.as_f64().unwrap()).collect(),
                    )
                })
                .collect();
        }
        let samples = object["primitive"]["point_samples"]
            .as_array()
            .unwrap_or_else(|| panic!("{name} does not move"));
        samples
            .iter()
            .map(|s| {
                let p = c.vec3s(&s["points"]);
                (
                    s["time"].as_f64().unwrap(),
                    p[..6].iter().map(|&v| v as f64).collect(),
                )
            })
            .collect()
    };
    for (reference, pointer) in [
        (
            "/World/PointsVelocity/Reference",
            "/World/PointsVelocity/Pointer",
        ),
        (
            "/World/PointsAcceleration/Reference",
            "/World/PointsAcceleration/Pointer",
        ),
        (
            "/World/PositionsVelocity/Reference[0]/Reference",
            "/World/PositionsVelocity/Pointer[0]/Pointer",
        ),
        (
            "/World/PositionsAcceleration/Reference[0]/Reference",
            "/World/PositionsAcceleration/Pointer[0]/Pointer",
        ),
        (
            "/World/OrientationsVelocity/Reference[0]/Reference",
            "/World/OrientationsVelocity/Pointer[0]/Pointer",
        ),
    ] {
        let (want, got) = (motion(reference), motion(pointer));
        // How far it moves over the shutter (matrices are in metres, the meshes' points in the
        // stage's centimetres).
        let apart = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        let travel = apart(&want[0].1, &want.last().unwrap().1);
        assert!(travel > 1e-3, "{reference} is still");
        // The shutter's ends at time codes 1 and 1.5, alike to 2 % of the travel (the
        // reference's half-precision orientations and 3-decimal points).
        for (w, g) in [
            (&want[0], &got[0]),
            (want.last().unwrap(), got.last().unwrap()),
        ] {
            assert!(
                (w.0 - g.0).abs() < 1e-9,
                "{pointer}: times {} and {}",
                w.0,
                g.0
            );
            assert!(
                apart(&w.1, &g.1) < 0.02 * travel,
                "{pointer} at {}: {:?} against {:?}",
                g.0,
                g.1,
                w.1
            );
        }
    }
}

/// A simulation's mesh whose point count changes from sample to sample still blurs when it
/// carries velocities: the frame's points move by them.
#[test]
fn velocities_blur_a_mesh_whose_point_count_changes() {
    let Some(_) = common::shared("assets") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let stage = dir.path().join("sim.usda");
    std::fs::write(
        &stage,
        "#usda 1.0\n(\n    framesPerSecond = 24\n    metersPerUnit = 1\n    upAxis = \"Y\"\n)\n\
         def Mesh \"Sim\"\n{\n\
         point3f[] points.timeSamples = { 1: [(0,0,0), (1,0,0), (0,1,0)], \
         2: [(0,0,0), (1,0,0), (0,1,0), (1,1,0), (2,1,0), (1,2,0)] }\n\
         vector3f[] velocities.timeSamples = { 1: [(24,0,0), (24,0,0), (24,0,0)], \
         2: [(0,0,0), (0,0,0), (0,0,0), (0,0,0), (0,0,0), (0,0,0)] }\n\
         int[] faceVertexCounts.timeSamples = { 1: [3], 2: [3, 3] }\n\
         int[] faceVertexIndices.timeSamples = { 1: [0, 1, 2], 2: [0, 1, 2, 3, 4, 5] }\n\
         uniform token subdivisionScheme = \"none\"\n}\n",
    )
    .unwrap();
    let c = convert_at(&stage, 1.0, [0.0, 0.5]);
    assert!(c.report.warnings.is_empty(), "{:?}", c.report.warnings);
    let samples = c.object("/Sim")["primitive"]["point_samples"]
        .as_array()
        .expect("point samples")
        .clone();
    assert_eq!(samples.len(), 2);
    // Half a frame at 24 m/s is 0.5 m along x, for each of the frame's three points.
    let (start, end) = (
        c.vec3s(&samples[0]["points"]),
        c.vec3s(&samples[1]["points"]),
    );
    assert_eq!(start.len(), 9);
    for (a, b) in start.chunks_exact(3).zip(end.chunks_exact(3)) {
        assert!(
            close(f64::from(b[0] - a[0]), 0.5) && a[1] == b[1] && a[2] == b[2],
            "{a:?} {b:?}"
        );
    }
}
