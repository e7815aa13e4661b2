//! The `reyes` command line, run as a user runs it: help, renders to PNG and EXR, `info`, and
//! clean failures (non-zero exit, a message naming the culprit, no panic) on bad input.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

const RENDER_FLAGS: [&str; 6] = [
    "-o",
    "--res",
    "--pixel-samples",
    "--shading-rate",
    "--bucket-size",
    "--threads",
];

use common::reyes;

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary directory")
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("UTF-8 temporary path")
}

/// `../shared/SUB/REL` as an argument for the binary, or `None` (noted on stderr) on a clone
/// without the shared folder, so the test returns early.
fn shared(sub: &str, rel: &str) -> Option<String> {
    common::shared(sub).map(|dir| dir.join(rel).to_string_lossy().into_owned())
}

/// Renders `scene` to `out` at 64×48 pixels, quietly, with `extra` arguments, and asserts that
/// the render succeeds.
fn render_small(scene: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["render", scene, "-o", path_str(out), "--res", "64x48", "-q"];
    args.extend_from_slice(extra);
    let run = reyes(&args);
    assert!(run.status.success(), "render failed: {}", text(&run.stderr));
    run
}

/// Exit status of a usage error: clap's own, and flag values refused before rendering.
const USAGE: i32 = 2;
/// Exit status of a read, render or write that failed.
const FAILED: i32 = 1;

/// Asserts that `out` is a clean failure with exit status `code` whose stderr mentions every one
/// of `mentions`.
fn assert_failure(what: &str, out: &Output, code: i32, mentions: &[&str]) {
    assert_clean_failure(what, out, mentions);
    assert_eq!(
        out.status.code(),
        Some(code),
        "{what}: exit status\nstderr: {}",
        text(&out.stderr)
    );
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
        "--exr-compression",
        "--quiet",
        "-q",
        "--subdivide",
        "--stats-json",
        "--filter",
        "--seed",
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
    let out = render_small("scenes/teapot.json", &png, &[]);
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
fn exr_compression_is_chosen_by_openexr_names() {
    let dir = tempdir();
    let size = |name: &str| {
        let path = dir.path().join(format!("{name}.exr"));
        render_small("scenes/teapot.json", &path, &["--exr-compression", name]);
        let layers = exr::prelude::read_all_flat_layers_from_file(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let compression = layers.layer_data[0].encoding.compression;
        (std::fs::metadata(&path).unwrap().len(), compression)
    };
    use exr::prelude::Compression;
    let (zip, zips, none) = (size("zip"), size("zips"), size("none"));
    assert_eq!(
        (zip.1, zips.1, none.1),
        (
            Compression::ZIP16,
            Compression::ZIP1,
            Compression::Uncompressed
        )
    );
    // 64×48 pixels of 8 float channels stored: 98,304 bytes and the header; ZIP less.
    assert!(
        none.0 > 98_304 && zips.0 < none.0 && zip.0 < zips.0,
        "{zip:?} {zips:?} {none:?}"
    );
    let bad = reyes(&["render", "scenes/teapot.json", "--exr-compression", "piz"]);
    assert_failure(
        "--exr-compression piz",
        &bad,
        USAGE,
        &["piz", "none, zips, zip"],
    );
}

#[test]
fn renders_an_exr_with_depth_and_normals() {
    let dir = tempdir();
    let exr_path = dir.path().join("x.exr");
    render_small("scenes/teapot.json", &exr_path, &[]);
    let exr = read_exr(&exr_path);
    assert_eq!(exr.size, (64, 48));
    let channel = |name: &str| exr.channel(name).to_vec();
    let mut names: Vec<String> = exr.channels.iter().map(|(name, _)| name.clone()).collect();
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
    render_small(path_str(&scene_path), &exr_path, &[]);
    let (a, z) = read_alpha_and_depth(&exr_path);
    let covered = a.iter().filter(|&&v| v > 0.0).count();
    assert!(covered > 64 * 48 / 20, "only {covered} covered pixels");
    let bad: Vec<(usize, f32)> = (0..a.len())
        .filter(|&k| a[k] > 0.0 && !z[k].is_finite())
        .map(|k| (k, a[k]))
        .collect();
    assert!(bad.is_empty(), "Z not finite where A > 0: {bad:?}");
}

/// The single layer of an EXR file the renderer wrote.
struct Exr {
    /// Width and height in pixels.
    size: (usize, usize),
    /// Every channel, by name, as f32s in scanline order.
    channels: Vec<(String, Vec<f32>)>,
}

impl Exr {
    /// The channel called `name`; panics if there is none.
    fn channel(&self, name: &str) -> &[f32] {
        self.channels
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, values)| values.as_slice())
            .unwrap_or_else(|| panic!("no channel {name}"))
    }
}

