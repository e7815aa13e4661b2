//! Reference cases (`reyes-case/1`): reading the example cases in `../shared/cases` and
//! applying them to their scenes.

mod common;

use glam::{Mat3, Vec3};
use reyes_importers::case::{
    case_scene, parse_case, read_case, Case, CaseCamera, CaseFilter, CaseMaterials, Subdivision,
    DEFAULT_DIFFUSE_MATERIAL,
};
use reyes_importers::defaults;
use reyes_importers::scene::{FilterKind, Light, MaterialModel, Projection, SceneDescription};
use reyes_importers::ImportError;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn cases_dir() -> PathBuf {
    common::shared_path("cases")
}

fn assets_dir() -> PathBuf {
    common::shared_path("assets")
}

fn example_cases() -> Vec<PathBuf> {
    let mut cases: Vec<PathBuf> = std::fs::read_dir(cases_dir())
        .expect("the shared cases folder")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    cases.sort();
    cases
}

fn eye_of(scene: &SceneDescription) -> Vec3 {
    scene.camera.camera_to_world[0]
        .value
        .transform_point3(Vec3::ZERO)
}

fn close(a: Vec3, b: Vec3, eps: f32) -> bool {
    (a - b).length() <= eps * (1.0 + b.length())
}

fn v3(v: &Value) -> Vec3 {
    let a = v.as_array().unwrap();
    Vec3::new(
        a[0].as_f64().unwrap() as f32,
        a[1].as_f64().unwrap() as f32,
        a[2].as_f64().unwrap() as f32,
    )
}

/// Writes `json` as `name` in a temporary folder and reads it.
fn case_in(dir: &Path, name: &str, json: &Value) -> Result<Case, ImportError> {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(json).unwrap()).unwrap();
    read_case(&path)
}

/// The scene of the case `json` written as `name` in `dir`, with its warnings.
fn applied(dir: &Path, name: &str, json: &Value) -> (SceneDescription, Vec<String>) {
    case_scene(&case_in(dir, name, json).unwrap()).unwrap()
}

/// A minimal case on Khronos' Box.glb (a unit cube centred on the origin).
fn box_case() -> Value {
    case_for(&assets_dir().join("gltf/khronos/Box/glTF-Binary/Box.glb"))
}

/// The case [`box_case`] is, for the scene at `scene` (a test's own file needs no `../shared`).
fn case_for(scene: &Path) -> Value {
    serde_json::json!({
        "format": "reyes-case/1",
        "name": "box",
        "scene": scene,
        "resolution": [320, 240],
        "camera": "auto",
        "lights": [],
        "file_lights": false,
        "materials": "file",
        "background": [0, 0, 0],
        "frame": null,
        "motion_blur": null,
        "depth_of_field": null,
        "turntable": null,
        "subdivision": "auto",
        "reference_samples": 16,
        "tolerance": {"flip_mean": 0.06}
    })
}

