//! USD stages rendered end to end (the usd-core converter, then the renderer) and the
//! `reyes convert` / `reyes info` commands on them. Needs the README's `.venv-usd`.

mod common;

use reyes::film::Image;
use std::path::{Path, PathBuf};

fn test_scene(name: &str) -> PathBuf {
    common::root().join("tests/usd").join(name)
}

fn render_at(path: &Path, width: u32, height: u32) -> Image {
    let mut desc = common::load(path);
    desc.options.resolution = [width, height];
    desc.options.pixel_samples = [4, 4];
    common::render(&desc, 2).0
}

/// The pixel box (inclusive) where the red card covers most of the pixel: red well above
/// green.
fn card_box(frame: &Image) -> Option<[usize; 4]> {
    let mut bound: Option<[usize; 4]> = None;
    for y in 0..frame.height {
        for x in 0..frame.width {
            let [r, g, _, a] = frame.rgba[y * frame.width + x];
            if a > 0.5 && r > 2.0 * g + 0.02 {
                let b = bound.get_or_insert([x, y, x, y]);
                *b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
            }
        }
    }
    bound
}

#[test]
fn a_z_up_centimetre_stage_renders_as_its_y_up_metre_twin() {
    // The same card, floor, sphere light and sun, authored Y-up in metres and Z-up in
    // centimetres (metersPerUnit unauthored). The point light's falloff depends on distances
    // in metres, so wrong units or axes would change the image, not just its framing.
    let metres = render_at(&test_scene("card_y_up_metres.usda"), 160, 120);
    let centimetres = render_at(&test_scene("card_z_up_centimetres.usda"), 160, 120);
    // A 1 m card 5 m away through a 50 mm lens on a 24 mm film back spans 1 / (2·5·12/50) of
    // the image height, 50 of 120 pixels, centred across and from the camera's 0.5 m height.
    let b = card_box(&metres).expect("the card is visible");
    for (got, want) in b.iter().zip([55, 35, 104, 84]) {
        assert!(got.abs_diff(want) <= 1, "card box {b:?}");
    }
    assert_eq!(card_box(&centimetres), Some(b));
    let mut worst = 0.0f32;
    let mut lit = 0.0f64;
    for (p, q) in metres.rgba.iter().zip(&centimetres.rgba) {
        for c in 0..4 {
            worst = worst.max((p[c] - q[c]).abs());
        }
        lit += p[0] as f64;
    }
    assert!(
        lit > 0.1 * (160 * 120) as f64 * 0.2,
        "the scene is lit ({lit})"
    );
    assert!(worst < 0.02, "the two stages differ by up to {worst}");
    // The card's centre is lit by the lamp and sun: the display colour's red shows.
    let [r, g, b, _] = metres.rgba[60 * 160 + 80];
    assert!(r > 0.2 && r > 3.0 * g && g > b, "card centre {r} {g} {b}");
}

/// Height in pixels of the covered rows between columns `x0` and `x1`.
fn covered_height(frame: &Image, x0: usize, x1: usize) -> usize {
    (0..frame.height)
        .filter(|&y| (x0..x1).any(|x| frame.rgba[y * frame.width + x][3] > 0.5))
        .count()
}

#[test]
fn untagged_usd_meshes_render_as_subdivision_surfaces_with_their_creases() {
    // Both cubes have edge 2 m, 9 m from the camera at their front face: a face spans
    // 2 / (2·9·12/50) = 0.463 of the 120-pixel height, 55.6 px. Creased infinitely sharp, the
    // limit surface is the cube itself; smooth (USD's default), it shrinks to a rounded blob.
    let frame = render_at(&test_scene("creased_cubes.usda"), 160, 120);
    let smooth = covered_height(&frame, 0, 80);
    let creased = covered_height(&frame, 80, 160);
    assert!(creased.abs_diff(56) <= 1, "creased cube {creased} px tall");
    assert!(
        smooth < creased * 9 / 10 && smooth > creased * 6 / 10,
        "smooth cube {smooth} px tall, creased {creased}"
    );
}

