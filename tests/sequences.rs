//! Sequences and turntables from the command line: `reyes render --frames` gives every frame
//! bit for bit as a render of that frame alone; numbered outputs, `--skip-existing`, a killed
//! or interrupted run; `reyes turntable` against the reference cases' turntable, its loop, its
//! framing, its video and contact sheet.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::reyes;

/// Runs the binary and requires success, returning its standard output.
fn reyes_ok(args: &[&str]) -> String {
    let out = reyes(args);
    assert!(
        out.status.success(),
        "reyes {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 temporary path")
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// `reyes turntable ASSET --frames FRAMES -o PATTERN -q`, for more flags to be added.
fn turntable_quietly<'a>(asset: &'a Path, frames: &'a str, pattern: &'a Path) -> Vec<&'a str> {
    vec![
        "turntable",
        s(asset),
        "--frames",
        frames,
        "-o",
        s(pattern),
        "-q",
    ]
}

/// Small, quick render settings.
const QUICK: [&str; 4] = ["--res", "48x36", "--pixel-samples", "2"];

/// Renders `file` as a sequence and frame by frame (`extra` flags for both), requiring each
/// frame of the sequence to be the single render's file byte for byte.
fn sequence_equals_single_frames(file: &Path, frames: &[i32], extra: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let list = frames
        .iter()
        .map(|f| f.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let pattern = dir.path().join("seq.####.exr");
    let mut args = vec![
        "render",
        s(file),
        "--frames",
        &list,
        "-o",
        s(&pattern),
        "-q",
    ];
    args.extend(QUICK);
    args.extend(extra);
    reyes_ok(&args);
    for &f in frames {
        let one = dir.path().join(format!("one.{f}.exr"));
        let frame = f.to_string();
        let mut args = vec!["render", s(file), "--frame", &frame, "-o", s(&one), "-q"];
        args.extend(QUICK);
        args.extend(extra);
        reyes_ok(&args);
        let in_sequence = dir.path().join(format!("seq.{f:04}.exr"));
        assert!(
            bytes(&in_sequence) == bytes(&one),
            "{}: frame {f} of the sequence differs from the frame rendered alone",
            file.display()
        );
    }
}

#[test]
fn a_sequence_of_a_native_scene_equals_its_frames_rendered_alone() {
    // Frame 2 is past the teapot's samples; `all` is its own range, frames 1 and 2.
    sequence_equals_single_frames(&common::scene_path("teapot-motion.json"), &[1, 2], &[]);
    let dir = tempfile::tempdir().unwrap();
    let pattern = dir.path().join("all.%02d.png");
    let scene = common::scene_path("teapot-motion.json");
    let mut args = vec![
        "render",
        s(&scene),
        "--frames",
        "all",
        "-o",
        s(&pattern),
        "-q",
    ];
    args.extend(QUICK);
    reyes_ok(&args);
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["all.01.png", "all.02.png"]);
}

#[test]
fn a_sequence_of_an_animated_gltf_equals_its_frames_rendered_alone() {
    let Some(assets) = common::shared("assets") else {
        return;
    };
    // BoxAnimated moves its boxes (with motion blur, so the readers sample inside each
    // frame's shutter); the Fox is skinned, textured and, subdivided, refines a changing cage
    // through the patch table kept from the first frame.
    let boxes = assets.join("gltf/khronos/BoxAnimated/glTF-Embedded/BoxAnimated.gltf");
    sequence_equals_single_frames(&boxes, &[1, 12, 30], &["--shutter", "-0.25", "0.25"]);
    let fox = assets.join("gltf/khronos/Fox/glTF-Binary/Fox.glb");
    sequence_equals_single_frames(&fox, &[1, 9], &["--subdivide"]);
}

#[test]
fn a_sequence_of_a_usd_stage_equals_its_frames_converted_alone() {
    let Some(assets) = common::shared("assets") else {
        return;
    };
    // OpenUSD's AnimCube: time-sampled points; the four frames are one run of the converter
    // (the stage opened once), each frame the stage converted at its own time code.
    let cube = assets.join("usd/openusd/usdrecord-testenv/RecordTest/AnimCube.usda");
    sequence_equals_single_frames(&cube, &[1, 4, 9, 10], &["--shutter", "-0.25", "0.25"]);
}