#[test]
fn every_example_case_reads_and_applies() {
    if common::shared("assets").is_none() {
        return;
    }
    if common::shared("cases").is_none() {
        return;
    }
    let cases = example_cases();
    assert!(cases.len() >= 5, "found {cases:?}");
    let mut applied = 0;
    for path in &cases {
        let case = read_case(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let json: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        assert_eq!(case.name, json["name"].as_str().unwrap());
        assert!(case.warnings.is_empty(), "{:?}", case.warnings);
        assert_eq!(
            case.scene,
            path.parent().unwrap().join(json["scene"].as_str().unwrap())
        );
        let res = &json["resolution"];
        let resolution = [
            res[0].as_u64().unwrap() as u32,
            res[1].as_u64().unwrap() as u32,
        ];
        assert_eq!(case.resolution, resolution);
        assert_eq!(
            case.reference_samples,
            json["reference_samples"].as_u64().map(|n| n as u32)
        );
        assert_eq!(
            case.tolerance.flip_mean,
            json["tolerance"]["flip_mean"].as_f64().map(|v| v as f32)
        );
        if !case.scene.is_file() {
            eprintln!("{}: scene file missing, not applied", path.display());
            continue;
        }
        let (scene, _warnings) =
            case_scene(&case).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        applied += 1;
        assert_eq!(scene.options.resolution, resolution);
        assert_eq!(
            scene.options.background.to_vec(),
            v3(&json["background"]).to_array().to_vec()
        );
        assert_eq!(scene.options.pixel_filter.kind, FilterKind::BlackmanHarris);
        assert_eq!(scene.options.pixel_filter.width, [3.0, 3.0]);

        // Lights: every example drops the file's and lists its own, converted one to one.
        let lights = json["lights"].as_array().unwrap();
        assert_eq!(json["file_lights"], Value::Bool(false));
        assert_eq!(scene.lights.len(), lights.len(), "{}", path.display());
        for (got, want) in scene.lights.iter().zip(lights) {
            match (want["type"].as_str().unwrap(), got) {
                (
                    "point",
                    Light::Point {
                        position,
                        power_w,
                        color,
                        ..
                    },
                ) => {
                    assert_eq!(*position, v3(&want["position"]));
                    assert_eq!(*power_w, want["power_w"].as_f64().unwrap() as f32);
                    assert_eq!(*color, v3(&want["color"]));
                }
                (
                    "distant",
                    Light::Distant {
                        direction,
                        irradiance,
                        color,
                        ..
                    },
                ) => {
                    assert!(close(*direction, v3(&want["direction"]).normalize(), 1e-6));
                    assert_eq!(*irradiance, want["irradiance"].as_f64().unwrap() as f32);
                    assert_eq!(*color, v3(&want["color"]));
                }
                (kind, got) => panic!("{}: {kind} became {got:?}", path.display()),
            }
        }

        // The explicit camera: eye where the case says, looking at the target, 40° vertical.
        let cam = &json["camera"];
        let eye = v3(&cam["eye"]);
        let target = v3(&cam["target"]);
        assert!(close(eye_of(&scene), eye, 1e-5), "{}", path.display());
        let m = scene.camera.camera_to_world[0].value;
        let t = m.inverse().transform_point3(target);
        assert!(t.x.abs() < 1e-3 * t.z.abs() && t.y.abs() < 1e-3 * t.z.abs() && t.z < 0.0);
        assert!(scene.camera.near > 0.0 && scene.camera.near < (eye - target).length());
        assert!(scene.camera.far > 10.0 * (eye - target).length());
        assert_eq!(
            scene.camera.projection,
            Projection::Perspective {
                yfov_deg: cam["yfov_deg"].as_f64().unwrap() as f32
            }
        );

        // Materials.
        if case.materials == CaseMaterials::Diffuse {
            assert!(scene
                .materials
                .iter()
                .all(|m| matches!(m.model, MaterialModel::Matte { .. }) && m.opacity == Vec3::ONE));
            assert!(scene.objects.iter().all(|o| o.material.is_some()));
        }
    }
    assert!(applied >= 1, "no example case has its scene file");
}

#[test]
fn example_specifics() {
    if common::shared("assets").is_none() {
        return;
    }
    if common::shared("cases").is_none() {
        return;
    }
    let read = |name: &str| read_case(&cases_dir().join(name)).unwrap();
    let blur = read("boxanimated-motion-blur.json");
    assert_eq!(blur.frame, Some(16.0));
    let m = blur.motion_blur.unwrap();
    assert_eq!(m.offsets, [-0.5, 0.5], "a shutter of one frame, centred");
    let t = 15.0 / 24.0;
    assert!((blur.time() - t).abs() < 1e-6);
    let [open, close] = blur.shutter();
    assert!((open - (t - 1.0 / 48.0)).abs() < 1e-6 && (close - (t + 1.0 / 48.0)).abs() < 1e-6);
    if blur.scene.is_file() {
        let (scene, warnings) = case_scene(&blur).unwrap();
        assert_eq!(scene.camera.shutter, [open, close]);
        assert!(
            !warnings.iter().any(|w| w.contains("not rendered yet")),
            "{warnings:?}"
        );
    }

    let subdiv = read("suzanne-subdiv.json");
    assert_eq!(subdiv.subdivision, Subdivision::CatmullClark);
    assert_eq!(subdiv.materials, CaseMaterials::Diffuse);
    if subdiv.scene.is_file() {
        let (scene, _) = case_scene(&subdiv).unwrap();
        assert!(scene.objects.iter().all(|o| matches!(
            o.primitive,
            reyes_importers::scene::Primitive::SubdivisionMesh(_)
        )));
    }

    let duck = read("duck-key-light.json");
    assert_eq!(duck.filter, CaseFilter::BlackmanHarris);
    assert!(duck.motion_blur.is_none() && duck.depth_of_field.is_none());
    assert_eq!(duck.shutter(), [0.0, 0.0]);
}

#[test]
fn auto_camera_follows_the_readme_rule() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let case = case_in(dir.path(), "auto.json", &box_case()).unwrap();
    assert_eq!(case.camera, CaseCamera::Auto);
    let (scene, _) = case_scene(&case).unwrap();
    let (min, max) = defaults::world_bound(&scene.objects).unwrap();
    // Box.glb is the unit cube about the origin.
    assert!(close(min, Vec3::splat(-0.5), 1e-5) && close(max, Vec3::splat(0.5), 1e-5));
    let c = 0.5 * (min + max);
    let r = 0.5 * (max - min).length();
    // 320×240 is landscape: the 40° vertical field is the smaller one.
    let d = r / 20f32.to_radians().sin();
    let (s45, c45) = 45f32.to_radians().sin_cos();
    let (s30, c30) = 30f32.to_radians().sin_cos();
    let want = c + d * Vec3::new(s45 * c30, s30, c45 * c30);
    assert!(
        close(eye_of(&scene), want, 1e-5),
        "{} vs {want}",
        eye_of(&scene)
    );
    assert_eq!(
        scene.camera.projection,
        Projection::Perspective { yfov_deg: 40.0 }
    );

    // Portrait: the horizontal field is the smaller one.
    let mut json = box_case();
    json["resolution"] = serde_json::json!([120, 240]);
    let (scene, _) = applied(dir.path(), "portrait.json", &json);
    let half_h = (20f32.to_radians().tan() * 0.5).atan();
    let want = c + r / half_h.sin() * Vec3::new(s45 * c30, s30, c45 * c30);
    assert!(
        close(eye_of(&scene), want, 1e-5),
        "{} vs {want}",
        eye_of(&scene)
    );
}