/// Reads an EXR file the renderer wrote; it must hold one layer.
fn read_exr(path: &Path) -> Exr {
    let image = exr::prelude::read_all_flat_layers_from_file(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(image.layer_data.len(), 1, "one layer");
    let layer = &image.layer_data[0];
    Exr {
        size: (layer.size.0, layer.size.1),
        channels: layer
            .channel_data
            .list
            .iter()
            .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
            .collect(),
    }
}

/// The alpha and depth channels of an EXR file the renderer wrote.
fn read_alpha_and_depth(path: &Path) -> (Vec<f32>, Vec<f32>) {
    let exr = read_exr(path);
    (exr.channel("A").to_vec(), exr.channel("Z").to_vec())
}

#[test]
fn subdivide_turns_polygon_meshes_into_subdivision_surfaces() {
    let Some(cube) = shared("assets", "obj/opensubdiv/control_cages/catmark_cube.obj") else {
        return;
    };
    let cube = cube.as_str();
    let plain = text(&reyes(&["info", cube]).stdout);
    assert!(plain.contains(": polygon mesh, 6 faces"), "{plain}");
    let info = reyes(&["info", cube, "--subdivide"]);
    assert!(info.status.success(), "{}", text(&info.stderr));
    let info = text(&info.stdout);
    assert!(
        info.contains("subdivision mesh, 6 faces, 8 points"),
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

/// `reyes info` on the teapot scene reads as a summary: the camera's field of view, place and
/// look direction in metres, the lights' power with units, the material's colours, the object's
/// counts and bound, the options, and no Rust debug structures.
#[test]
fn info_describes_the_teapot() {
    let out = reyes(&["info", "scenes/teapot.json"]);
    assert!(out.status.success(), "info failed: {}", text(&out.stderr));
    let info = text(&out.stdout);
    for expected in [
        "camera: perspective, 40° vertical field of view, at (6, 4.5, 7.5) m looking along (-0.576, -0.321, -0.752)",
        "near 0.1 m, far 100 m",
        "lights: 2",
        "  point light, 4000 W, colour (1, 0.97, 0.92), at (-3, 8, 7) m, shadows",
        "  distant light, 0.5 W/m², colour (0.85, 0.9, 1), travelling along (-0.9",
        "materials: 1",
        "  red-plastic: plastic, colour (0.8, 0.12, 0.08), specular colour (1, 1, 1), kd 0.8, \
         ks 0.5, roughness 0.1",
        "objects: 1",
        "  teapot: bicubic patches, 32 patches, 512 points, bound (",
        "material red-plastic → 32 primitives",
        "options: 640×480 pixels, 4×4 pixel samples, shading rate 1, gaussian filter 2 pixels wide",
        "primitives: 32 bicubic patches, 0 bilinear patches",
    ] {
        assert!(info.contains(expected), "no `{expected}` in:\n{info}");
    }
    for debug in ["{", "Vec3(", "Perspective", "Some("] {
        assert!(!info.contains(debug), "`{debug}` in:\n{info}");
    }
}

/// `reyes info --json` is the same summary as one JSON object, with units in the field names.
#[test]
fn info_json_summarises_the_teapot() {
    let out = reyes(&["info", "scenes/teapot.json", "--json"]);
    assert!(out.status.success(), "info failed: {}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let v: serde_json::Value =
        serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}:\n{stdout}"));
    let f = |x: &serde_json::Value| x.as_f64().unwrap_or_else(|| panic!("{x} in {stdout}"));
    let camera = &v["camera"];
    assert_eq!(camera["projection"], "perspective");
    assert_eq!(f(&camera["vertical_fov_deg"]), 40.0);
    let vector = |x: &serde_json::Value| -> Vec<f64> {
        x.as_array().expect("an array").iter().map(f).collect()
    };
    let position = vector(&camera["position_m"]);
    for (p, w) in position.iter().zip([6.0, 4.5, 7.5]) {
        assert!((p - w).abs() < 1e-5, "position_m {position:?}");
    }
    // Towards the target (0.25, 1.3, 0): (-5.75, -3.2, -7.5), normalised.
    let look = vector(&camera["look_direction"]);
    let want = [-5.75, -3.2, -7.5f64];
    let len = want.iter().map(|w| w * w).sum::<f64>().sqrt();
    for (l, w) in look.iter().zip(want) {
        assert!((l - w / len).abs() < 1e-4, "look_direction {look:?}");
    }
    assert_eq!(f(&camera["near_m"]), 0.1, "the shortest decimal of the f32");
    assert!(camera.get("shutter_s").is_none() && camera.get("fstop").is_none());
    let lights = v["lights"].as_array().expect("lights");
    assert_eq!(lights.len(), 2);
    assert_eq!(lights[0]["type"], "point");
    assert_eq!(f(&lights[0]["power_w"]), 4000.0);
    assert_eq!(lights[0]["shadows"], true);
    assert_eq!(lights[1]["type"], "distant");
    assert_eq!(f(&lights[1]["irradiance_w_m2"]), 0.5);
    let material = &v["materials"][0];
    assert_eq!(material["name"], "red-plastic");
    assert_eq!(material["model"], "plastic");
    assert_eq!(material["color"], serde_json::json!([0.8, 0.12, 0.08]));
    assert_eq!(material["textures"], serde_json::json!([]));
    let teapot = &v["objects"][0];
    assert_eq!(teapot["name"], "teapot");
    assert_eq!(teapot["primitive"], "bicubic patches");
    assert_eq!(teapot["patches"], 32);
    assert_eq!(teapot["points"], 512);
    assert_eq!(teapot["renderer_primitives"], 32);
    let [lo, hi] = [0, 1].map(|k| teapot["bound_m"][k].as_array().expect("bound_m").clone());
    assert!(lo.iter().zip(&hi).all(|(a, b)| f(a) < f(b)), "{teapot}");
    let options = &v["options"];
    assert_eq!(options["resolution"], serde_json::json!([640, 480]));
    assert_eq!(options["pixel_samples"], serde_json::json!([4, 4]));
    assert_eq!(f(&options["shading_rate"]), 1.0);
    assert_eq!(options["pixel_filter"]["type"], "gaussian");
    assert_eq!(
        options["pixel_filter"]["width"],
        serde_json::json!([2.0, 2.0])
    );
    assert_eq!(v["primitives"]["bicubic_patches"], 32);
}

#[test]
fn info_lists_a_gltf_files_cameras_animations_and_contents() {
    let Some(fox) = shared("assets", "gltf/khronos/Fox/glTF-Binary/Fox.glb") else {
        return;
    };
    let cameras = shared("assets", "gltf/khronos/Cameras/glTF/Cameras.gltf").expect("assets");
    let out = reyes(&["info", &fox]);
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
    let out = reyes(&["info", &cameras]);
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

/// A native scene moving over its shutter.
const MOVING: &str = r#"{
  "format": "reyes-scene/1",
  "options": {"resolution": [32, 24]},
  "camera": {"look_at": {"eye": [0, 0, 5], "target": [0, 0, 0]}, "shutter": [0, 0.04]},
  "materials": [{"name": "m", "type": "constant", "color": [1, 1, 1]}],
  "objects": [
    {"name": "quad", "material": "m",
     "transform_samples": [{"time": 0, "translation": [-1, 0, 0]},
                           {"time": 0.04, "translation": [1, 0, 0]}],
     "primitive": {
      "type": "polygon_mesh",
      "points": [[-0.5, -0.5, 0], [0.5, -0.5, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0]],
      "face_vertex_counts": [4],
      "face_vertex_indices": [0, 1, 2, 3]}}
  ]
}"#;

/// The shutter and lens flags reach the hider: a scene's own motion is blurred unless
/// `--no-motion-blur`, `--shutter` opens a still scene's shutter (nothing moves, so nothing is
/// sampled in time), and `--fstop` with `--focus-distance` samples the lens.
#[test]
fn shutter_and_lens_flags_reach_the_hider() {
    let dir = tempdir();
    let good = write(dir.path(), "good.json", GOOD.as_bytes());
    let moving = write(dir.path(), "moving.json", MOVING.as_bytes());
    let json_path = dir.path().join("stats.json");
    let sampled_in_5d = |scene: &Path, extra: &[&str]| {
        let mut args = extra.to_vec();
        args.extend(["--stats-json", path_str(&json_path)]);
        let out = render_file(dir.path(), scene, &args);
        assert!(out.status.success(), "{extra:?}: {}", text(&out.stderr));
        let stats: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json_path).expect("stats")).unwrap();
        stats["moving_grids"].as_u64().expect("moving_grids")
    };
    assert!(
        sampled_in_5d(&moving, &[]) > 0,
        "the scene's motion is not blurred"
    );
    assert_eq!(sampled_in_5d(&moving, &["--no-motion-blur"]), 0);
    assert_eq!(sampled_in_5d(&good, &["--shutter", "-0.25", "0.25"]), 0);
    assert!(sampled_in_5d(&good, &["--fstop", "1", "--focus-distance", "1"]) > 0);
}

/// `--seed` moves the sample pattern: a moving quad's streak (sampled in x, y and time) comes
/// out bit for bit the same under one seed, differs under another in pixels of the streak only,
/// and the default is the scene's own seed (0 here), as `--seed 0` is.
#[test]
fn seed_flag_moves_the_samples_and_repeats_bit_for_bit() {
    let dir = tempdir();
    let moving = write(dir.path(), "moving.json", MOVING.as_bytes());
    let render = |name: &str, extra: &[&str]| {
        let exr = dir.path().join(name);
        let mut args = vec!["render", path_str(&moving), "-o", path_str(&exr), "-q"];
        args.extend_from_slice(extra);
        let out = reyes(&args);
        assert!(out.status.success(), "{extra:?}: {}", text(&out.stderr));
        let image = read_exr(&exr);
        (image.channel("R").to_vec(), image.channel("A").to_vec())
    };
    let (first, alpha) = render("a.exr", &["--seed", "7"]);
    let (again, _) = render("b.exr", &["--seed", "7"]);
    let (other, _) = render("c.exr", &["--seed", "8"]);
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&first), bits(&again), "one seed, two renders");
    let streak = alpha.iter().filter(|&&a| a > 0.0 && a < 1.0).count();
    let differ: Vec<usize> = (0..first.len()).filter(|&i| first[i] != other[i]).collect();
    assert!(
        differ.len() * 2 > streak,
        "seeds 7 and 8 differ in {} pixels of a {streak}-pixel streak",
        differ.len()
    );
    assert!(
        differ.iter().all(|&i| alpha[i] > 0.0 || other[i] != 0.0),
        "another seed changed pixels the quad never reaches"
    );
    let (default, _) = render("d.exr", &[]);
    let (zero, _) = render("e.exr", &["--seed", "0"]);
    assert_eq!(
        bits(&default),
        bits(&zero),
        "the scene's seed is the default"
    );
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