#[test]
fn usd_frames_converted_ahead_render_without_the_converter_and_unchanged() {
    let Some(assets) = common::shared("assets") else {
        return;
    };
    let cube = assets.join("usd/openusd/usdrecord-testenv/RecordTest/AnimCube.usda");
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let shutter = ["--shutter", "-0.25", "0.25"];
    let render = |pattern: &Path, frames: &str, extra: &[&str], python: Option<&str>| {
        let mut args = vec!["render", s(&cube), "--frames", frames, "-q"];
        args.extend(QUICK);
        args.extend(extra);
        if !pattern.as_os_str().is_empty() {
            args.extend(["-o", s(pattern)]);
        }
        let mut command = Command::new(env!("CARGO_BIN_EXE_reyes"));
        command.args(&args).current_dir(common::root());
        if let Some(python) = python {
            command.env("REYES_PYTHON", python);
        }
        command.output().expect("run reyes")
    };
    let mut convert = vec!["--usd-cache", s(&cache), "--convert-only"];
    convert.extend(shutter);
    let o = render(Path::new(""), "1-4", &convert, None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in 1..=4 {
        assert!(
            cache.join(format!("frame-{f}/key.json")).is_file(),
            "frame {f}"
        );
    }
    // With no converter to run, the frames come from the cache, byte for byte the frames a
    // conversion of their own gives.
    let cached = dir.path().join("cached.####.exr");
    let mut from_cache = vec!["--usd-cache", s(&cache)];
    from_cache.extend(shutter);
    let o = render(&cached, "1-4", &from_cache, Some("/nonexistent/python"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fresh = dir.path().join("fresh.####.exr");
    let o = render(&fresh, "1-4", &shutter, None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["0001", "0004"] {
        let name = |kind: &str| dir.path().join(format!("{kind}.{f}.exr"));
        assert_eq!(bytes(&name("cached")), bytes(&name("fresh")), "frame {f}");
    }
    // Another shutter is another conversion: not read from the cache.
    let other = dir.path().join("other.####.exr");
    let o = render(
        &other,
        "2",
        &["--usd-cache", s(&cache)],
        Some("/nonexistent/python"),
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/python"));
    // `reyes info` reads the same cache: frame 2 without a shutter, converted ahead.
    let o = render(
        Path::new(""),
        "2",
        &["--usd-cache", s(&cache), "--convert-only"],
        None,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(env!("CARGO_BIN_EXE_reyes"))
        .args(["info", s(&cube), "--frame", "2", "--usd-cache", s(&cache)])
        .env("REYES_PYTHON", "/nonexistent/python")
        .output()
        .expect("run reyes");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // --convert-only converts USD stages only.
    let bpt = common::scene_path("teapot.bpt");
    let o = reyes(&[
        "render",
        s(&bpt),
        "--usd-cache",
        s(&cache),
        "--convert-only",
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn several_frames_need_a_numbered_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.png");
    let scene = common::scene_path("teapot-motion.json");
    let o = reyes(&["render", s(&scene), "--frames", "1-2", "-o", s(&out), "-q"]);
    assert_eq!(o.status.code(), Some(2), "a usage error");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("out.png") && err.contains("####"), "{err}");
    assert!(!out.exists(), "nothing may be rendered");
    for bad in ["5-1", "1-", "x", "1-4x0"] {
        let o = reyes(&["render", s(&scene), "--frames", bad, "-o", s(&out)]);
        assert_eq!(o.status.code(), Some(2), "--frames {bad}");
    }
    // A file with nothing animated has no range of its own.
    let bpt = common::scene_path("teapot.bpt");
    let o = reyes(&["render", s(&bpt), "--frames", "all", "-o", "x.#.png"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no frame range"));
}

/// The file names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn skip_existing_renders_only_the_missing_frames() {
    let dir = tempfile::tempdir().unwrap();
    let pattern = dir.path().join("f.##.png");
    let bpt = common::scene_path("teapot.bpt");
    let run = |extra: &[&str]| {
        let mut args = vec!["turntable", s(&bpt), "--frames", "4", "-o", s(&pattern)];
        args.extend(QUICK);
        args.extend(extra);
        reyes_ok(&args)
    };
    run(&["-q"]);
    assert_eq!(
        names(dir.path()),
        ["f.01.png", "f.02.png", "f.03.png", "f.04.png"]
    );
    let kept = dir.path().join("f.03.png");
    let before = std::fs::metadata(&kept).unwrap().modified().unwrap();
    std::fs::remove_file(dir.path().join("f.02.png")).unwrap();
    let text = run(&["--skip-existing"]);
    assert!(text.contains("frame 1: skipped"), "{text}");
    assert!(text.contains("frame 3: skipped"), "{text}");
    assert!(
        text.contains("frame 2: ") && !text.contains("frame 2: skipped"),
        "{text}"
    );
    assert!(text.contains("4 frames: 1 rendered, 3 skipped"), "{text}");
    assert_eq!(names(dir.path()).len(), 4);
    let after = std::fs::metadata(&kept).unwrap().modified().unwrap();
    assert_eq!(before, after, "a skipped frame is not written again");
}

/// Frames of the long turntable the interruption tests stop: at about 15 ms a frame, long
/// enough that it cannot end before the signal even on a loaded machine (400 frames once did,
/// the test's own process not polling for the six seconds they took).
const LONG_RUN_FRAMES: u32 = 20_000;

/// Starts a long turntable into `dir`, waits until `frames_before` frames are written, then
/// sends `signal` (`KILL` or `INT`) and returns the exit status.
fn interrupt_run(dir: &Path, frames_before: usize, signal: &str) -> std::process::ExitStatus {
    let pattern = dir.join("k.###.png");
    let bpt = common::scene_path("teapot.bpt");
    let child = Command::new(env!("CARGO_BIN_EXE_reyes"))
        .args([
            "turntable",
            s(&bpt),
            "--frames",
            &LONG_RUN_FRAMES.to_string(),
            "-o",
            s(&pattern),
            "-q",
        ])
        .args(["--res", "160x120", "--pixel-samples", "3"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // A failed assertion below must not leave the long run going for minutes.
    struct KillOnDrop(std::process::Child);
    impl Drop for KillOnDrop {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
    let mut child = KillOnDrop(child);
    let start = Instant::now();
    while whole_frames(dir).len() < frames_before {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no frames appeared"
        );
        assert!(child.0.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
    let kill = Command::new("kill")
        .args([&format!("-{signal}"), &child.0.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    child.0.wait().unwrap()
}

/// The numbered frames in `dir` (not temporary files), each required to be a whole PNG.
fn whole_frames(dir: &Path) -> Vec<PathBuf> {
    names(dir)
        .into_iter()
        .filter(|n| n.starts_with("k."))
        .map(|n| dir.join(n))
        .collect()
}

#[test]
fn a_killed_sequence_leaves_only_whole_frames_and_resumes_with_skip_existing() {
    let dir = tempfile::tempdir().unwrap();
    interrupt_run(dir.path(), 3, "KILL");
    let written = whole_frames(dir.path());
    assert!(
        written.len() >= 3 && written.len() < LONG_RUN_FRAMES as usize,
        "{} whole frames after the kill: {:?}",
        written.len(),
        names(dir.path())
    );
    for frame in &written {
        let image = image::open(frame).unwrap_or_else(|e| panic!("{}: {e}", frame.display()));
        assert_eq!((image.width(), image.height()), (160, 120));
    }
    // Resuming renders what is missing, here the next few frames (`--frame-range`).
    let first_missing = (1..=LONG_RUN_FRAMES)
        .find(|f| !dir.path().join(format!("k.{f:03}.png")).exists())
        .unwrap();
    let range = format!("1-{}", first_missing + 1);
    let pattern = dir.path().join("k.###.png");
    let bpt = common::scene_path("teapot.bpt");
    let text = reyes_ok(&[
        "turntable",
        s(&bpt),
        "--frames",
        &LONG_RUN_FRAMES.to_string(),
        "--frame-range",
        &range,
        "-o",
        s(&pattern),
        "--res",
        "160x120",
        "--pixel-samples",
        "3",
        "--skip-existing",
    ]);
    let rendered = text.lines().filter(|l| l.contains(" MiB → ")).count();
    assert_eq!(rendered, 2, "only the missing frames render: {text}");
}

#[test]
fn ctrl_c_stops_after_cleaning_up_the_frame_in_flight() {
    let dir = tempfile::tempdir().unwrap();
    let status = interrupt_run(dir.path(), 2, "INT");
    assert_eq!(status.code(), Some(130), "interrupted: exit status 130");
    let all = names(dir.path());
    assert!(
        all.iter().all(|n| !n.contains("partial")),
        "a temporary file was left: {all:?}"
    );
    for frame in whole_frames(dir.path()) {
        image::open(&frame).unwrap_or_else(|e| panic!("{}: {e}", frame.display()));
    }
}

/// A reference case (`reyes-case/1`) of `scene` turning over `frames` frames, at `frame`, with
/// the turntable command's default light rig placed in the world.
fn turntable_case(dir: &Path, scene: &Path, frames: u32, frame: u32) -> PathBuf {
    let case = serde_json::json!({
        "format": "reyes-case/1",
        "name": "turntable-check",
        "scene": scene,
        "resolution": [48, 36],
        "camera": "auto",
        "lights": [
            {"type": "distant", "direction": [-0.5, -1.0, -0.6], "irradiance": 3.0,
             "color": [1, 1, 1], "shadows": true},
            {"type": "distant", "direction": [0.6, -0.3, 0.7], "irradiance": 0.5,
             "color": [1, 1, 1], "shadows": true}
        ],
        "file_lights": false,
        "materials": "file",
        "background": [0, 0, 0],
        "frame": frame,
        "motion_blur": null,
        "depth_of_field": null,
        "turntable": {"frames": frames},
        "subdivision": "auto",
        "reference_samples": 16,
        "tolerance": {"flip_mean": 0.05}
    });
    let path = dir.join(format!("case-{frame}.json"));
    std::fs::write(&path, serde_json::to_string_pretty(&case).unwrap()).unwrap();
    path
}

#[test]
fn a_turntable_frame_equals_the_reference_cases_turntable_at_that_frame() {
    let dir = tempfile::tempdir().unwrap();
    let bpt = common::scene_path("teapot.bpt");
    let pattern = dir.path().join("tt.####.exr");
    let look = ["--pixel-samples", "2", "--filter", "gaussian:2"];
    let mut args = vec!["turntable", s(&bpt), "--frames", "8", "--lights", "world"];
    args.extend(["--res", "48x36", "-o", s(&pattern), "-q"]);
    args.extend(look);
    reyes_ok(&args);
    for frame in [1, 3, 6] {
        let case = turntable_case(dir.path(), &bpt, 8, frame);
        let out = dir.path().join(format!("case.{frame}.exr"));
        let mut args = vec!["render", "--case", s(&case), "-o", s(&out), "-q"];
        args.extend(look);
        reyes_ok(&args);
        let ours = dir.path().join(format!("tt.{frame:04}.exr"));
        assert!(
            bytes(&ours) == bytes(&out),
            "turntable frame {frame} differs from the case's"
        );
    }
}

/// Decoded RGBA of a PNG.
fn rgba(path: &Path) -> image::RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

#[test]
fn a_turntable_turns_keeps_the_asset_in_view_and_loops() {
    let dir = tempfile::tempdir().unwrap();
    let bpt = common::scene_path("teapot.bpt");
    let run = |name: &str, extra: &[&str]| {
        let pattern = dir.path().join(format!("{name}.##.png"));
        let mut args = vec!["turntable", s(&bpt), "-o", s(&pattern), "-q"];
        args.extend(QUICK);
        args.extend(extra);
        reyes_ok(&args);
        let name = name.to_string();
        move |f: u32| rgba(&pattern.with_file_name(format!("{name}.{f:02}.png")))
    };
    let eight = run("a", &["--frames", "8", "--elevation", "10"]);
    let frames: Vec<_> = (1..=8).map(&eight).collect();
    for (i, img) in frames.iter().enumerate() {
        let (w, h) = img.dimensions();
        // The bounding sphere fills the view: nothing touches the border, at any angle.
        let border = (0..w)
            .flat_map(|x| [(x, 0), (x, h - 1)])
            .chain((0..h).flat_map(|y| [(0, y), (w - 1, y)]));
        for (x, y) in border {
            assert_eq!(
                img.get_pixel(x, y)[3],
                0,
                "frame {} touches ({x}, {y})",
                i + 1
            );
        }
        let covered = img.pixels().filter(|p| p[3] > 0).count();
        assert!(
            covered > (w * h / 10) as usize,
            "frame {} shows the asset",
            i + 1
        );
    }
    // It turns: neighbouring frames differ.
    assert_ne!(frames[0], frames[1]);
    // The loop: frame 5 of a 4-frame turn would be its frame 1 — a 4-frame turn's frames are
    // an 8-frame turn's odd frames (the same angles), so frame 1 after a full turn is frame 1.
    let four = run("b", &["--frames", "4", "--elevation", "10"]);
    for k in 1..=4 {
        assert_eq!(four(k), frames[2 * k as usize - 2], "frame {k} of 4");
    }
}

#[test]
fn turning_the_object_looks_like_orbiting_the_camera_with_the_lights_alike() {
    let dir = tempfile::tempdir().unwrap();
    let bpt = common::scene_path("teapot.bpt");
    let run = |name: &str, orbit: &str, lights: &str| {
        let pattern = dir.path().join(format!("{name}.#.png"));
        let mut args = turntable_quietly(&bpt, "6", &pattern);
        args.extend(["--orbit", orbit, "--lights", lights]);
        args.extend(QUICK);
        reyes_ok(&args);
        rgba(&pattern.with_file_name(format!("{name}.3.png")))
    };
    let diff = |a: &image::RgbaImage, b: &image::RgbaImage| {
        let total: u64 = a
            .as_raw()
            .iter()
            .zip(b.as_raw())
            .map(|(&x, &y)| u64::from(x.abs_diff(y)))
            .sum();
        total as f64 / a.as_raw().len() as f64
    };
    let camera_lit = [run("cc", "camera", "camera"), run("oc", "object", "camera")];
    let world_lit = [run("cw", "camera", "world"), run("ow", "object", "world")];
    // The same view and lighting either way, up to rounding in the transforms.
    for [a, b] in [&camera_lit, &world_lit] {
        assert!(diff(a, b) < 0.5, "{}", diff(a, b));
    }
    // Lights left in the world light another side at frame 3.
    let d = diff(&camera_lit[0], &world_lit[0]);
    assert!(d > 2.0, "{d}");
}

/// ffprobe's count of decoded frames and the size of `video`, or `None` without ffprobe.
fn probe(video: &Path) -> Option<(u32, u32, u32, String)> {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,width,height,pix_fmt",
        ])
        .args(["-of", "csv=p=0"])
        .arg(video)
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let f: Vec<&str> = text.trim().split(',').collect();
    // ffprobe prints the fields in its own order: width, height, pix_fmt, nb_read_frames.
    Some((
        f.get(3)?.parse().ok()?,
        f.first()?.parse().ok()?,
        f.get(1)?.parse().ok()?,
        f.get(2)?.to_string(),
    ))
}

#[test]
fn a_turntable_becomes_a_video_and_a_contact_sheet() {
    if Command::new("ffmpeg").arg("-version").output().is_err() {
        eprintln!("skipped: ffmpeg is not on PATH (Debian's ffmpeg package)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let bpt = common::scene_path("teapot.bpt");
    let pattern = dir.path().join("v.###.png");
    let (mp4, gif, sheet) = (
        dir.path().join("tt.mp4"),
        dir.path().join("tt.gif"),
        dir.path().join("sheet.png"),
    );
    let turntable = |extra: &[&str]| {
        let mut args = turntable_quietly(&bpt, "6", &pattern);
        args.extend(["--res", "45x33", "--pixel-samples", "1"]);
        args.extend(extra);
        reyes_ok(&args)
    };
    turntable(&["--video", s(&mp4), "--contact-sheet", s(&sheet)]);
    // Odd sizes are padded to even ones for yuv420p.
    let (frames, width, height, pix_fmt) = probe(&mp4).expect("ffprobe reads the MP4");
    assert_eq!((frames, width, height), (6, 46, 34));
    assert_eq!(pix_fmt, "yuv420p");
    // Six frames tile three columns by two rows, 4 pixels apart.
    let sheet = rgba(&sheet);
    assert_eq!(sheet.dimensions(), (4 + 3 * (45 + 4), 4 + 2 * (33 + 4)));
    // The frames are there: the sheet's tiles are not all background.
    assert!(sheet.pixels().filter(|p| p[0] > 100).count() > 200);
    turntable(&["--video", s(&gif), "--skip-existing"]);
    let (frames, width, height, _) = probe(&gif).expect("ffprobe reads the GIF");
    assert_eq!((frames, width, height), (6, 45, 33));
    // `render --frames` makes one too, at the frame rate asked for.
    let rendered = dir.path().join("r.##.png");
    let movie = dir.path().join("r.mp4");
    let mut args = vec![
        "render",
        s(&bpt),
        "--frames",
        "1-3",
        "-o",
        s(&rendered),
        "-q",
    ];
    args.extend(["--res", "46x34", "--pixel-samples", "1"]);
    args.extend(["--video", s(&movie), "--video-fps", "12"]);
    reyes_ok(&args);
    let rate = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=r_frame_rate",
        ])
        .args(["-of", "csv=p=0"])
        .arg(&movie)
        .output()
        .expect("ffprobe runs");
    assert_eq!(String::from_utf8_lossy(&rate.stdout).trim(), "12/1");
    // A video without PNG frames, or of an unknown kind, is refused before rendering.
    let exr = dir.path().join("e.#.exr");
    let o = reyes(&["turntable", s(&bpt), "-o", s(&exr), "--video", s(&mp4)]);
    assert_eq!(o.status.code(), Some(2));
    let o = reyes(&["turntable", s(&bpt), "--video", "x.avi"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!exr.with_file_name("e.1.exr").exists());
}