#[test]
fn turntable_frame_13_of_48_is_a_quarter_turn_towards_plus_x() {
    if common::shared("assets").is_none() {
        return;
    }
    // The sense of the turn: a positive rotation about +Y takes +Z to +X.
    assert!(close(
        Mat3::from_rotation_y(90f32.to_radians()) * Vec3::Z,
        Vec3::X,
        1e-6
    ));

    let dir = tempfile::tempdir().unwrap();
    let mut json = box_case();
    json["camera"] = serde_json::json!({
        "eye": [1, 2, 5], "target": [1, 0, 0], "up": [0, 1, 0], "yfov_deg": 30
    });
    json["turntable"] = serde_json::json!({"frames": 48});
    json["frame"] = serde_json::json!(13);
    let (scene, _) = applied(dir.path(), "turntable.json", &json);
    // eye − target = (0, 2, 5): a quarter turn takes its +Z part to +X.
    assert!(
        close(eye_of(&scene), Vec3::new(6.0, 2.0, 0.0), 1e-5),
        "{}",
        eye_of(&scene)
    );
    // Still looking at the target, up still up.
    let m = scene.camera.camera_to_world[0].value;
    let t = m.inverse().transform_point3(Vec3::new(1.0, 0.0, 0.0));
    assert!(t.x.abs() < 1e-4 && t.y.abs() < 1e-4 && t.z < 0.0, "{t}");
    assert!(m.transform_vector3(Vec3::Y).y > 0.0);

    // Frame 1 is the case's eye; frame 49 is a full turn.
    for (frame, want) in [
        (1, Vec3::new(1.0, 2.0, 5.0)),
        (49, Vec3::new(1.0, 2.0, 5.0)),
    ] {
        json["frame"] = serde_json::json!(frame);
        let (scene, _) = applied(dir.path(), "turntable.json", &json);
        assert!(
            close(eye_of(&scene), want, 1e-5),
            "frame {frame}: {}",
            eye_of(&scene)
        );
    }
}

