//! `reyes render`: load a scene, an asset file or a reference case, apply the command line's
//! overrides, render with a progress bar, write the images and report the statistics.

use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use reyes::render::{aovs_for, render, write_outputs};
use reyes::stats::Stats;
use reyes_importers::subdivision::{self, Subdivision};
use reyes_importers::{load_scene_with, LoadOptions};
use reyes_scene::limits::{check_options, Budget};
use reyes_scene::time::{frame_to_seconds, frames_to_seconds};
use reyes_scene::{Output, SceneDescription};

use super::args::RenderArgs;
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
    let budget = Budget {
        max_micropolygons: args.max_micropolygons,
        ..Budget::default()
    };
    budget.check_micropolygons(o)?;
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
        o.outputs = ["exr", "png"]
            .iter()
            .map(|ext| Output {
                path: PathBuf::from(format!("{stem}.{ext}")),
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

/// The scene `reyes render` was asked for: the case (which fixes frame and camera, so the asset
/// flags that choose them are refused) or the scene file read with the asset flags; also the
/// time in seconds of the frame rendered.
fn load_input(args: &RenderArgs) -> Result<(SceneDescription, f32), Failure> {
    let Some(case) = &args.case else {
        let frame_time = args.asset.frame.map_or(0.0, frame_to_seconds);
        let mut options = args.asset.load_options().map_err(Failure::Usage)?;
        // The readers sample what moves inside the shutter (glTF keyframes, USD time samples).
        options.shutter = shutter_seconds(args, frame_time).map_err(Failure::Usage)?;
        return Ok((load(args.input(), &options)?, frame_time));
    };
    let a = &args.asset;
    if a.scene.is_some()
        || a.camera.is_some()
        || a.frame.is_some()
        || a.up.is_some()
        || a.scale.is_some()
    {
        return Err(Failure::Usage(format!(
            "{}: --scene, --camera, --frame, --up and --scale do not apply with --case: \
             the case says which frame and camera to render",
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

/// The bucket progress bar on standard error, hidden with `--quiet`.
fn progress_bar(quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} rendering [{bar:40}] {pos}/{len} buckets ({elapsed})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar
}

/// `reyes render`: the whole command, from reading the input to the statistics. The flag
/// values refused once the scene is read are usage errors (exit status 2); failures to read,
/// render or write are not (1).
pub fn run_render(args: RenderArgs) -> Result<(), Failure> {
    let (mut desc, frame_time) = load_input(&args)?;
    apply_camera_overrides(&mut desc, &args, frame_time).map_err(Failure::Usage)?;
    apply_filter(&mut desc, &args);
    apply_overrides(&mut desc, &args).map_err(Failure::Usage)?;
    check_writable(&desc.options.outputs)?;
    let bar = progress_bar(args.quiet);
    let aovs = aovs_for(&desc.options.outputs);
    let (frame, stats) = render(&desc, aovs, args.threads, &|done, total| {
        bar.set_length(total);
        bar.set_position(done);
    })
    .map_err(|e| format!("{}: {e}", args.input().display()))?;
    bar.finish_and_clear();
    if args.quiet {
        // The statistics that list them are not printed: a texture that failed is still said.
        for w in &stats.warnings {
            eprintln!("warning: {}: {w}", args.input().display());
        }
    }
    write_outputs(&frame, &desc.options.outputs, desc.options.background)
        .map_err(|e| e.to_string())?;
    if let Some(path) = &args.stats_json {
        write_stats_json(path, &stats)?;
    }
    if !args.quiet {
        let o = &desc.options;
        println!(
            "{}: {}×{}, {}×{} pixel samples, shading rate {}",
            args.input().display(),
            o.resolution[0],
            o.resolution[1],
            o.pixel_samples[0],
            o.pixel_samples[1],
            o.shading_rate
        );
        println!("{stats}");
        for out in &o.outputs {
            println!("wrote {}", out.path.display());
        }
        if let Some(path) = &args.stats_json {
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}

/// Checks before rendering that every output can be written (its folder exists and takes a
/// new file, or the file exists and opens for writing), so a render is not lost to a path it
/// could never have written. A file made for the check is removed again.
fn check_writable(outputs: &[Output]) -> Result<(), String> {
    for out in outputs {
        let path = &out.path;
        let existed = path.exists();
        let opened = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path);
        match opened {
            Ok(_) if !existed => {
                let _ = std::fs::remove_file(path);
            }
            Ok(_) => {}
            Err(e) => return Err(format!("{}: cannot write the output: {e}", path.display())),
        }
    }
    Ok(())
}

/// `--stats-json FILE`: the statistics as one JSON object ([`Stats::to_json`]), for scripts
/// that would otherwise scrape the text report.
fn write_stats_json(path: &Path, stats: &Stats) -> Result<(), String> {
    let mut text = serde_json::to_string_pretty(&stats.to_json()).expect("JSON values serialise");
    text.push('\n');
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}