/// `GOOD` with `from` replaced by `to`; fails unless `from` is in `GOOD`, so the variant
/// really is broken.
fn good_with(from: &str, to: &str) -> Vec<u8> {
    let text = GOOD.replace(from, to);
    assert_ne!(text, GOOD, "`{from}` is not in the base scene");
    text.into_bytes()
}

/// The quad's four points as a binary buffer of little-endian f32s, the second point's y NaN.
fn quad_buffer_with_a_nan() -> Vec<u8> {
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
    bytes
}

/// scenes/teapot.bpt with a word where line 5 (the third point of the first patch) has a
/// number.
fn teapot_bpt_with_a_bad_line() -> Vec<u8> {
    let original = std::fs::read_to_string(common::scene_path("teapot.bpt")).expect("teapot.bpt");
    let mut lines: Vec<&str> = original.lines().collect();
    assert_eq!(lines[4].split_whitespace().count(), 3);
    lines[4] = "0.784 minus-1.4 2.4";
    lines.join("\n").into_bytes()
}

/// An input file broken in one way, for [`broken_inputs_fail_cleanly`].
struct BrokenInput {
    /// What is broken, for the messages.
    what: &'static str,
    /// The file's name.
    name: &'static str,
    /// Its contents; `None`: the file does not exist.
    contents: Option<Vec<u8>>,
    /// Whether `reyes info` is checked on it too.
    check_info: bool,
    /// What stderr must mention.
    mentions: &'static [&'static str],
}

