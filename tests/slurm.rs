//! `reyes submit`: the sbatch scripts `--dry-run` prints (array range, each task's frames, the
//! recorded binary, refusals), and, through a real Slurm (`tools/slurm-local.sh start`, which
//! `.ci/run` runs), a turntable rendered as a job array equal byte for byte to the same
//! turntable rendered locally, a resubmission rendering only the missing frame, and a failing
//! task reported by `--wait` with a non-zero exit status. The tests that need Slurm skip, with
//! a line saying so, where `sinfo` shows no usable node.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn reyes_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reyes"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run the reyes binary")
}

fn text(out: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 temporary path")
}

/// Small, quick render settings.
const QUICK: [&str; 4] = ["--res", "48x36", "--pixel-samples", "2"];

/// The script `reyes submit --dry-run SUBMIT... -- WRAPPED...` prints, run in `dir`.
fn dry_run(dir: &Path, submit: &[&str], wrapped: &[&str]) -> String {
    let mut args = vec!["submit", "--dry-run"];
    args.extend(submit);
    args.extend(wrapped);
    let out = reyes_in(dir, &args);
    assert!(out.status.success(), "{args:?}: {}", text(&out));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn dry_run_scripts_split_the_frames_into_an_array() {
    let dir = tempfile::tempdir().unwrap();
    let bpt = common::scene_path("teapot.bpt");
    let script = dry_run(
        dir.path(),
        &[
            "--frames-per-task",
            "2",
            "--partition",
            "gpu",
            "--time",
            "10",
        ],
        &["turntable", s(&bpt), "--frames", "6", "-o", "tt.####.png"],
    );
    let binary = std::fs::canonicalize(env!("CARGO_BIN_EXE_reyes")).unwrap();
    let out = dir.path().canonicalize().unwrap().join("tt.####.png");
    for line in [
        "#SBATCH --array=1-3\n".to_string(),
        "#SBATCH --partition=gpu\n".to_string(),
        "#SBATCH --time=10\n".to_string(),
        format!(
            "#SBATCH --output={}\n",
            out.with_file_name("reyes-teapot.%A_%a.log").display()
        ),
        "    [1]=1-2\n    [2]=3-4\n    [3]=5-6\n".to_string(),
        format!(
            "time {} turntable {} --frames 6 -o '{}' --skip-existing --frame-range \"$share\"",
            binary.display(),
            bpt.display(),
            out.display()
        ),
    ] {
        assert!(script.contains(&line), "no {line:?} in\n{script}");
    }

    // A render's frame list with a step, three frames a task; the log folder as given.
    let script = dry_run(
        dir.path(),
        &[
            "--frames-per-task",
            "3",
            "--log-dir",
            "logs",
            "--job-name",
            "shot",
        ],
        &[
            "render",
            "scene.json",
            "--frames",
            "1-10x2",
            "-o",
            "/farm/out.%04d.exr",
            "--threads",
            "4",
        ],
    );
    assert!(script.contains("#SBATCH --array=1-2\n"), "{script}");
    assert!(script.contains("    [1]=1,3,5\n    [2]=7,9\n"), "{script}");
    assert!(script.contains("logs/shot.%A_%a.log\n"), "{script}");
    assert!(
        script.contains("--threads 4 --skip-existing --frames \"$share\"\n"),
        "{script}"
    );

    // The script itself runs as bash reads it.
    let path = dir.path().join("check.sh");
    std::fs::write(&path, &script).unwrap();
    let syntax = Command::new("bash").arg("-n").arg(&path).output().unwrap();
    assert!(syntax.status.success(), "{}", text(&syntax));
}

#[test]
fn submit_refuses_what_a_farm_cannot_run() {
    let dir = tempfile::tempdir().unwrap();
    let refused = |args: &[&str], says: &str| {
        let out = reyes_in(dir.path(), args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", text(&out));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{args:?}: no {says:?} in {err}");
    };
    refused(
        &["submit", "--dry-run", "info", "a.glb"],
        "render or a turntable",
    );
    refused(
        &[
            "submit",
            "--dry-run",
            "render",
            "a.glb",
            "--frames",
            "1-9",
            "-o",
            "a.exr",
        ],
        "frame number",
    );
    refused(
        &["submit", "--dry-run", "render", "a.glb", "-o", "a.#.exr"],
        "--frames",
    );
    // Without sbatch on PATH the message names the packages.
    let out = Command::new(env!("CARGO_BIN_EXE_reyes"))
        .args(["submit", "turntable", "a.glb", "-o", "t.####.png"])
        .current_dir(dir.path())
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("slurm-client") && err.contains("slurm-wlm"),
        "{err}"
    );
}