#[test]
fn diffuse_replaces_every_material() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut json = box_case();
    json["materials"] = serde_json::json!("diffuse");
    let case = case_in(dir.path(), "diffuse.json", &json).unwrap();
    let (file_scene, _) = case_scene(&{
        let mut c = case.clone();
        c.materials = CaseMaterials::File;
        c
    })
    .unwrap();
    let (scene, _) = case_scene(&case).unwrap();
    assert!(!scene.materials.is_empty());
    for (before, after) in file_scene.materials.iter().zip(&scene.materials) {
        let base = match before.model {
            MaterialModel::MetallicRoughness { base_color, .. } => base_color,
            MaterialModel::Matte { color }
            | MaterialModel::Plastic { color, .. }
            | MaterialModel::Constant { color } => color,
        };
        assert_eq!(after.model, MaterialModel::Matte { color: base });
        assert_eq!(after.opacity, Vec3::ONE);
        assert_eq!(after.name, before.name);
    }

    // An OBJ without MTL: objects without material get Lambert 0.8.
    let obj = dir.path().join("tri.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    json["scene"] = serde_json::json!("tri.obj");
    let (scene, _) = applied(dir.path(), "tri.json", &json);
    let index = scene.objects[0].material.expect("a material");
    let m = &scene.materials[index];
    assert_eq!(m.name, DEFAULT_DIFFUSE_MATERIAL);
    assert_eq!(
        m.model,
        MaterialModel::Matte {
            color: Vec3::splat(0.8)
        }
    );
}

#[test]
fn filter_box_and_lights_and_file_lights() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut json = box_case();
    json["filter"] = serde_json::json!("box");
    json["background"] = serde_json::json!([0.1, 0.2, 0.3]);
    json["resolution"] = serde_json::json!([64, 32]);
    json["lights"] = serde_json::json!([
        {"type": "spot", "position": [0, 3, 0], "direction": [0, -2, 0], "power_w": 100,
         "outer_deg": 30, "inner_deg": 15, "color": [1, 0.5, 0.25]},
        {"type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0], "power_w": 100,
         "outer_deg": 25, "blend": 0.28, "color": [1, 1, 1], "shadows": false}
    ]);
    let case = case_in(dir.path(), "box-filter.json", &json).unwrap();
    assert_eq!(case.filter, CaseFilter::Box);
    let (scene, _) = case_scene(&case).unwrap();
    assert_eq!(scene.options.pixel_filter.kind, FilterKind::Box);
    assert_eq!(scene.options.pixel_filter.width, [1.0, 1.0]);
    assert_eq!(scene.options.background, [0.1, 0.2, 0.3]);
    assert_eq!(scene.options.resolution, [64, 32]);
    assert_eq!(
        scene.lights,
        vec![
            Light::Spot {
                position: Vec3::new(0.0, 3.0, 0.0),
                direction: Vec3::NEG_Y,
                power_w: 100.0,
                outer_deg: 30.0,
                // The older `inner_deg` read as Blender's spot_blend: 1 − 15/30.
                blend: 0.5,
                color: Vec3::new(1.0, 0.5, 0.25),
                radius: 0.0,
                shadows: true,
            },
            Light::Spot {
                position: Vec3::new(0.0, 3.0, 0.0),
                direction: Vec3::NEG_Y,
                power_w: 100.0,
                outer_deg: 25.0,
                blend: 0.28,
                color: Vec3::ONE,
                radius: 0.0,
                shadows: false,
            }
        ]
    );

    // Box.glb has no lights: keeping the file's lights keeps none (not the reader's rig).
    json["file_lights"] = serde_json::json!(true);
    let (scene, _) = applied(dir.path(), "keep.json", &json);
    assert_eq!(scene.lights.len(), 2);
}

