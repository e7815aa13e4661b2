//! `reyes render`: load a scene, an asset file or a reference case, apply the command line's
//! overrides, render one frame or a sequence (`--frames`, see `sequence`), write the images
//! and report the statistics.

use std::path::{Path, PathBuf};

use reyes_importers::sequence::{FrameTime, Sequence};
use reyes_importers::subdivision::{self, Subdivision};
use reyes_importers::{load_scene_with, LoadOptions};
use reyes_scene::limits::check_options;
use reyes_scene::time::{frame_to_seconds, frames_to_seconds};
use reyes_scene::{Output, SceneDescription};

use super::args::RenderArgs;
use super::frames::{frame_range, FrameSpec};
use super::sequence::{self, run_frames, RunSettings};
use super::Failure;

/// Loads a scene or asset file, printing the reader's warnings to standard error.
pub fn load(path: &Path, options: &LoadOptions) -> Result<SceneDescription, String> {
    let (scene, warnings) = load_scene_with(path, options).map_err(|e| e.to_string())?;
    for w in warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(scene)
}

/// Applies the command line's overrides to the scene's options and checks them.
fn apply_overrides(desc: &mut SceneDescription, args: &RenderArgs) -> Result<(), String> {
    let o = &mut desc.options;
    if let Some(r) = args.res {
        o.resolution = r;
    }
    if let Some(p) = args.pixel_samples {
        o.pixel_samples = p;
    }
    if let Some(r) = args.shading_rate {
        o.shading_rate = r;
    }
    if let Some(f) = args.motion_factor {
        o.motion_factor = f;
    }
    if let Some(n) = args.time_intervals {
        o.time_intervals = n;
    }
    if let Some(b) = args.bucket_size {
        o.bucket_size = b;
    }
    if let Some(g) = args.max_grid_size {
        o.max_grid_size = g;
    }
    check_options(o).map_err(|e| {
        let flag = match e.field {
            "resolution" => "--res",
            "pixel_samples" => "--pixel-samples",
            "shading_rate" => "--shading-rate",
            "motion_factor" => "--motion-factor",
            "time_intervals" => "--time-intervals",
            "bucket_size" => "--bucket-size",
            "max_grid_size" => "--max-grid-size",
            "pixel_filter.width" => "--filter width",
            other => other,
        };
        format!("{flag} {}: {}", e.value, e.rule)
    })?;
    if args.threads == Some(0) {
        return Err("--threads 0: need at least one thread".into());
    }
    if !args.output.is_empty() {
        o.outputs = args
            .output
            .iter()
            .map(|path| Output {
                path: path.clone(),
                aovs: vec!["Z".into(), "N".into()],
                half_float: args.half,
            })
            .collect();
    } else if o.outputs.is_empty() {
        let stem = args
            .input()
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "render".into());
        // A sequence's default names hold the frame number.
        let number = if args.frames.is_some() { ".####" } else { "" };
        o.outputs = ["exr", "png"]
            .iter()
            .map(|ext| Output {
                path: PathBuf::from(format!("{stem}{number}.{ext}")),
                aovs: vec!["Z".into(), "N".into()],
                half_float: args.half,
            })
            .collect();
    }
    for out in &o.outputs {
        let ext = out
            .path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("exr" | "png")) {
            return Err(format!(
                "{}: unknown image format (use .exr or .png)",
                out.path.display()
            ));
        }
    }
    Ok(())
}

/// The shutter `--shutter` asks for, in seconds around the frame at `frame_time`, checked.
fn shutter_seconds(args: &RenderArgs, frame_time: f32) -> Result<Option<[f32; 2]>, String> {
    let Some(s) = &args.shutter else {
        return Ok(None);
    };
    let (open, close) = (s[0], s[1]);
    if !(open.is_finite() && close.is_finite() && open <= close) {
        return Err(format!(
            "--shutter {open} {close}: must be two finite numbers of frames, open ≤ close"
        ));
    }
    Ok(Some([
        frame_time + frames_to_seconds(open),
        frame_time + frames_to_seconds(close),
    ]))
}

/// Applies the shutter and lens flags to the camera. `frame_time` is the time in seconds of the
/// frame rendered, which `--shutter` is relative to.
fn apply_camera_overrides(
    desc: &mut SceneDescription,
    args: &RenderArgs,
    frame_time: f32,
) -> Result<(), String> {
    let camera = &mut desc.camera;
    if let Some(shutter) = shutter_seconds(args, frame_time)? {
        camera.shutter = shutter;
    }
    if args.no_motion_blur {
        camera.shutter[1] = camera.shutter[0];
    }
    let positive = |v: Option<f32>, flag: &str| match v {
        Some(x) if !(x > 0.0 && x.is_finite()) => {
            Err(format!("{flag} {x}: must be a positive number"))
        }
        _ => Ok(v),
    };
    if let Some(f) = positive(args.fstop, "--fstop")? {
        camera.fstop = Some(f);
    }
    if let Some(d) = positive(args.focus_distance, "--focus-distance")? {
        camera.focus_distance = Some(d);
    }
    if camera.fstop.is_some() && camera.focus_distance.is_none() {
        return Err("--fstop needs a focus distance: give --focus-distance".into());
    }
    Ok(())
}

/// `--filter`: the pixel filter replaces the scene's (or the case's). Its width is checked with
/// the other options in [`apply_overrides`], so a flag and a file are held to the same limits.
fn apply_filter(desc: &mut SceneDescription, args: &RenderArgs) {
    if let Some(filter) = args.filter {
        desc.options.pixel_filter = filter;
    }
}