/// Broken input files fail cleanly, naming the file and the culprit.
#[test]
fn broken_inputs_fail_cleanly() {
    let dir = tempdir();
    // Read by the "NaN in a buffer" scene.
    write(dir.path(), "quad.bin", &quad_buffer_with_a_nan());
    let broken = |what, name, contents, mentions| BrokenInput {
        what,
        name,
        contents: Some(contents),
        check_info: false,
        mentions,
    };
    let cases = [
        BrokenInput {
            what: "a missing file",
            name: "missing.json",
            contents: None,
            check_info: true,
            mentions: &["missing.json"],
        },
        broken(
            "truncated JSON",
            "truncated.json",
            GOOD.as_bytes()[..GOOD.len() / 2].to_vec(),
            &["truncated.json"],
        ),
        broken(
            "unknown field",
            "unknown-field.json",
            good_with(r#""name": "quad","#, r#""name": "quad", "colour": 3,"#),
            &["unknown-field.json", "colour"],
        ),
        // JSON has no NaN: written as a bare word it is a syntax error.
        broken(
            "NaN in points",
            "nan.json",
            good_with("[1, -1, 0]", "[1, NaN, 0]"),
            &["nan.json"],
        ),
        // A number too big for an f32 becomes infinite.
        broken(
            "1e39 in points",
            "huge.json",
            good_with("[1, -1, 0]", "[1, 1e39, 0]"),
            &["huge.json", "points"],
        ),
        // A NaN read from a binary buffer.
        broken(
            "NaN in a buffer",
            "nan-buffer.json",
            good_with(
                r#""points": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]"#,
                r#""points": {"buffer": "quad.bin", "count": 4}"#,
            ),
            &["nan-buffer.json", "points[1]"],
        ),
        broken(
            "face index out of range",
            "bad-index.json",
            good_with("[0, 1, 2, 3]", "[0, 1, 2, 7]"),
            &["bad-index.json", "7"],
        ),
        BrokenInput {
            what: "a bad .bpt line",
            name: "bad-line.bpt",
            contents: Some(teapot_bpt_with_a_bad_line()),
            check_info: true,
            mentions: &["bad-line.bpt", "5"],
        },
    ];
    for case in cases {
        let scene = match &case.contents {
            Some(bytes) => write(dir.path(), case.name, bytes),
            None => dir.path().join(case.name),
        };
        let out = render_file(dir.path(), &scene, &[]);
        assert_failure(case.what, &out, FAILED, case.mentions);
        if case.check_info {
            let out = reyes(&["info", path_str(&scene)]);
            let what = format!("info on {}", case.what);
            assert_failure(&what, &out, FAILED, case.mentions);
        }
    }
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
        (&["--seed=-1"][..], "--seed"),
        (&["--seed", "4294967296"][..], "--seed"),
        (&["--shading-rate=-1"][..], "--shading-rate -1"),
        (&["--shading-rate", "nan"][..], "--shading-rate NaN"),
        (&["--shading-rate", "0"][..], "--shading-rate 0"),
        (&["--bucket-size", "0"][..], "--bucket-size"),
        (&["--motion-factor=-1"][..], "--motion-factor -1"),
        (&["--time-intervals", "12"][..], "--time-intervals 12"),
        (&["--time-intervals", "0"][..], "--time-intervals 0"),
        (&["--shutter", "1", "0"][..], "--shutter 1 0"),
        (&["--shutter", "0", "inf"][..], "--shutter"),
        (&["--fstop", "0", "--focus-distance", "2"][..], "--fstop 0"),
        (&["--fstop", "2"][..], "--focus-distance"),
        (
            &["--focus-distance", "-1", "--fstop", "2"][..],
            "--focus-distance -1",
        ),
        (&["--filter", "lanczos"][..], "unknown filter 'lanczos'"),
        (&["--filter", "box:wide"][..], "'wide' is not a number"),
        (&["--filter", "box:0"][..], "--filter width"),
        (&["--filter", "gaussian:-2"][..], "must be positive"),
        (&["--filter", "mitchell:65"][..], "at most 64"),
        (&["--filter", "box:nan"][..], "--filter width"),
    ] {
        let out = render_file(dir.path(), &scene, args);
        assert_failure(&format!("{args:?}"), &out, USAGE, &[mention]);
    }
}

