//! The `reyes` command line, run as a user runs it: help, renders to PNG and EXR, `info`, and
//! clean failures (non-zero exit, a message naming the culprit, no panic) on bad input.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const RENDER_FLAGS: [&str; 6] = [
    "-o",
    "--res",
    "--pixel-samples",
    "--shading-rate",
    "--bucket-size",
    "--threads",
];

/// Runs the binary with `args` in the workspace root.
fn reyes(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reyes"))
        .args(args)
        .current_dir(common::root())
        .output()
        .expect("run the reyes binary")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary directory")
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("UTF-8 temporary path")
}

/// Asserts that `out` is a clean failure whose stderr mentions every one of `mentions`.
fn assert_clean_failure(what: &str, out: &Output, mentions: &[&str]) {
    let stderr = text(&out.stderr);
    let stdout = text(&out.stdout);
    assert!(
        !out.status.success(),
        "{what}: exit status {:?}, expected failure\nstdout: {stdout}\nstderr: {stderr}",
        out.status
    );
    assert!(
        !stderr.contains("panicked") && !stdout.contains("panicked"),
        "{what}: the binary panicked\nstderr: {stderr}"
    );
    assert_ne!(
        out.status.code(),
        Some(101),
        "{what}: exit code 101 is a panic\nstderr: {stderr}"
    );
    for m in mentions {
        assert!(
            stderr.contains(m),
            "{what}: stderr does not mention `{m}`:\n{stderr}"
        );
    }
    println!("{what}: {}", stderr.trim());
}

#[test]
fn top_level_help_lists_render_flags() {
    let out = reyes(&["--help"]);
    assert!(out.status.success(), "reyes --help failed");
    let help = text(&out.stdout);
    for sub in ["render", "info"] {
        assert!(
            help.contains(sub),
            "reyes --help does not list `{sub}`:\n{help}"
        );
    }
    let missing: Vec<&str> = RENDER_FLAGS
        .iter()
        .copied()
        .filter(|f| !help.contains(f))
        .collect();
    assert!(
        missing.is_empty(),
        "reyes --help does not list the render flags {missing:?}:\n{help}"
    );
}

#[test]
fn render_help_lists_every_flag() {
    let out = reyes(&["render", "--help"]);
    assert!(out.status.success(), "reyes render --help failed");
    let help = text(&out.stdout);
    for flag in RENDER_FLAGS.iter().chain(&[
        "--output",
        "--max-grid-size",
        "--half",
        "--quiet",
        "-q",
        "--subdivide",
        "--stats-json",
    ]) {
        assert!(
            help.contains(flag),
            "reyes render --help does not list `{flag}`:\n{help}"
        );
    }
}

#[test]
fn renders_a_png_of_the_requested_size() {
    let dir = tempdir();
    let png = dir.path().join("x.png");
    let out = reyes(&[
        "render",
        "scenes/teapot.json",
        "-o",
        path_str(&png),
        "--res",
        "64x48",
        "-q",
    ]);
    assert!(out.status.success(), "render failed: {}", text(&out.stderr));
    assert!(
        out.stdout.is_empty(),
        "-q should print nothing, printed: {}",
        text(&out.stdout)
    );
    let img = image::open(&png)
        .unwrap_or_else(|e| panic!("{}: {e}", png.display()))
        .to_rgba8();
    assert_eq!(img.dimensions(), (64, 48));
    let lit = img
        .pixels()
        .filter(|p| p.0[0] > 0 || p.0[1] > 0 || p.0[2] > 0)
        .count();
    assert!(lit > 64 * 48 / 20, "only {lit} non-black pixels in the PNG");
}