/// Whether a Slurm answers here with a node to run on; prints a skip line when not.
fn slurm_usable() -> bool {
    let usable = Command::new("sinfo")
        .args(["-h", "-o", "%t"])
        .output()
        .is_ok_and(|o| {
            let states = String::from_utf8_lossy(&o.stdout);
            o.status.success()
                && states
                    .lines()
                    .any(|s| ["idle", "mix", "alloc"].contains(&s.trim()))
        });
    if !usable {
        eprintln!("skipped: no usable Slurm here (tools/slurm-local.sh start makes one)");
    }
    usable
}

/// `reyes submit --frames-per-task 2 --wait turntable teapot.bpt --frames 6 -o PATTERN`.
fn submit_turntable(dir: &Path, outputs: &[&Path]) -> Output {
    let bpt = common::scene_path("teapot.bpt");
    let mut args = vec![
        "submit",
        "--frames-per-task",
        "2",
        "--wait",
        "turntable",
        s(&bpt),
        "--frames",
        "6",
    ];
    for o in outputs {
        args.extend(["-o", s(o)]);
    }
    args.extend(QUICK);
    reyes_in(dir, &args)
}

fn frames(pattern: &Path) -> Vec<PathBuf> {
    (1..=6)
        .map(|f| {
            let name = pattern.file_name().unwrap().to_str().unwrap();
            pattern.with_file_name(name.replace("####", &format!("{f:04}")))
        })
        .collect()
}

#[test]
fn a_turntable_array_equals_the_local_run_and_resubmits_only_whats_missing() {
    if !slurm_usable() {
        return;
    }
    let local = tempfile::tempdir().unwrap();
    let farm = tempfile::tempdir().unwrap();
    let bpt = common::scene_path("teapot.bpt");
    let local_pattern = local.path().join("tt.####.png");
    let mut args = vec!["turntable", s(&bpt), "--frames", "6", "-q", "-o"];
    args.push(s(&local_pattern));
    args.extend(QUICK);
    let out = reyes_in(local.path(), &args);
    assert!(out.status.success(), "{}", text(&out));

    let farm_pattern = farm.path().join("tt.####.png");
    let out = submit_turntable(farm.path(), &[&farm_pattern]);
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("3 tasks (3 succeeded, 0 failed); 6 frames: 6 done, 0 missing"),
        "{}",
        text(&out)
    );
    for (a, b) in frames(&local_pattern).iter().zip(frames(&farm_pattern)) {
        assert_eq!(
            std::fs::read(a).unwrap(),
            std::fs::read(&b).unwrap(),
            "{} differs from the local run",
            b.display()
        );
    }
    for task in 1..=3 {
        assert!(
            stdout.contains(&format!(
                "task {task} (frames {}-{}): COMPLETED",
                2 * task - 1,
                2 * task
            )),
            "{stdout}"
        );
    }

    // Resubmitted after one frame is deleted: only that frame is rendered again.
    let farm_frames = frames(&farm_pattern);
    let kept: Vec<_> = farm_frames
        .iter()
        .map(|f| std::fs::metadata(f).unwrap().modified().unwrap())
        .collect();
    std::fs::remove_file(&farm_frames[2]).unwrap();
    let out = submit_turntable(farm.path(), &[&farm_pattern]);
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("6 frames: 6 done, 0 missing"), "{stdout}");
    assert!(
        stdout.contains("frame 3 ") && !stdout.contains("frame 3 skipped"),
        "{stdout}"
    );
    assert!(stdout.contains("frame 4 skipped"), "{stdout}");
    assert_eq!(
        std::fs::read(&farm_frames[2]).unwrap(),
        std::fs::read(&frames(&local_pattern)[2]).unwrap()
    );
    for (i, f) in farm_frames.iter().enumerate().filter(|(i, _)| *i != 2) {
        assert_eq!(
            std::fs::metadata(f).unwrap().modified().unwrap(),
            kept[i],
            "{} was written again",
            f.display()
        );
    }
}

#[test]
fn a_failing_task_is_reported_by_wait_with_a_nonzero_exit() {
    if !slurm_usable() {
        return;
    }
    let farm = tempfile::tempdir().unwrap();
    let png = farm.path().join("f.####.png");
    let exr = farm.path().join("f.####.exr");
    // Frame 3's EXR cannot be written where a folder of that name stands: task 2 fails.
    std::fs::create_dir(farm.path().join("f.0003.exr")).unwrap();
    let out = submit_turntable(farm.path(), &[&png, &exr]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("3 tasks (2 succeeded, 1 failed); 6 frames: 4 done, 2 missing"),
        "{}",
        text(&out)
    );
    assert!(
        stdout.contains("task 2 (frames 3-4): FAILED (exit 1)"),
        "{stdout}"
    );
    assert!(stdout.contains("missing frames: 3-4"), "{stdout}");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("1 of 3 tasks failed"),
        "{}",
        text(&out)
    );
}