/// `--filter box:1` replaces the scene's default 2-pixel gaussian, so edges come out sharper:
/// the image changes. A name alone takes the shape's own width, which is a valid render too.
#[test]
fn filter_flag_sets_the_pixel_filter() {
    let dir = tempdir();
    let scene = write(dir.path(), "good.json", GOOD.as_bytes());
    let pixels = |extra: &[&str]| {
        let out = render_file(dir.path(), &scene, extra);
        assert!(out.status.success(), "{extra:?}: {}", text(&out.stderr));
        image::open(dir.path().join("out.png"))
            .expect("png")
            .to_rgba8()
            .into_raw()
    };
    let gaussian = pixels(&[]);
    assert_eq!(gaussian, pixels(&["--filter", "gaussian"]), "the default");
    assert_ne!(gaussian, pixels(&["--filter", "box:1"]));
    assert_ne!(gaussian, pixels(&["--filter", "catmull-rom"]));
    assert_ne!(gaussian, pixels(&["--filter", "blackman-harris:3x2"]));
}

/// Exit statuses, as `reyes --help` documents them: 2 for a usage error (an unknown flag, a bad
/// `--res`), 1 for an input that cannot be read or an output that cannot be written.
#[test]
fn exit_statuses_tell_usage_errors_from_failed_renders() {
    let dir = tempdir();
    let help = text(&reyes(&["--help"]).stdout);
    assert!(help.contains("Exit status"), "{help}");
    let good = write(dir.path(), "good.json", GOOD.as_bytes());
    let out = render_file(dir.path(), &good, &["--no-such-flag"]);
    assert_failure("an unknown flag", &out, USAGE, &["--no-such-flag"]);
    let out = render_file(dir.path(), &good, &["--res", "big"]);
    assert_failure("a bad --res", &out, USAGE, &["--res", "big"]);
    let out = reyes(&["info", path_str(&good), "--json=yes"]);
    assert_failure("a value for a switch", &out, USAGE, &["--json"]);
    let malformed = write(
        dir.path(),
        "malformed.json",
        b"{\"format\": \"reyes-scene/1\",",
    );
    let out = render_file(dir.path(), &malformed, &[]);
    assert_failure("a malformed scene", &out, FAILED, &["malformed.json"]);
    let out = reyes(&["info", path_str(&malformed)]);
    assert_failure(
        "info on a malformed scene",
        &out,
        FAILED,
        &["malformed.json"],
    );
    // The output's folder does not exist: the write fails after the render.
    let nowhere = dir.path().join("no-such-folder/out.png");
    let out = reyes(&["render", path_str(&good), "-o", path_str(&nowhere), "-q"]);
    assert_failure("an unwritable output", &out, FAILED, &["no-such-folder"]);
}