#[test]
fn a_usd_rect_light_lights_the_floor_below_it() {
    let path = test_scene("rect_light_floor.usda");
    let desc = common::load(&path);
    match desc.lights.as_slice() {
        [reyes_scene::Light::Rect {
            width,
            height,
            power_w,
            transform,
            ..
        }] => {
            assert_eq!((*width, *height), (1.0, 1.0));
            // Blender's USD importer: intensity × π × area.
            assert!(
                (power_w - 20.0 * std::f32::consts::PI).abs() < 1e-3,
                "{power_w}"
            );
            // Facing down: the light's −Z is world −Y.
            let down = transform.transform_vector3(glam::Vec3::NEG_Z);
            assert!((down - glam::Vec3::NEG_Y).length() < 1e-5, "{down}");
        }
        lights => panic!("expected one rect light, got {lights:?}"),
    }
    let frame = render_at(&path, 80, 60);
    let centre = frame.rgba[30 * 80 + 40][0];
    let corner = frame.rgba[2 * 80 + 2][0];
    assert!(centre > 0.05, "floor under the light: {centre}");
    assert!(
        corner < 0.5 * centre,
        "corner {corner} against centre {centre}"
    );
}

use common::reyes;

#[test]
fn convert_writes_a_native_scene_that_renders_alike() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("card.json");
    let usd = test_scene("card_z_up_centimetres.usda");
    let out = reyes(&[
        "convert",
        usd.to_str().unwrap(),
        "-o",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.path().join("card.bin").is_file());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("upAxis Z, metersPerUnit 0.01 (unauthored"),
        "{stdout}"
    );
    // The written scene is a plain native scene: it renders the same image as the stage.
    let direct = render_at(&usd, 80, 60);
    let converted = render_at(&json, 80, 60);
    assert_eq!(direct.rgba, converted.rgba);

    let out = reyes(&["info", usd.to_str().unwrap()]);
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("stage: time codes 0 to 0 (not authored), 24 time codes per second"));
    assert!(stdout.contains("/World/camera"), "{stdout}");
    assert!(
        stdout.contains("/World/card: polygon mesh, 1 faces"),
        "{stdout}"
    );

    let png = dir.path().join("card.png");
    let out = reyes(&[
        "render",
        usd.to_str().unwrap(),
        "--res",
        "80x60",
        "-q",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::metadata(&png).unwrap().len() > 100);
}