/// Loads a reference case's scene with the case applied, printing warnings; also the time of
/// the case's frame.
fn load_case(path: &Path) -> Result<(SceneDescription, f32), String> {
    let case = reyes_importers::case::read_case(path).map_err(|e| e.to_string())?;
    let (scene, warnings) = reyes_importers::case::case_scene(&case).map_err(|e| e.to_string())?;
    let prefix = format!("{}: ", path.display());
    for w in case.warnings.iter().chain(&warnings) {
        // Some warnings name the case file already.
        eprintln!("warning: {prefix}{}", w.strip_prefix(&prefix).unwrap_or(w));
    }
    Ok((scene, case.time()))
}

/// The frames `reyes render` renders: `--frames` (with `all` the file's own range), else the
/// one frame `--frame` or the file gives (`None`).
fn frames_to_render(args: &RenderArgs, sequence: &Sequence) -> Result<Vec<Option<i32>>, Failure> {
    let Some(spec) = &args.frames else {
        return Ok(vec![None]);
    };
    let list = match spec {
        FrameSpec::List(list) => list.clone(),
        FrameSpec::All => {
            let range = sequence.frame_range().map_err(|e| e.to_string())?;
            let Some((first, last)) = range else {
                return Err(Failure::Usage(format!(
                    "{}: --frames all: the file has no frame range of its own (nothing in it                      is animated): give the frames, as --frames 1-48",
                    args.input().display()
                )));
            };
            frame_range(first, last).map_err(Failure::Usage)?
        }
    };
    Ok(list.into_iter().map(Some).collect())
}

/// When frame `frame` is (`None`: `--frame`, or the file's default), with the `--shutter`
/// flag's interval around it, as the readers take it.
fn frame_time(args: &RenderArgs, frame: Option<i32>) -> Result<(FrameTime, f32), Failure> {
    let frame = frame.map(|f| f as f32).or(args.asset.frame);
    let frame_time = frame.map_or(0.0, frame_to_seconds);
    let when = FrameTime {
        time: frame.map(frame_to_seconds),
        frame: frame.map(f64::from),
        // The readers sample what moves inside the shutter (glTF keyframes, USD time samples).
        shutter: shutter_seconds(args, frame_time).map_err(Failure::Usage)?,
    };
    Ok((when, frame_time))
}

/// Applies every command-line override to a frame's scene.
fn apply_all(
    desc: &mut SceneDescription,
    args: &RenderArgs,
    frame_time: f32,
) -> Result<(), Failure> {
    apply_camera_overrides(desc, args, frame_time).map_err(Failure::Usage)?;
    apply_filter(desc, args);
    apply_overrides(desc, args).map_err(Failure::Usage)
}

/// Prints each reader warning once over a whole sequence.
#[derive(Default)]
struct Warnings {
    seen: std::collections::HashSet<String>,
}

impl Warnings {
    fn print(&mut self, path: &Path, warnings: Vec<String>) {
        for w in warnings {
            if self.seen.insert(w.clone()) {
                eprintln!("warning: {}: {w}", path.display());
            }
        }
    }
}

/// `reyes render`: the whole command, from reading the input to the statistics. The flag
/// values refused once the scene is read are usage errors (exit status 2); failures to read,
/// render or write are not (1). A sequence (`--frames`) reads the file once and poses it at
/// every frame ([`Sequence`]), so each frame is the image `--frame` gives for it alone.
pub fn run_render(args: RenderArgs) -> Result<(), Failure> {
    let settings = RunSettings {
        input: args.input(),
        threads: args.threads,
        quiet: args.quiet,
        skip_existing: args.skip_existing,
        stats_json: args.stats_json.as_deref(),
    };
    sequence::stop_cleanly_on_interrupt();
    if let Some(case) = &args.case {
        let (mut desc, frame_time) = load_case_input(&args, case)?;
        apply_all(&mut desc, &args, frame_time)?;
        let mut desc = Some(desc);
        return run_frames(&[None], &settings, &mut |_| {
            Ok(desc.take().expect("one frame"))
        });
    }
    let options = args.asset.load_options().map_err(Failure::Usage)?;
    let (sequence, warnings) = Sequence::open(args.input(), &options).map_err(|e| e.to_string())?;
    let mut printed = Warnings::default();
    printed.print(args.input(), warnings);
    let frames = frames_to_render(&args, &sequence)?;
    run_frames(&frames, &settings, &mut |frame| {
        let (when, frame_time) = frame_time(&args, frame)?;
        let (mut desc, warnings) = sequence.scene_at(&when).map_err(|e| e.to_string())?;
        printed.print(args.input(), warnings);
        apply_all(&mut desc, &args, frame_time)?;
        Ok(desc)
    })
}

/// A reference case's scene (which fixes frame and camera, so the asset flags that choose them
/// are refused, and is one frame), with the time of its frame.
fn load_case_input(args: &RenderArgs, case: &Path) -> Result<(SceneDescription, f32), Failure> {
    let a = &args.asset;
    if a.scene.is_some()
        || a.camera.is_some()
        || a.frame.is_some()
        || a.up.is_some()
        || a.scale.is_some()
        || args.frames.is_some()
    {
        return Err(Failure::Usage(format!(
            "{}: --scene, --camera, --frame, --frames, --up and --scale do not apply with              --case: the case says which frame and camera to render",
            case.display()
        )));
    }
    let (mut desc, frame_time) = load_case(case)?;
    if a.subdivide {
        let mut warnings = Vec::new();
        subdivision::apply(&mut desc, Subdivision::CatmullClark, &mut warnings);
        for w in warnings {
            eprintln!("warning: {w}");
        }
    }
    Ok((desc, frame_time))
}