#[test]
fn focal_length_depth_of_field_and_bounces() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut json = box_case();
    json["camera"] = serde_json::json!({
        "eye": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0], "focal_length_mm": 50
    });
    json["depth_of_field"] = serde_json::json!({"fstop": 2.8, "focus_distance": 5.0});
    json["motion_blur"] = serde_json::json!({"shutter": 0.5, "position": "start"});
    json["frame"] = serde_json::json!(25);
    json["bounces"] = serde_json::json!(2);
    let (scene, warnings) = applied(dir.path(), "lens.json", &json);
    let want = 2.0 * (12.0f32 / 50.0).atan().to_degrees();
    match scene.camera.projection {
        Projection::Perspective { yfov_deg } => assert!((yfov_deg - want).abs() < 1e-4),
        p => panic!("{p:?}"),
    }
    assert_eq!(scene.camera.fstop, Some(2.8));
    assert_eq!(scene.camera.focus_distance, Some(5.0));
    assert_eq!(scene.camera.focal_length_mm, Some(50.0));
    let [open, close] = scene.camera.shutter;
    assert!((open - 1.0).abs() < 1e-6 && (close - (1.0 + 0.5 / 24.0)).abs() < 1e-6);
    // Motion blur and depth of field are rendered: no warning about them, only the bounces.
    assert!(
        !warnings
            .iter()
            .any(|w| w.contains("depth of field") || w.contains("motion blur")),
        "{warnings:?}"
    );
    assert!(warnings.iter().any(|w| w.contains("bounces")));

    // yfov_deg with a 24 mm film gives the focal length for the lens.
    json["camera"] = serde_json::json!({
        "eye": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0], "yfov_deg": 40
    });
    let (scene, _) = applied(dir.path(), "lens2.json", &json);
    let f = scene.camera.focal_length_mm.unwrap();
    assert!((f - 12.0 / 20f32.to_radians().tan()).abs() < 1e-3, "{f}");
}

#[test]
fn unknown_fields_are_warnings() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut json = box_case();
    json["future_field"] = serde_json::json!({"x": 1});
    json["tolerance"]["ssim"] = serde_json::json!(0.9);
    json["lights"] = serde_json::json!([
        {"type": "point", "position": [0, 3, 0], "power_w": 100, "color": [1, 1, 1], "radius": 0}
    ]);
    let case = case_in(dir.path(), "grown.json", &json).unwrap();
    let all = case.warnings.join("\n");
    assert!(all.contains("future_field"), "{all}");
    assert!(all.contains("tolerance.ssim"), "{all}");
    assert!(all.contains("lights[0].radius"), "{all}");
    assert!(all.contains("grown.json"), "{all}");
}

fn assert_names_case<T: std::fmt::Debug>(result: Result<T, ImportError>, file: &str, what: &str) {
    let err = result.expect_err("should fail");
    let text = err.to_string();
    assert!(text.contains(file), "{text}");
    assert!(text.contains(what), "{text}");
}