#[test]
fn unknown_output_format_fails_cleanly() {
    let dir = tempdir();
    let scene = write(dir.path(), "good.json", GOOD.as_bytes());
    let tif = dir.path().join("out.tif");
    let out = reyes(&["render", path_str(&scene), "-o", path_str(&tif), "-q"]);
    assert_failure("-o out.tif", &out, USAGE, &["out.tif"]);
    assert!(!tif.exists(), "out.tif was written");
}

/// The asset flags reach the importers: `--camera` picks a glTF camera, `--up z` and `--scale`
/// place an OBJ, and flags that do not apply to a format are reported, not silently dropped.
#[test]
fn asset_flags_reach_the_importers() {
    let not_gltf = reyes(&["info", "scenes/teapot.json", "--camera", "0"]);
    assert!(not_gltf.status.success());
    assert!(text(&not_gltf.stderr).contains("--camera applies to glTF and USD files only"));

    let Some(cameras) = shared("assets", "gltf/khronos/Cameras/glTF/Cameras.gltf") else {
        return;
    };
    let suzanne = shared("assets", "obj/suzanne/suzanne.obj").expect("assets");
    let cameras = cameras.as_str();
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
    assert!(camera_line(&first).contains("perspective"), "{first}");
    assert!(camera_line(&second).contains("orthographic"), "{second}");
    let missing = reyes(&["info", cameras, "--camera", "7"]);
    assert_clean_failure(
        "camera index out of range",
        &missing,
        &["Cameras.gltf", "cameras[7]"],
    );

    let bad_scale = reyes(&["info", &suzanne, "--scale", "0"]);
    assert_clean_failure("negative scale", &bad_scale, &["--scale"]);
}