#[test]
fn usd_errors_name_the_file_and_prim() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.usda");
    std::fs::write(
        &bad,
        "#usda 1.0\ndef Mesh \"tri\" {\n int[] faceVertexCounts = [3]\n int[] faceVertexIndices = [0, 1, 2]\n \
         point3f[] points = [(0,0,0), (1,0,0)]\n}\n",
    )
    .unwrap();
    let out = reyes(&["render", bad.to_str().unwrap(), "-q"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("bad.usda: /tri: faceVertexIndices[2] = 2 is out of range"),
        "{stderr}"
    );
    let out = reyes(&["convert", "scenes/teapot.json", "-o", "x.json"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("convert reads USD files"));
}

#[test]
fn a_usdz_texture_outlives_the_conversion_folder() {
    // The cat texture is packed in the .usdz; the converter extracts it into a temporary folder
    // that is gone by the time the renderer loads textures, so the reader keeps its bytes.
    let Some(assets) = common::shared("assets") else {
        return;
    };
    let path = assets.join("usd/tinyusdz/models/texture-cat-plane.usdz");
    let desc = common::load(&path);
    let mut desc = desc;
    desc.options.resolution = [64, 64];
    let (frame, stats) = common::render(&desc, 2);
    assert!(
        stats.warnings.iter().all(|w| !w.contains("texture")),
        "{:?}",
        stats.warnings
    );
    assert!(stats.texture_images >= 1, "no texture was loaded");
    // A photograph, not a flat factor: the covered pixels vary in colour.
    let covered: Vec<[f32; 4]> = frame.rgba.iter().copied().filter(|p| p[3] > 0.99).collect();
    assert!(covered.len() > 200, "{} pixels covered", covered.len());
    let mean = covered.iter().map(|p| p[0]).sum::<f32>() / covered.len() as f32;
    let spread = covered.iter().map(|p| (p[0] - mean).abs()).sum::<f32>() / covered.len() as f32;
    assert!(
        spread > 0.02 * mean.max(1e-3),
        "flat image: mean {mean}, spread {spread}"
    );
}

/// The skinned column of the `usd-skinned-motion-blur` case loaded at time code 5 with the
/// shutter `[open, close]` in time codes (24 per second), seen through an orthographic camera
/// down -Z at 80 px per metre, every surface constant white, 8 × 8 samples.
fn skinned_column(open: f64, close: f64) -> reyes_scene::SceneDescription {
    use glam::{Mat4, Vec3};
    let file = common::root().join("tests/cases/scenes/usd-skinned-bend.usda");
    let shutter = [(open / 24.0) as f32, (close / 24.0) as f32];
    let load_options = reyes_importers::LoadOptions {
        frame: Some(5.0),
        shutter: Some(shutter),
        ..Default::default()
    };
    let (mut desc, _) =
        reyes_importers::load_scene_with(&file, &load_options).unwrap_or_else(|e| panic!("{e}"));
    let mut camera = common::camera_at_origin(
        reyes_scene::Projection::Orthographic { ymag: 1.25 },
        0.1,
        100.0,
    );
    camera.camera_to_world[0].value = Mat4::from_translation(Vec3::new(-0.45, 1.1, 5.0));
    camera.shutter = shutter;
    desc.camera = camera;
    desc.options = common::options(200, 200, 8, 1.0);
    desc.materials = vec![common::constant("white", Vec3::ONE)];
    for o in &mut desc.objects {
        o.material = Some(0);
    }
    desc
}

/// Where a row of the image at world height `y` crosses the mesh's edges, in world x: the
/// silhouette's ends on that row for an orthographic view down -Z.
fn row_span(points: &[glam::Vec3], counts: &[u32], indices: &[u32], y: f32) -> Option<(f32, f32)> {
    let mut span: Option<(f32, f32)> = None;
    let mut start = 0usize;
    for &n in counts {
        let face = &indices[start..start + n as usize];
        for (k, &i) in face.iter().enumerate() {
            let (a, b) = (
                points[i as usize],
                points[face[(k + 1) % face.len()] as usize],
            );
            if (a.y - y) * (b.y - y) <= 0.0 && a.y != b.y {
                let x = a.x + (b.x - a.x) * (y - a.y) / (b.y - a.y);
                let s = span.get_or_insert((x, x));
                *s = (s.0.min(x), s.1.max(x));
            }
        }
        start += n as usize;
    }
    span
}

#[test]
fn a_skinned_usd_mesh_moving_inside_the_shutter_streaks_as_far_as_its_posed_points_move() {
    // The tip joint turns 15° over the frame's shutter (time codes 4.5 to 5.5): the upper half
    // of the column sweeps sideways. On the image row at 1.6 m, the streak must reach as far
    // as the mesh, posed at every instant (keys interpolated as the renderer does), reaches.
    let blurred = skinned_column(4.5, 5.5);
    let object = &blurred.objects[0];
    let reyes_scene::Primitive::PolygonMesh {
        face_vertex_counts,
        face_vertex_indices,
        ..
    } = &object.primitive
    else {
        panic!("the column is a polygon mesh");
    };
    let keys = &object.deformation;
    assert_eq!(keys.len(), 3, "keys at 4.5, 5 and 5.5");
    let row_y = 1.6f32;
    let mut expected: Option<(f32, f32)> = None;
    for step in 0..=64 {
        let t = keys[0].time + (keys[2].time - keys[0].time) * step as f32 / 64.0;
        let k = if t <= keys[1].time { 0 } else { 1 };
        let f = (t - keys[k].time) / (keys[k + 1].time - keys[k].time);
        let posed: Vec<glam::Vec3> = keys[k]
            .value
            .points
            .iter()
            .zip(&keys[k + 1].value.points)
            .map(|(a, b)| a.lerp(*b, f))
            .collect();
        if let Some((lo, hi)) = row_span(&posed, face_vertex_counts, face_vertex_indices, row_y) {
            let e = expected.get_or_insert((lo, hi));
            *e = (e.0.min(lo), e.1.max(hi));
        }
    }
    let (lo, hi) = expected.expect("the row crosses the column");
    // World x to pixel columns: 80 px per metre, the camera at x = -0.45, 200 px wide.
    let px = |x: f32| (x + 0.45) * 80.0 + 100.0;
    let row = ((1.1 + 1.25 - row_y) * 80.0) as usize;
    let (image, stats) = common::render(&blurred, 2);
    assert!(stats.moving_grids > 0, "the skin was not blurred");
    // Any sample hit (8 × 8 a pixel): a streak's ends are covered for an instant only.
    let (first, last) = common::extent(&image, row, 0.01).expect("the streak crosses the row");
    let (still, _) = common::render(&skinned_column(5.0, 5.0), 2);
    let (still_first, still_last) = common::extent(&still, row, 0.02).expect("the still pose");
    // The still pose is narrower than the sweep by its motion; the streak spans the sweep to
    // within two pixels at each end (its ends are seen by few samples).
    let sweep = px(hi) - px(lo);
    let still_width = (still_last - still_first) as f32;
    assert!(
        sweep > still_width + 10.0,
        "sweep {sweep} px, still {still_width} px"
    );
    for (measured, wanted) in [(first as f32, px(lo)), (last as f32 + 1.0, px(hi))] {
        assert!(
            (measured - wanted).abs() <= 2.0,
            "streak [{first}, {last}] against the posed points' [{}, {}] px",
            px(lo),
            px(hi)
        );
    }
}

/// The frame rate ffprobe reads from `video` (`"12/1"`).
fn frame_rate(video: &Path) -> String {
    let out = std::process::Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0"])
        .args(["-show_entries", "stream=r_frame_rate", "-of", "csv=p=0"])
        .arg(video)
        .output()
        .expect("ffprobe runs");
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

#[test]
fn a_usd_sequence_video_plays_at_the_stage_frame_rate() {
    let runs = |tool: &str| {
        std::process::Command::new(tool)
            .arg("-version")
            .output()
            .is_ok()
    };
    if !runs("ffmpeg") || !runs("ffprobe") {
        eprintln!("skipped: ffmpeg or ffprobe is not on PATH (Debian's ffmpeg package)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let stage = dir.path().join("moving_cube.usda");
    std::fs::write(
        &stage,
        r#"#usda 1.0
(
    startTimeCode = 1
    endTimeCode = 3
    framesPerSecond = 12
    timeCodesPerSecond = 12
    upAxis = "Y"
    metersPerUnit = 1
)
def Xform "World"
{
    def Cube "box"
    {
        double size = 1
        double3 xformOp:translate.timeSamples = { 1: (0, 0, 0), 3: (0.5, 0, 0) }
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
}
"#,
    )
    .unwrap();
    let render = |video: &Path, extra: &[&str]| {
        let frames = dir.path().join("f.#.png");
        let mut args = vec!["render", stage.to_str().unwrap(), "--frames", "all"];
        args.extend(["-o", frames.to_str().unwrap(), "-q", "--res", "46x34"]);
        args.extend(["--pixel-samples", "1", "--video", video.to_str().unwrap()]);
        args.extend(extra);
        let out = common::reyes(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    // The stage's framesPerSecond, not 24; --video-fps still says otherwise.
    let own = dir.path().join("own.mp4");
    render(&own, &[]);
    assert_eq!(frame_rate(&own), "12/1");
    let asked = dir.path().join("asked.mp4");
    render(&asked, &["--video-fps", "30"]);
    assert_eq!(frame_rate(&asked), "30/1");
}