#[test]
fn malformed_cases_are_errors_naming_the_case_file() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"format\": \"reyes-case/1\",").unwrap();
    assert_names_case(read_case(&bad), "bad.json", "top level");

    // Each row: the case file, the field set, its value, what the message names.
    let cases = [
        (
            "fmt.json",
            "format",
            serde_json::json!("reyes-case/2"),
            "format",
        ),
        (
            "res.json",
            "resolution",
            serde_json::json!([320]),
            "resolution",
        ),
        (
            "light.json",
            "lights",
            serde_json::json!([{"type": "point", "position": [0, 0], "power_w": 1,
                                "color": [1, 1, 1]}]),
            "lights[0].position",
        ),
        ("cam.json", "camera", serde_json::json!("front"), "camera"),
        (
            "blend.json",
            "lights",
            serde_json::json!([{"type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0],
                                "power_w": 1, "outer_deg": 30, "blend": 1.2, "color": [1, 1, 1]}]),
            "lights[0].blend",
        ),
        (
            "both.json",
            "lights",
            serde_json::json!([{"type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0],
                                "power_w": 1, "outer_deg": 30, "blend": 0.2, "inner_deg": 20,
                                "color": [1, 1, 1]}]),
            "lights[0].inner_deg",
        ),
        (
            "neither.json",
            "lights",
            serde_json::json!([{"type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0],
                                "power_w": 1, "outer_deg": 30, "color": [1, 1, 1]}]),
            "lights[0].blend",
        ),
    ];
    for (name, field, value, what) in cases {
        let mut json = box_case();
        json[field] = value;
        assert_names_case(case_in(dir.path(), name, &json), name, what);
    }

    let mut json = box_case();
    json["scene"] = serde_json::json!("nowhere.glb");
    let case = case_in(dir.path(), "missing.json", &json).unwrap();
    let err = case_scene(&case).expect_err("a missing scene");
    let text = err.to_string();
    assert!(
        text.contains("missing.json") && text.contains("nowhere.glb"),
        "{text}"
    );

    let err = read_case(&dir.path().join("absent.json")).expect_err("no case file");
    assert!(err.to_string().contains("absent.json"));

    let err = parse_case("[1, 2]", Path::new("list.json")).expect_err("not an object");
    assert!(err.to_string().contains("list.json"));
}
#[test]
fn file_camera_is_the_scenes_own_or_the_auto_rule() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let gltf = assets_dir().join("gltf/khronos/Cameras/glTF/Cameras.gltf");
    let mut json = box_case();
    json["camera"] = serde_json::json!("file");
    json["scene"] = serde_json::json!(gltf);
    let case = case_in(dir.path(), "cameras.json", &json).unwrap();
    assert_eq!(case.camera, CaseCamera::File);
    let (scene, _) = case_scene(&case).unwrap();
    let (loaded, _) = reyes_importers::load_scene_with(
        &gltf,
        &reyes_importers::LoadOptions {
            time: Some(0.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(scene.camera, loaded.camera);

    // Box.glb has no camera: "file" falls back to the auto rule for the case's aspect.
    let mut json = box_case();
    json["camera"] = serde_json::json!("file");
    json["resolution"] = serde_json::json!([100, 200]);
    let (scene, warnings) = applied(dir.path(), "nocam.json", &json);
    json["camera"] = serde_json::json!("auto");
    let auto = case_in(dir.path(), "auto.json", &json).unwrap();
    let (auto_scene, _) = case_scene(&auto).unwrap();
    assert_eq!(scene.camera, auto_scene.camera);
    assert!(
        warnings.iter().any(|w| w.contains("no camera")),
        "{warnings:?}"
    );
}

#[test]
fn expect_fails_until_lists_missing_features() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut json = box_case();
    let plain = case_in(dir.path(), "plain.json", &json).unwrap();
    assert!(plain.fails_until.is_empty());
    json["expect"] = serde_json::json!({"fails_until": ["shadows", "area-lights"]});
    let waiting = case_in(dir.path(), "waiting.json", &json).unwrap();
    assert_eq!(waiting.fails_until, ["shadows", "area-lights"]);
    assert!(waiting.warnings.is_empty(), "{:?}", waiting.warnings);
    json["expect"] = serde_json::json!({"fails_until": [""]});
    let err = case_in(dir.path(), "empty.json", &json)
        .unwrap_err()
        .to_string();
    assert!(err.contains("expect.fails_until[0]"), "{err}");
}

#[test]
fn a_turntable_with_motion_blur_samples_the_orbit_over_the_shutter() {
    let Some(_) = common::shared("assets") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut json = box_case();
    json["camera"] = serde_json::json!({
        "eye": [1, 2, 5], "target": [1, 0, 0], "up": [0, 1, 0], "yfov_deg": 30
    });
    json["turntable"] = serde_json::json!({"frames": 48});
    json["frame"] = serde_json::json!(13);
    json["motion_blur"] = serde_json::json!({"shutter": 1.0, "position": "center"});
    let (scene, warnings) = applied(dir.path(), "orbit-blur.json", &json);
    assert!(
        !warnings.iter().any(|w| w.contains("not rendered yet")),
        "{warnings:?}"
    );
    // The shutter: frames 12.5 to 13.5, that is (frame − 1)/24 s.
    let (open, close_t) = (11.5 / 24.0, 12.5 / 24.0);
    let [o, c] = scene.camera.shutter;
    assert!(
        (o - open).abs() < 1e-6 && (c - close_t).abs() < 1e-6,
        "{o} {c}"
    );
    // The orbit at the shutter's ends and every 1/8 of it between.
    let samples = &scene.camera.camera_to_world;
    assert_eq!(samples.len(), 9, "{samples:?}");
    let target = Vec3::new(1.0, 0.0, 0.0);
    for (i, s) in samples.iter().enumerate() {
        let frame = 12.5 + i as f32 / 8.0;
        let time = (frame - 1.0) / 24.0;
        assert!((s.time - time).abs() < 1e-6, "sample {i} at {}", s.time);
        // Eye − target is (0, 2, 5) turned by 2π·(frame − 1)/48 about +Y: constant distance,
        // the turntable's angle at that instant.
        let eye = s.value.transform_point3(Vec3::ZERO);
        assert!(
            ((eye - target).length() - 29f32.sqrt()).abs() < 1e-4,
            "{eye}"
        );
        let angle = std::f32::consts::TAU * (frame - 1.0) / 48.0;
        let want = target + Vec3::new(5.0 * angle.sin(), 2.0, 5.0 * angle.cos());
        assert!(close(eye, want, 1e-5), "sample {i}: {eye} vs {want}");
        // Still looking at the target.
        let t = s.value.inverse().transform_point3(target);
        assert!(t.x.abs() < 1e-4 && t.y.abs() < 1e-4 && t.z < 0.0, "{t}");
    }
    // Without motion blur the one sample is the frame's angle, at the frame's time.
    json["motion_blur"] = Value::Null;
    let (scene, _) = applied(dir.path(), "orbit.json", &json);
    assert_eq!(scene.camera.camera_to_world.len(), 1);
    assert_eq!(scene.camera.camera_to_world[0].time, 0.5);
    assert_eq!(scene.camera.shutter, [0.5, 0.5]);
    assert!(close(eye_of(&scene), Vec3::new(6.0, 2.0, 0.0), 1e-5));
}

#[test]
fn a_usd_case_frame_is_the_time_code_and_its_shutter_is_in_time_codes() {
    let Some(_) = common::shared("assets") else {
        return;
    };
    // translate.timeSamples = {0: (0, 0, 0), 100: (100, 0, 0)} cm at 24 time codes a second.
    let stage =
        assets_dir().join("usd/usd-wg-assets/test_assets/_common/animated_cube_translation.usda");
    let dir = tempfile::tempdir().unwrap();
    let mut json = box_case();
    json["scene"] = serde_json::json!(stage);
    json["camera"] = serde_json::json!({
        "eye": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0], "yfov_deg": 40
    });
    json["frame"] = serde_json::json!(25);
    let (scene, warnings) = applied(dir.path(), "usd-frame.json", &json);
    assert!(
        !warnings
            .iter()
            .any(|w| w.contains("frame") || w.contains("not rendered")),
        "{warnings:?}"
    );
    let cube = &scene.objects[0].object_to_world;
    assert_eq!(cube.len(), 1);
    // Time code 25: 25 cm along x (one sample, held); the camera's time and shutter are 25/24 s.
    let x = cube[0].value.transform_point3(Vec3::ZERO).x;
    assert!((x - 0.25).abs() < 1e-5, "{x}");
    let t = 25.0 / 24.0;
    assert_eq!(scene.camera.shutter, [t, t]);
    assert_eq!(scene.camera.camera_to_world[0].time, t);

    // A shutter of 2 frames opening at the frame: time codes 25 to 27.
    json["motion_blur"] = serde_json::json!({"shutter": 2.0, "position": "start"});
    let (scene, _) = applied(dir.path(), "usd-blur.json", &json);
    let cube = &scene.objects[0].object_to_world;
    let times: Vec<f32> = cube.iter().map(|s| s.time).collect();
    assert_eq!(times.len(), 2, "{times:?}");
    assert!((times[0] - t).abs() < 1e-6 && (times[1] - 27.0 / 24.0).abs() < 1e-6);
    let x1 = cube[1].value.transform_point3(Vec3::ZERO).x;
    assert!((x1 - 0.27).abs() < 1e-5, "{x1}");
    let [o, c] = scene.camera.shutter;
    assert!(
        (o - t).abs() < 1e-6 && (c - 27.0 / 24.0).abs() < 1e-6,
        "{o} {c}"
    );
}