#[test]
fn renders_an_exr_with_depth_and_normals() {
    let dir = tempdir();
    let exr_path = dir.path().join("x.exr");
    let out = reyes(&[
        "render",
        "scenes/teapot.json",
        "-o",
        path_str(&exr_path),
        "--res",
        "64x48",
        "-q",
    ]);
    assert!(out.status.success(), "render failed: {}", text(&out.stderr));
    let image = exr::prelude::read_all_flat_layers_from_file(&exr_path)
        .unwrap_or_else(|e| panic!("{}: {e}", exr_path.display()));
    assert_eq!(image.layer_data.len(), 1, "one layer");
    let layer = &image.layer_data[0];
    assert_eq!((layer.size.0, layer.size.1), (64, 48));
    let channel = |name: &str| -> Vec<f32> {
        layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .unwrap_or_else(|| panic!("no channel {name}"))
            .sample_data
            .values_as_f32()
            .collect()
    };
    let mut names: Vec<String> = layer
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    names.sort();
    let mut want = ["R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z"].map(String::from);
    want.sort();
    assert_eq!(names, want, "EXR channels");
    let (a, z) = (channel("A"), channel("Z"));
    let covered: Vec<usize> = (0..a.len()).filter(|&k| a[k] > 0.0).collect();
    assert!(
        covered.len() > 64 * 48 / 20,
        "only {} covered pixels",
        covered.len()
    );
    let bad: Vec<(usize, f32, f32)> = covered
        .iter()
        .filter(|&&k| !z[k].is_finite())
        .map(|&k| (k, a[k], z[k]))
        .collect();
    assert!(
        bad.is_empty(),
        "Z not finite in {} of {} pixels where A > 0 (pixel index, A, Z): {:?}",
        bad.len(),
        covered.len(),
        &bad[..bad.len().min(8)]
    );
    for name in ["R", "G", "B", "N.X", "N.Y", "N.Z"] {
        assert!(
            channel(name).iter().all(|v| v.is_finite()),
            "channel {name} has non-finite values"
        );
    }
}

/// With a box filter of width 1 a pixel's alpha comes from its own samples only, so any pixel
/// with coverage has a sample that hit, and its depth must be finite. (With the default 2-pixel
/// gaussian, alpha also gathers neighbouring pixels' samples; see the test above.)
#[test]
fn exr_depth_is_finite_where_alpha_is_with_a_box_filter() {
    let dir = tempdir();
    let mut scene: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::scene_path("teapot.json")).expect("teapot.json"),
    )
    .expect("teapot.json is JSON");
    scene["options"]["pixel_filter"] = serde_json::json!({"type": "box", "width": 1});
    scene["objects"][0]["primitive"]["path"] =
        serde_json::Value::from(path_str(&common::scene_path("teapot.bpt")));
    let scene_path = write(dir.path(), "teapot-box.json", scene.to_string().as_bytes());
    let exr_path = dir.path().join("x.exr");
    let out = reyes(&[
        "render",
        path_str(&scene_path),
        "-o",
        path_str(&exr_path),
        "--res",
        "64x48",
        "-q",
    ]);
    assert!(out.status.success(), "render failed: {}", text(&out.stderr));
    let (a, z) = read_alpha_and_depth(&exr_path);
    let covered = a.iter().filter(|&&v| v > 0.0).count();
    assert!(covered > 64 * 48 / 20, "only {covered} covered pixels");
    let bad: Vec<(usize, f32)> = (0..a.len())
        .filter(|&k| a[k] > 0.0 && !z[k].is_finite())
        .map(|k| (k, a[k]))
        .collect();
    assert!(bad.is_empty(), "Z not finite where A > 0: {bad:?}");
}