/// `--frame` evaluates a glTF animation at (F − 1)/24 s, and `info` lists animation ranges.
#[test]
fn frame_flag_poses_a_gltf_animation() {
    let rel = "gltf/khronos/BoxAnimated/glTF-Embedded/BoxAnimated.gltf";
    let Some(file) = shared("assets", rel) else {
        return;
    };
    let file = file.as_str();
    let info = reyes(&["info", file]);
    assert!(info.status.success(), "{}", text(&info.stderr));
    let info = text(&info.stdout);
    assert!(info.contains("animations: 1"), "{info}");
    assert!(info.contains("to 3.708 s"), "{info}");
    let dir = tempdir();
    let render_frame = |frame: &str| {
        let out = dir.path().join(format!("f{frame}.png"));
        render_small(file, &out, &["--frame", frame]);
        image::open(&out).expect("png").to_rgba8().into_raw()
    };
    let (first, later, again) = (render_frame("1"), render_frame("30"), render_frame("1"));
    assert_eq!(first, again, "the same frame renders the same");
    assert_ne!(first, later, "the animation moves the inner box");
}

/// `--case` renders a reference case: its resolution, camera and lights, with flags on top.
#[test]
fn case_flag_renders_a_reference_case() {
    // The case reads the Cornell box from the shared assets.
    let (Some(case), Some(_)) = (shared("cases", "cornell-box.json"), shared("assets", "")) else {
        return;
    };
    let case = case.as_str();
    let dir = tempdir();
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
    // Misuses of --case: what, the arguments before `-o OUT`, the exit status and what stderr
    // must mention.
    for (what, args, code, mentions) in [
        (
            "a scene and a case",
            &["render", "scenes/teapot.json", "--case", case][..],
            USAGE,
            &["--case"][..],
        ),
        (
            "missing case",
            &["render", "--case", "nowhere/case.json"][..],
            FAILED,
            &["nowhere/case.json"][..],
        ),
        (
            "asset flags with a case",
            &["render", "--case", case, "--frame", "3"][..],
            USAGE,
            &["--frame", "cornell-box.json"][..],
        ),
    ] {
        let mut args = args.to_vec();
        args.extend_from_slice(&["-o", path_str(&out)]);
        assert_failure(what, &reyes(&args), code, mentions);
    }
}

/// `--animation` plays one glTF animation, the first by default (as Blender does), chosen by
/// name or index; one the file lacks is an error listing what it has.
#[test]
fn one_gltf_animation_plays_the_first_by_default() {
    let Some(fox) = shared("assets", "gltf/khronos/Fox/glTF-Binary/Fox.glb") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let render = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "render",
            fox.as_str(),
            "--frame",
            "10",
            "-o",
            path_str(&out),
        ];
        args.extend(["--res", "48x36", "--pixel-samples", "2", "-q"]);
        args.extend(extra);
        let o = reyes(&args);
        assert!(o.status.success(), "{}", text(&o.stderr));
        std::fs::read(&out).unwrap()
    };
    let default = render("d.png", &[]);
    assert_eq!(default, render("survey.png", &["--animation", "Survey"]));
    let run = render("run.png", &["--animation", "Run"]);
    assert_eq!(run, render("two.png", &["--animation", "2"]));
    assert_ne!(
        default, run,
        "the Fox surveys by default and runs when asked"
    );
    let o = reyes(&[
        "render",
        fox.as_str(),
        "--animation",
        "Dance",
        "-o",
        "x.png",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("Survey"), "{}", text(&o.stderr));
}