#[test]
fn a_native_scene_case_gets_its_frames_time() {
    let Some(_) = common::shared("assets") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    // A square moving 1 m along x over the first second.
    let scene_file = dir.path().join("moving.json");
    let text = r#"{"format": "reyes-scene/1", "objects": [{"name": "square",
        "transform_samples": [{"time": 0, "translation": [0, 0, 0]},
                              {"time": 1, "translation": [1, 0, 0]}],
        "primitive": {"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]],
                      "face_vertex_counts": [4], "face_vertex_indices": [0,1,2,3]}}]}"#;
    std::fs::write(&scene_file, text).unwrap();
    let mut json = box_case();
    json["scene"] = serde_json::json!(scene_file);
    json["camera"] = serde_json::json!({
        "eye": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0], "yfov_deg": 40
    });
    json["frame"] = serde_json::json!(13);
    let (scene, warnings) = applied(dir.path(), "native-frame.json", &json);
    assert!(
        !warnings.iter().any(|w| w.contains("frame")),
        "{warnings:?}"
    );
    // Frame 13 is 0.5 s: the renderer sees the scene at that instant.
    assert_eq!(scene.camera.shutter, [0.5, 0.5]);
    assert_eq!(scene.camera.camera_to_world[0].time, 0.5);
    let times: Vec<f32> = scene.objects[0]
        .object_to_world
        .iter()
        .map(|s| s.time)
        .collect();
    assert_eq!(times, [0.0, 1.0]);
    // With a shutter of one frame at the end of the frame: (12/24 − 1/24) s to 0.5 s.
    json["motion_blur"] = serde_json::json!({"shutter": 1.0, "position": "end"});
    let (scene, _) = applied(dir.path(), "native-blur.json", &json);
    let [o, c] = scene.camera.shutter;
    assert!((o - 11.0 / 24.0).abs() < 1e-6 && c == 0.5, "{o} {c}");
}