fn read_alpha_and_depth(path: &Path) -> (Vec<f32>, Vec<f32>) {
    let image = exr::prelude::read_all_flat_layers_from_file(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let layer = &image.layer_data[0];
    let channel = |name: &str| -> Vec<f32> {
        layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .unwrap_or_else(|| panic!("no channel {name}"))
            .sample_data
            .values_as_f32()
            .collect()
    };
    (channel("A"), channel("Z"))
}

#[test]
fn subdivide_turns_polygon_meshes_into_subdivision_surfaces() {
    let cube = "../shared/assets/obj/opensubdiv/control_cages/catmark_cube.obj";
    let plain = text(&reyes(&["info", cube]).stdout);
    assert!(plain.contains("polygon mesh"), "{plain}");
    let info = reyes(&["info", cube, "--subdivide"]);
    assert!(info.status.success(), "{}", text(&info.stderr));
    let info = text(&info.stdout);
    assert!(
        info.contains("subdivision mesh (6 faces, 8 points)"),
        "{info}"
    );
    let dir = tempdir();
    let png = dir.path().join("cube.png");
    let out = reyes(&[
        "render",
        cube,
        "--subdivide",
        "--res",
        "64x48",
        "-o",
        path_str(&png),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stats = text(&out.stdout);
    assert!(stats.contains("subdiv patches"), "{stats}");
}

#[test]
fn info_describes_the_teapot() {
    let out = reyes(&["info", "scenes/teapot.json"]);
    assert!(out.status.success(), "info failed: {}", text(&out.stderr));
    let info = text(&out.stdout);
    assert!(info.contains("teapot"), "no object name in:\n{info}");
    assert!(
        info.contains("32 bicubic patches"),
        "no `32 bicubic patches` in:\n{info}"
    );
}

#[test]
fn info_lists_a_gltf_files_cameras_animations_and_contents() {
    let out = reyes(&[
        "info",
        "../shared/assets/gltf/khronos/Fox/glTF-Binary/Fox.glb",
    ]);
    assert!(out.status.success(), "info failed: {}", text(&out.stderr));
    let info = text(&out.stdout);
    for expected in [
        "1 skins",
        "1 images",
        "576 faces",
        "animations: 3",
        "Walk: 0.000 s to 0.708 s",
        "cameras in the file: 0",
    ] {
        assert!(info.contains(expected), "no `{expected}` in:\n{info}");
    }
    let out = reyes(&[
        "info",
        "../shared/assets/gltf/khronos/Cameras/glTF/Cameras.gltf",
    ]);
    let info = text(&out.stdout);
    assert!(info.contains("cameras in the file: 2"), "{info}");
    assert!(info.contains("[1] unnamed (orthographic)"), "{info}");
}

/// A small valid scene, and variants of it broken in one way each.
const GOOD: &str = r#"{
  "format": "reyes-scene/1",
  "options": {"resolution": [32, 24]},
  "camera": {"look_at": {"eye": [0, 0, 5], "target": [0, 0, 0]}},
  "materials": [{"name": "m", "type": "constant", "color": [1, 1, 1]}],
  "objects": [
    {"name": "quad", "material": "m", "primitive": {
      "type": "polygon_mesh",
      "points": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
      "face_vertex_counts": [4],
      "face_vertex_indices": [0, 1, 2, 3]}},
    {"name": "patch", "primitive": {
      "type": "bilinear_patches",
      "points": [[-2, -2, -1], [2, -2, -1], [-2, 2, -1], [2, 2, -1]]}}
  ]
}"#;

fn write(dir: &Path, name: &str, contents: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, contents).expect("write test file");
    p
}

/// Renders `scene` to a PNG in `dir` with `extra` arguments.
fn render_file(dir: &Path, scene: &Path, extra: &[&str]) -> Output {
    let png = dir.join("out.png");
    let mut args = vec!["render", path_str(scene), "-o", path_str(&png), "-q"];
    args.extend_from_slice(extra);
    reyes(&args)
}

#[test]
fn the_base_scene_of_the_failure_tests_renders() {
    let dir = tempdir();
    let scene = write(dir.path(), "good.json", GOOD.as_bytes());
    let out = render_file(dir.path(), &scene, &[]);
    assert!(
        out.status.success(),
        "the valid scene fails: {}",
        text(&out.stderr)
    );
    assert!(dir.path().join("out.png").exists());
}

/// `--stats-json` writes the render statistics as one JSON object, with `-q` too: counters as
/// integers (the buckets the resolution and bucket size imply), times in seconds, warnings as an
/// array and the derived figures of the text report.
#[test]
fn stats_json_holds_the_render_statistics() {
    let dir = tempdir();
    let scene = write(dir.path(), "good.json", GOOD.as_bytes());
    let json_path = dir.path().join("stats.json");
    // 32×24 pixels in 8-pixel buckets: 4 × 3 buckets.
    let out = render_file(
        dir.path(),
        &scene,
        &["--bucket-size", "8", "--stats-json", path_str(&json_path)],
    );
    assert!(out.status.success(), "render failed: {}", text(&out.stderr));
    assert!(
        out.stdout.is_empty(),
        "-q should print nothing, printed: {}",
        text(&out.stdout)
    );
    let contents = std::fs::read_to_string(&json_path).expect("the statistics file");
    let stats: serde_json::Value = serde_json::from_str(&contents)
        .unwrap_or_else(|e| panic!("{}: {e}\n{contents}", json_path.display()));
    let count = |key: &str| {
        stats[key]
            .as_u64()
            .unwrap_or_else(|| panic!("`{key}` is not an integer in {contents}"))
    };
    let seconds = |key: &str| {
        stats[key]
            .as_f64()
            .unwrap_or_else(|| panic!("`{key}` is not a number in {contents}"))
    };
    assert_eq!(count("buckets"), 12, "{contents}");
    assert_eq!(
        count("primitives"),
        2,
        "a quad and a bilinear patch: {contents}"
    );
    assert!(count("micropolygons") > 0, "{contents}");
    assert!(count("grids") > 0, "{contents}");
    assert!(count("sample_tests") > 0, "{contents}");
    assert!(count("peak_grid_bytes") > 0, "{contents}");
    assert!(seconds("render_time_s") > 0.0, "{contents}");
    assert!(
        seconds("render_time_s") < 60.0,
        "seconds, not milliseconds: {contents}"
    );
    assert!(seconds("covered_pixels") > 0.0, "{contents}");
    assert!(
        seconds("micropolygons_per_covered_pixel") > 0.0,
        "{contents}"
    );
    assert!(stats["warnings"].is_array(), "{contents}");
    // Without -q the text report still comes, and names the file written.
    let loud = dir.path().join("loud.json");
    let png = dir.path().join("loud.png");
    let out = reyes(&[
        "render",
        path_str(&scene),
        "-o",
        path_str(&png),
        "--stats-json",
        path_str(&loud),
    ]);
    assert!(out.status.success(), "render failed: {}", text(&out.stderr));
    let report = text(&out.stdout);
    assert!(report.contains("micropolygons"), "{report}");
    assert!(
        report.contains(&format!("wrote {}", loud.display())),
        "{report}"
    );
    let loud: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&loud).expect("stats")).expect("JSON");
    assert_eq!(
        loud["micropolygons"], stats["micropolygons"],
        "the same scene"
    );
}