/// The job id `reyes submit` printed (`submitted job 12: ...`).
fn job_id(out: &Output) -> String {
    let stdout = String::from_utf8_lossy(&out.stdout);
    let rest = stdout
        .split("submitted job ")
        .nth(1)
        .unwrap_or_else(|| panic!("no job id in {}", text(out)));
    rest.split(':').next().unwrap().to_string()
}

/// Whether Slurm still has tasks of `job` queued or running.
fn queued(job: &str) -> bool {
    let out = Command::new("squeue")
        .args(["-h", "-r", "-j", job])
        .output()
        .unwrap();
    out.status.success() && !out.stdout.is_empty()
}

#[test]
fn a_task_cancelled_with_scancel_leaves_whole_frames_and_a_resubmission_finishes_the_rest() {
    if !slurm_usable() {
        return;
    }
    let farm = tempfile::tempdir().unwrap();
    let pattern = farm.path().join("k.###.png");
    let bpt = common::scene_path("teapot.bpt");
    let turntable = |range: &str| {
        vec![
            "turntable".to_string(),
            s(&bpt).into(),
            "--frames".into(),
            "200".into(),
            "--frame-range".into(),
            range.into(),
            "-o".into(),
            s(&pattern).into(),
            "--res".into(),
            "320x240".into(),
            "--pixel-samples".into(),
            "3".into(),
        ]
    };
    let mut args: Vec<String> = ["submit", "--frames-per-task", "200"]
        .map(String::from)
        .into();
    args.extend(turntable("1-200"));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = reyes_in(farm.path(), &args);
    assert!(out.status.success(), "{}", text(&out));
    let job = job_id(&out);
    let frames = |dir: &Path| -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with("k."))
            .collect();
        names.sort();
        names
    };
    // Whole frames only: a frame being written has a longer temporary name.
    let whole = |dir: &Path| {
        let names = frames(dir);
        names
            .iter()
            .filter(|n| n.len() == "k.001.png".len())
            .count()
    };
    let start = std::time::Instant::now();
    while whole(farm.path()) < 2 {
        assert!(
            start.elapsed() < std::time::Duration::from_secs(120),
            "no frames appeared"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(Command::new("scancel")
        .arg(&job)
        .status()
        .unwrap()
        .success());
    while queued(&job) {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let written = frames(farm.path());
    assert!(written.len() >= 2 && written.len() < 200, "{written:?}");
    for entry in std::fs::read_dir(farm.path()).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        let whole_frame = name.len() == "k.001.png".len() && name.starts_with("k.");
        assert!(
            whole_frame || name.starts_with("reyes-teapot."),
            "a partial file was left: {name}"
        );
    }
    for name in &written {
        let image = image::open(farm.path().join(name)).unwrap();
        assert_eq!((image.width(), image.height()), (320, 240));
    }

    // Resubmitted up to the frame after the first missing one: only those two render.
    let first_missing = (1..=200)
        .find(|f| !farm.path().join(format!("k.{f:03}.png")).exists())
        .unwrap();
    let range = format!("1-{}", first_missing + 1);
    let mut args: Vec<String> = ["submit", "--wait"].map(String::from).into();
    args.extend(turntable(&range));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = reyes_in(farm.path(), &args);
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let all = first_missing + 1;
    assert!(
        stdout.contains(&format!("{all} frames: {all} done, 0 missing")),
        "{stdout}"
    );
    for f in 1..=all {
        let skipped = stdout.contains(&format!("frame {f} skipped (there already)"));
        assert_eq!(skipped, f < first_missing, "frame {f}: {stdout}");
        assert!(
            stdout.contains(&format!("(frames {f}): COMPLETED")),
            "{stdout}"
        );
    }
}

#[test]
fn tiles_dry_run_is_an_array_of_crop_windows_and_a_merge() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::scene_path("teapot.json");
    let frame = dir.path().join("frame.exr");
    let script = dry_run(
        dir.path(),
        &["--tiles", "3x2"],
        &["render", s(&scene), "-o", s(&frame), "--res", "65x48"],
    );
    assert!(script.contains("#SBATCH --array=1-6"), "{script}");
    assert!(script.contains(r#"[1]="0 0 21 24""#), "{script}");
    assert!(script.contains(r#"[6]="43 24 65 48""#), "{script}");
    assert!(script.contains("--crop ${crops[$task]}"), "{script}");
    assert!(script.contains("--skip-existing"), "{script}");
    assert!(script.contains(" merge ") && script.contains(&format!("-o {}", s(&frame))));
    // One frame only: no --frames (or --crop) in the wrapped command.
    let o = reyes_in(
        dir.path(),
        &[
            "submit",
            "--tiles",
            "2x2",
            "--dry-run",
            "render",
            s(&scene),
            "--frames",
            "1-2",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

/// A 1920×1080 frame, one sample per pixel (quick enough to render five times).
const FULL_HD: [&str; 4] = ["--res", "1920x1080", "--pixel-samples", "1"];

#[test]
fn a_tiled_frame_equals_the_local_render_and_resubmits_only_missing_tiles() {
    if !slurm_usable() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let scene = common::scene_path("teapot.json");
    let (frame, local) = (dir.path().join("frame.exr"), dir.path().join("local.exr"));
    let submit = || {
        let mut args = vec!["submit", "--tiles", "2x2", "--wait", "render", s(&scene)];
        args.extend(["-o", s(&frame)]);
        args.extend(FULL_HD);
        reyes_in(dir.path(), &args)
    };
    let o = submit();
    assert!(o.status.success(), "{}", text(&o));
    let mut args = vec!["render", s(&scene), "-o", s(&local), "-q"];
    args.extend(FULL_HD);
    let o = reyes_in(dir.path(), &args);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        std::fs::read(&frame).unwrap() == std::fs::read(&local).unwrap(),
        "the merged tiles differ from the frame rendered here"
    );
    // Without one tile and the frame, a resubmission renders that tile alone.
    let tile = |k: usize| dir.path().join(format!("frame.tile-{k:04}.exr"));
    let kept = std::fs::metadata(tile(1)).unwrap().modified().unwrap();
    std::fs::remove_file(tile(3)).unwrap();
    std::fs::remove_file(&frame).unwrap();
    let o = submit();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        std::fs::metadata(tile(1)).unwrap().modified().unwrap(),
        kept
    );
    assert!(std::fs::read(&frame).unwrap() == std::fs::read(&local).unwrap());
}

#[test]
fn a_usd_stage_is_converted_once_before_the_array_and_its_frames_equal_a_local_render() {
    let Some(assets) = common::shared("assets") else {
        return;
    };
    let cube = assets.join("usd/openusd/usdrecord-testenv/RecordTest/AnimCube.usda");
    let dir = tempfile::tempdir().unwrap();
    let mut wrapped = vec![
        "render",
        s(&cube),
        "--frames",
        "1-4",
        "--shutter",
        "-0.25",
        "0.25",
    ];
    wrapped.extend(QUICK);
    // The conversion job renders nothing and every task reads the frames it converted.
    let script = dry_run(
        dir.path(),
        &["--frames-per-task", "2"],
        &[&wrapped[..], &["-o", "f.####.exr"]].concat(),
    );
    let cache = dir
        .path()
        .canonicalize()
        .unwrap()
        .join("reyes-AnimCube.usd-cache");
    let (convert, array) = script
        .split_once("# and, once the stage is converted:")
        .expect("a conversion script, then the array's");
    assert!(convert.contains("--frames 1-4 --convert-only"), "{convert}");
    assert!(!convert.contains("--array"), "{convert}");
    assert!(array.contains("#SBATCH --array=1-2"), "{array}");
    assert!(
        array.contains(&format!("--usd-cache {}", cache.display())),
        "{array}"
    );
    if !slurm_usable() {
        return;
    }
    let mut args = vec!["submit", "--frames-per-task", "2", "--wait"];
    args.extend(&wrapped);
    args.extend(["-o", "f.####.exr"]);
    let o = reyes_in(dir.path(), &args);
    assert!(o.status.success(), "{}", text(&o));
    let logs: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("reyes-AnimCube-convert.") && n.ends_with(".log"))
        .collect();
    assert_eq!(logs.len(), 1, "one conversion job: {logs:?}");
    let log = std::fs::read_to_string(dir.path().join(&logs[0])).unwrap();
    assert!(log.contains("converted 4 frames"), "{log}");
    for f in 1..=4 {
        assert!(
            cache.join(format!("frame-{f}/key.json")).is_file(),
            "frame {f} converted"
        );
    }
    let mut args = wrapped.clone();
    args.extend(["-o", "local.####.exr", "-q"]);
    let o = reyes_in(dir.path(), &args);
    assert!(o.status.success(), "{}", text(&o));
    for f in 1..=4 {
        let read =
            |name: &str| std::fs::read(dir.path().join(format!("{name}.{f:04}.exr"))).unwrap();
        assert!(
            read("f") == read("local"),
            "frame {f} differs from the local render"
        );
    }
    // A stage that does not convert fails the conversion job; the array is cancelled and
    // `--wait` says why, naming the conversion's log.
    let bad = dir.path().join("bad.usda");
    std::fs::write(&bad, "#usda 1.0\n(\n  not usd\n").unwrap();
    let o = reyes_in(
        dir.path(),
        &[
            "submit",
            "--wait",
            "render",
            s(&bad),
            "--frames",
            "1-2",
            "-o",
            "b.####.exr",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("the USD conversion failed") && err.contains("bad.usda"),
        "{err}"
    );
    assert!(!dir.path().join("b.0001.exr").exists());
}