#[test]
fn the_motion_blur_example_samples_the_scene_at_the_shutter_ends() {
    let Some(_) = common::shared("cases") else {
        return;
    };
    let blur = read_case(&cases_dir().join("boxanimated-motion-blur.json")).unwrap();
    if !blur.scene.is_file() {
        return;
    }
    let (scene, _) = case_scene(&blur).unwrap();
    let [open, close_t] = blur.shutter();
    // BoxAnimated has no key inside [14.5, 15.5]/24 s and its turn starts at 1.25 s.
    for object in &scene.objects {
        let times: Vec<f32> = object.object_to_world.iter().map(|s| s.time).collect();
        assert_eq!(times, [open, close_t], "{}", object.name);
    }
}

#[test]
fn a_case_animation_picks_one_of_the_files_animations() {
    let Some(_) = common::shared("assets") else {
        return;
    };
    let fox = assets_dir().join("gltf/khronos/Fox/glTF/Fox.gltf");
    if !fox.is_file() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut json = box_case();
    json["scene"] = serde_json::json!(fox);
    json["frame"] = serde_json::json!(14);
    let with = |name: &str, animation: Option<Value>| {
        let mut json = json.clone();
        if let Some(a) = animation {
            json["animation"] = a;
        }
        case_in(dir.path(), name, &json)
    };
    // Fox's animations are Survey, Walk and Run, in that order; the first plays by default.
    let scene = |case: Result<Case, ImportError>| case_scene(&case.unwrap()).unwrap().0;
    let default = scene(with("default.json", None));
    let survey = scene(with("survey.json", Some(serde_json::json!(0))));
    let run_by_name = scene(with("run-name.json", Some(serde_json::json!("Run"))));
    let run_by_index = scene(with("run-index.json", Some(serde_json::json!(2))));
    let walk = scene(with("walk.json", Some(serde_json::json!("Walk"))));
    assert_eq!(default, survey);
    assert_eq!(run_by_name, run_by_index);
    assert_ne!(run_by_name, survey);
    assert_ne!(run_by_name, walk);
    assert_ne!(walk, survey);

    let unknown = with("trot.json", Some(serde_json::json!("Trot"))).unwrap();
    assert_names_case(case_scene(&unknown), "trot.json", "Trot");
    let past = with("three.json", Some(serde_json::json!(3))).unwrap();
    assert_names_case(case_scene(&past), "three.json", "animation");
    assert_names_case(
        with("negative.json", Some(serde_json::json!(-1))),
        "negative.json",
        "animation",
    );
}

#[test]
fn an_obj_case_frame_turns_the_turntable_without_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    // A unit square in the z = 0 plane: nothing in an OBJ moves, but the frame sets the angle.
    let obj = dir.path().join("square.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
    let mut json = case_for(&obj);
    json["camera"] = serde_json::json!({
        "eye": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0], "yfov_deg": 40
    });
    json["turntable"] = serde_json::json!({"frames": 8});
    json["frame"] = serde_json::json!(3);
    let (scene, warnings) = applied(dir.path(), "obj-turntable.json", &json);
    assert!(
        !warnings.iter().any(|w| w.contains("frame")),
        "{warnings:?}"
    );
    // Frame 3 of 8 is a quarter turn: +Z towards +X, at (3 − 1)/24 s.
    assert!(
        close(eye_of(&scene), Vec3::new(5.0, 0.0, 0.0), 1e-5),
        "{}",
        eye_of(&scene)
    );
    let t = 2.0 / 24.0;
    assert_eq!(scene.camera.shutter, [t, t]);
}