#[test]
fn missing_file_fails_cleanly() {
    let dir = tempdir();
    let scene = dir.path().join("missing.json");
    let out = render_file(dir.path(), &scene, &[]);
    assert_clean_failure("missing file", &out, &["missing.json"]);
    let out = reyes(&["info", path_str(&scene)]);
    assert_clean_failure("info on a missing file", &out, &["missing.json"]);
}

#[test]
fn truncated_json_fails_cleanly() {
    let dir = tempdir();
    let scene = write(
        dir.path(),
        "truncated.json",
        &GOOD.as_bytes()[..GOOD.len() / 2],
    );
    let out = render_file(dir.path(), &scene, &[]);
    assert_clean_failure("truncated JSON", &out, &["truncated.json"]);
}

#[test]
fn unknown_field_fails_cleanly() {
    let dir = tempdir();
    let text = GOOD.replace(r#""name": "quad","#, r#""name": "quad", "colour": 3,"#);
    assert_ne!(text, GOOD);
    let scene = write(dir.path(), "unknown-field.json", text.as_bytes());
    let out = render_file(dir.path(), &scene, &[]);
    assert_clean_failure("unknown field", &out, &["unknown-field.json", "colour"]);
}

#[test]
fn nan_in_points_fails_cleanly() {
    let dir = tempdir();
    // JSON has no NaN: written as a bare word it is a syntax error.
    let text = GOOD.replace("[1, -1, 0]", "[1, NaN, 0]");
    assert_ne!(text, GOOD);
    let scene = write(dir.path(), "nan.json", text.as_bytes());
    let out = render_file(dir.path(), &scene, &[]);
    assert_clean_failure("NaN in points", &out, &["nan.json"]);
    // A number too big for an f32 becomes infinite.
    let text = GOOD.replace("[1, -1, 0]", "[1, 1e39, 0]");
    let scene = write(dir.path(), "huge.json", text.as_bytes());
    let out = render_file(dir.path(), &scene, &[]);
    assert_clean_failure("1e39 in points", &out, &["huge.json", "points"]);
    // A NaN read from a binary buffer.
    let mut bytes = Vec::new();
    for v in [
        -1.0f32,
        -1.0,
        0.0,
        1.0,
        f32::NAN,
        0.0,
        1.0,
        1.0,
        0.0,
        -1.0,
        1.0,
        0.0,
    ] {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    write(dir.path(), "quad.bin", &bytes);
    let text = GOOD.replace(
        r#""points": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]"#,
        r#""points": {"buffer": "quad.bin", "count": 4}"#,
    );
    assert_ne!(text, GOOD);
    let scene = write(dir.path(), "nan-buffer.json", text.as_bytes());
    let out = render_file(dir.path(), &scene, &[]);
    assert_clean_failure("NaN in a buffer", &out, &["nan-buffer.json", "points[1]"]);
}

#[test]
fn out_of_range_face_index_fails_cleanly() {
    let dir = tempdir();
    let text = GOOD.replace("[0, 1, 2, 3]", "[0, 1, 2, 7]");
    assert_ne!(text, GOOD);
    let scene = write(dir.path(), "bad-index.json", text.as_bytes());
    let out = render_file(dir.path(), &scene, &[]);
    assert_clean_failure("face index out of range", &out, &["bad-index.json", "7"]);
}

#[test]
fn bad_flag_values_fail_cleanly() {
    let dir = tempdir();
    let scene = write(dir.path(), "good.json", GOOD.as_bytes());
    for (args, mention) in [
        (&["--res", "0x10"][..], "0x10"),
        (&["--res", "abc"][..], "abc"),
        (&["--res", "64"][..], "64"),
        (&["--threads", "0"][..], "--threads"),
        (&["--pixel-samples", "0"][..], "--pixel-samples"),
        (&["--shading-rate=-1"][..], "--shading-rate -1"),
        (&["--shading-rate", "nan"][..], "--shading-rate NaN"),
        (&["--shading-rate", "0"][..], "--shading-rate 0"),
        (&["--bucket-size", "0"][..], "--bucket-size"),
    ] {
        let out = render_file(dir.path(), &scene, args);
        assert_clean_failure(&format!("{args:?}"), &out, &[mention]);
    }
}

#[test]
fn unknown_output_format_fails_cleanly() {
    let dir = tempdir();
    let scene = write(dir.path(), "good.json", GOOD.as_bytes());
    let tif = dir.path().join("out.tif");
    let out = reyes(&["render", path_str(&scene), "-o", path_str(&tif), "-q"]);
    assert_clean_failure("-o out.tif", &out, &["out.tif"]);
    assert!(!tif.exists(), "out.tif was written");
}

#[test]
fn bad_bpt_line_fails_cleanly() {
    let dir = tempdir();
    let original = std::fs::read_to_string(common::scene_path("teapot.bpt")).expect("teapot.bpt");
    let mut lines: Vec<&str> = original.lines().collect();
    // Line 5 is the third point of the first patch.
    assert_eq!(lines[4].split_whitespace().count(), 3);
    lines[4] = "0.784 minus-1.4 2.4";
    let scene = write(dir.path(), "bad-line.bpt", lines.join("\n").as_bytes());
    let out = render_file(dir.path(), &scene, &[]);
    assert_clean_failure("bad .bpt line", &out, &["bad-line.bpt", "5"]);
    let out = reyes(&["info", path_str(&scene)]);
    assert_clean_failure("info on a bad .bpt line", &out, &["bad-line.bpt", "5"]);
}

/// The asset flags reach the importers: `--camera` picks a glTF camera, `--up z` and `--scale`
/// place an OBJ, and flags that do not apply to a format are reported, not silently dropped.
#[test]
fn asset_flags_reach_the_importers() {
    let cameras = "../shared/assets/gltf/khronos/Cameras/glTF/Cameras.gltf";
    let first = text(&reyes(&["info", cameras]).stdout);
    let second = reyes(&["info", cameras, "--camera", "1"]);
    assert!(second.status.success(), "{}", text(&second.stderr));
    let second = text(&second.stdout);
    let camera_line = |info: &str| {
        info.lines()
            .find(|l| l.starts_with("camera:"))
            .unwrap_or("")
            .to_string()
    };
    assert!(camera_line(&first).contains("Perspective"), "{first}");
    assert!(camera_line(&second).contains("Orthographic"), "{second}");
    let missing = reyes(&["info", cameras, "--camera", "7"]);
    assert_clean_failure(
        "camera index out of range",
        &missing,
        &["Cameras.gltf", "cameras[7]"],
    );

    let bad_scale = reyes(&[
        "info",
        "../shared/assets/obj/suzanne/suzanne.obj",
        "--scale",
        "0",
    ]);
    assert_clean_failure("negative scale", &bad_scale, &["--scale"]);
    let not_gltf = reyes(&["info", "scenes/teapot.json", "--camera", "0"]);
    assert!(not_gltf.status.success());
    assert!(text(&not_gltf.stderr).contains("apply to glTF files only"));
}

/// `--frame` evaluates a glTF animation at (F − 1)/24 s, and `info` lists animation ranges.
#[test]
fn frame_flag_poses_a_gltf_animation() {
    let file = "../shared/assets/gltf/khronos/BoxAnimated/glTF-Embedded/BoxAnimated.gltf";
    let info = reyes(&["info", file]);
    assert!(info.status.success(), "{}", text(&info.stderr));
    let info = text(&info.stdout);
    assert!(info.contains("animations: 1"), "{info}");
    assert!(info.contains("to 3.708 s"), "{info}");
    let dir = tempdir();
    let render_frame = |frame: &str| {
        let out = dir.path().join(format!("f{frame}.png"));
        let run = reyes(&[
            "render",
            file,
            "--frame",
            frame,
            "-o",
            path_str(&out),
            "--res",
            "64x48",
            "-q",
        ]);
        assert!(run.status.success(), "{}", text(&run.stderr));
        image::open(&out).expect("png").to_rgba8().into_raw()
    };
    let (first, later, again) = (render_frame("1"), render_frame("30"), render_frame("1"));
    assert_eq!(first, again, "the same frame renders the same");
    assert_ne!(first, later, "the animation moves the inner box");
}

/// `--case` renders a reference case: its resolution, camera and lights, with flags on top.
#[test]
fn case_flag_renders_a_reference_case() {
    let dir = tempdir();
    let case = "../shared/cases/cornell-box.json";
    let out = dir.path().join("case.png");
    let run = reyes(&["render", "--case", case, "-o", path_str(&out), "-q"]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    let png = image::open(&out).expect("png").to_rgba8();
    assert_eq!(png.dimensions(), (320, 240), "the case's resolution");
    assert!(
        png.pixels().any(|p| p.0[0] > 100 && p.0[1] < 60),
        "the red wall is seen"
    );
    let small = dir.path().join("small.png");
    let run = reyes(&[
        "render",
        "--case",
        case,
        "--res",
        "80x60",
        "-o",
        path_str(&small),
        "-q",
    ]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    assert_eq!(
        image::open(&small).expect("png").to_rgba8().dimensions(),
        (80, 60)
    );
    let both = reyes(&[
        "render",
        "scenes/teapot.json",
        "--case",
        case,
        "-o",
        path_str(&out),
    ]);
    assert_clean_failure("a scene and a case", &both, &["--case"]);
    let missing = reyes(&[
        "render",
        "--case",
        "nowhere/case.json",
        "-o",
        path_str(&out),
    ]);
    assert_clean_failure("missing case", &missing, &["nowhere/case.json"]);
    let framed = reyes(&[
        "render",
        "--case",
        case,
        "--frame",
        "3",
        "-o",
        path_str(&out),
    ]);
    assert_clean_failure(
        "asset flags with a case",
        &framed,
        &["--frame", "cornell-box.json"],
    );
}