/// `--shutter` on a case replaces the case's shutter before the case's motion is sampled: the
/// turntable's orbit is keyed over the shutter rendered, so a longer shutter sweeps farther
/// (not the case's sweep held at its ends), and an off-centre one costs what the centred one
/// does (keys off the hider's interval boundaries would bend its intervals: 5 times the sample
/// tests).
#[test]
fn a_case_takes_the_shutter_flag_before_its_motion_is_sampled() {
    let dir = tempdir();
    let case =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/teapot-turntable-motion-blur.json");
    let json_path = dir.path().join("stats.json");
    let render = |name: &str, shutter: [&str; 2]| {
        let exr = dir.path().join(name);
        let extra = [
            "--pixel-samples",
            "4",
            "--shutter",
            shutter[0],
            shutter[1],
            "--stats-json",
            path_str(&json_path),
        ];
        render_case(&case, &exr, "160x90", &extra);
        let stats: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json_path).expect("stats")).unwrap();
        let alpha = read_exr(&exr).channel("A").to_vec();
        let covered = alpha.iter().filter(|&&a| a > 0.0).count();
        (
            covered,
            stats["sample_tests"].as_u64().expect("sample_tests"),
        )
    };
    // The case's own shutter is two frames, centred (30° of the orbit).
    let (case_covered, case_tests) = render("case.exr", ["-1", "1"]);
    let (wide_covered, _) = render("wide.exr", ["-3", "3"]);
    assert!(
        wide_covered as f64 > 1.05 * case_covered as f64,
        "a 90° sweep covers {wide_covered} pixels, the case's 30° {case_covered}"
    );
    let (_, off_tests) = render("off.exr", ["-0.9", "1.1"]);
    assert!(
        (off_tests as f64) < 1.2 * case_tests as f64,
        "an off-centre shutter made {off_tests} sample tests, the centred one {case_tests}"
    );
}

/// `--shutter` on a USD stage is in time codes around the frame's time code, at the stage's
/// rate: the converter samples the motion there and the camera's shutter is the one it placed
/// (it had been turned into seconds on glTF's time line, one frame early, and a case's USD
/// scene lost its blur to a camera shutter a frame before its keys).
#[test]
fn usd_shutter_flags_are_time_codes_around_the_frame() {
    let Some(stage) = shared(
        "assets",
        "usd/usd-wg-assets/test_assets/_common/animated_cube_translation.usda",
    ) else {
        return;
    };
    let dir = tempdir();
    let cache = dir.path().join("cache");
    let exr = dir.path().join("a.exr");
    let out = reyes(&[
        "render",
        &stage,
        "--frame",
        "50",
        "--shutter",
        "-0.5",
        "0.5",
        "-o",
        path_str(&exr),
        "--res",
        "64x48",
        "-q",
        "--usd-cache",
        path_str(&cache),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let scene = walk(&cache)
        .into_iter()
        .find(|p| p.ends_with("scene.json"))
        .expect("a converted frame");
    let scene: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(scene).unwrap()).unwrap();
    // The cube moves 1 cm a time code (100 cm by code 100, 24 codes a second, in metres).
    let samples = scene["objects"][0]["transform_samples"]
        .as_array()
        .expect("samples");
    let at = |i: usize, f: &str| samples[i][f].as_f64().unwrap();
    let x = |i: usize| samples[i]["matrix"][12].as_f64().unwrap();
    let last = samples.len() - 1;
    assert!(
        (at(0, "time") - 49.5 / 24.0).abs() < 1e-6 && (at(last, "time") - 50.5 / 24.0).abs() < 1e-6
    );
    assert!(
        (x(0) - 0.495).abs() < 1e-6 && (x(last) - 0.505).abs() < 1e-6,
        "{samples:?}"
    );
    // And a case's USD scene keeps its blur when `--shutter` repeats the case's own.
    let case = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/cases/usd-animated-translate-motion-blur.json");
    let render = |name: &str, extra: &[&str]| {
        let exr = dir.path().join(name);
        render_case(&case, &exr, "64x48", extra);
        std::fs::read(&exr).unwrap()
    };
    let own = render("own.exr", &[]);
    assert_eq!(render("flag.exr", &["--shutter", "-0.5", "0.5"]), own);
    assert_ne!(render("still.exr", &["--no-motion-blur"]), own);
}

/// Renders the case `case` to `exr` at `res`, quietly, with `extra` arguments, and asserts
/// that the render succeeds.
fn render_case(case: &Path, exr: &Path, res: &str, extra: &[&str]) {
    let mut args = vec![
        "render",
        "--case",
        path_str(case),
        "-o",
        path_str(exr),
        "--res",
        res,
        "-q",
    ];
    args.extend_from_slice(extra);
    let out = reyes(&args);
    assert!(out.status.success(), "{extra:?}: {}", text(&out.stderr));
}

/// Every file under `dir`, depth first.
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = entry.path();
        if p.is_dir() {
            files.extend(walk(&p));
        } else {
            files.push(p);
        }
    }
    files
}
