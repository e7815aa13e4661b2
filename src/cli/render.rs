//! `reyes render`: load a scene, an asset file or a reference case, apply the command line's
//! overrides, render one frame or a sequence (`--frames`, see `sequence`), write the images
//! and report the statistics.

use std::path::Path;

use reyes_importers::sequence::{FrameTime, Sequence};
use reyes_importers::subdivision::{self, Subdivision};
use reyes_importers::{load_scene_with, LoadOptions};
use reyes_scene::time::{frame_to_seconds, frames_to_seconds, FRAMES_PER_SECOND};
use reyes_scene::SceneDescription;

use super::args::RenderArgs;
use super::frames::{frame_range, FrameSpec};
use super::overrides;
use super::sequence::{self, run_frames, RunSettings};
use super::video;
use super::Failure;

/// Loads a scene or asset file, printing the reader's warnings to standard error.
pub fn load(path: &Path, options: &LoadOptions) -> Result<SceneDescription, String> {
    let (scene, warnings) = load_scene_with(path, options).map_err(|e| e.to_string())?;
    for w in warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(scene)
}

/// The shutter `--shutter` asks for, in frames from the frame, checked.
fn shutter_frames(args: &RenderArgs) -> Result<Option<[f32; 2]>, String> {
    let Some(s) = &args.shutter else {
        return Ok(None);
    };
    let (open, close) = (s[0], s[1]);
    if !(open.is_finite() && close.is_finite() && open <= close) {
        return Err(format!(
            "--shutter {open} {close}: must be two finite numbers of frames, open ≤ close"
        ));
    }
    Ok(Some([open, close]))
}

/// The shutter `--shutter` asks for, in seconds around the frame at `frame_time`, checked.
fn shutter_seconds(args: &RenderArgs, frame_time: f32) -> Result<Option<[f32; 2]>, String> {
    Ok(shutter_frames(args)?.map(|s| s.map(|frames| frame_time + frames_to_seconds(frames))))
}

/// Applies the shutter flags to the camera: `shutter` (`--shutter` in seconds, where the reader
/// has not already placed it: a case and a USD stage have) and `--no-motion-blur`.
fn apply_shutter(desc: &mut SceneDescription, args: &RenderArgs, shutter: Option<[f32; 2]>) {
    let camera = &mut desc.camera;
    if let Some(shutter) = shutter {
        camera.shutter = shutter;
    }
    if args.no_motion_blur {
        camera.shutter[1] = camera.shutter[0];
    }
}

/// Loads a reference case's scene with the case applied, printing warnings. A `shutter`
/// (frames from the frame, `--shutter`) replaces the case's before the case is applied, so
/// what moves (a turntable's orbit, an animation) is sampled over the shutter rendered, not
/// only over the case's.
fn load_case(path: &Path, shutter: Option<[f32; 2]>) -> Result<SceneDescription, String> {
    let mut case = reyes_importers::case::read_case(path).map_err(|e| e.to_string())?;
    if let Some(offsets) = shutter {
        case.motion_blur = Some(reyes_importers::case::MotionBlur { offsets });
    }
    let (scene, warnings) = reyes_importers::case::case_scene(&case).map_err(|e| e.to_string())?;
    let prefix = format!("{}: ", path.display());
    for w in case.warnings.iter().chain(&warnings) {
        // Some warnings name the case file already.
        eprintln!("warning: {prefix}{}", w.strip_prefix(&prefix).unwrap_or(w));
    }
    Ok(scene)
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
                    "{}: --frames all: the file has no frame range of its own (nothing in it \
                     is animated): give the frames, as --frames 1-48",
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
fn frame_time(args: &RenderArgs, frame: Option<i32>) -> Result<FrameTime, Failure> {
    let frame = frame.map(|f| f as f32).or(args.asset.frame);
    let frame_time = frame.map_or(0.0, frame_to_seconds);
    let when = FrameTime {
        time: frame.map(frame_to_seconds),
        frame: frame.map(f64::from),
        // The readers sample what moves inside the shutter (glTF keyframes, USD time samples).
        shutter: shutter_seconds(args, frame_time).map_err(Failure::Usage)?,
    };
    Ok(when)
}

/// Applies every command-line override to a frame's scene; `shutter` is `--shutter` in
/// seconds where the reader has not placed it already (see [`apply_shutter`]).
fn apply_all(
    desc: &mut SceneDescription,
    args: &RenderArgs,
    shutter: Option<[f32; 2]>,
) -> Result<(), Failure> {
    apply_shutter(desc, args, shutter);
    overrides::apply_lens(desc, &args.image).map_err(Failure::Usage)?;
    overrides::apply_options(desc, &args.image).map_err(Failure::Usage)?;
    overrides::set_outputs(
        desc,
        &args.output,
        &args.image,
        args.input(),
        args.frames.is_some(),
    )
    .map_err(Failure::Usage)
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
    let settings = RunSettings::new(args.input(), &args.image);
    sequence::stop_cleanly_on_interrupt();
    if let Some(case) = &args.case {
        // The case took `--shutter` before it was applied (`load_case`).
        let mut desc = load_case_input(&args, case)?;
        apply_all(&mut desc, &args, None)?;
        let mut desc = Some(desc);
        return run_frames(&[None], &settings, &mut |_| {
            Ok(desc.take().expect("one frame"))
        });
    }
    let mut options = args.asset.load_options().map_err(Failure::Usage)?;
    // A USD stage takes `--shutter` in time codes from its frame, at its own rate.
    let usd = reyes_importers::usd::is_usd(args.input());
    if usd {
        options.usd_shutter_frames = shutter_frames(&args).map_err(Failure::Usage)?;
    }
    let (sequence, warnings) = Sequence::open(args.input(), &options).map_err(|e| e.to_string())?;
    let mut printed = Warnings::default();
    printed.print(args.input(), warnings);
    let frames = frames_to_render(&args, &sequence)?;
    video::check_ffmpeg(&args.movie).map_err(Failure::Usage)?;
    let whens = frames
        .iter()
        .map(|&f| frame_time(&args, f))
        .collect::<Result<Vec<_>, _>>()?;
    if args.convert_only {
        return convert_only(&args, &sequence, &whens);
    }
    sequence.plan(&whens);
    let mut movie = None;
    run_frames(&frames, &settings, &mut |frame| {
        let when = frame_time(&args, frame)?;
        let (mut desc, warnings) = sequence.scene_at(&when).map_err(|e| e.to_string())?;
        printed.print(args.input(), warnings);
        // A stage's camera holds the shutter the converter placed in its own seconds.
        apply_all(&mut desc, &args, if usd { None } else { when.shutter })?;
        if movie.is_none() {
            movie = Some(video::plan(&args.movie, &desc.options.outputs).map_err(Failure::Usage)?);
        }
        Ok(desc)
    })?;
    let numbers: Vec<i32> = frames.iter().map(|f| f.unwrap_or(1)).collect();
    match movie {
        Some(movie) => movie.make(
            &numbers,
            args.video_fps
                .or(sequence.frames_per_second().map(|fps| fps as f32))
                .unwrap_or(FRAMES_PER_SECOND),
            args.image.quiet,
        ),
        None => Ok(()),
    }
}

/// `reyes render --convert-only`: the stage converted at every frame into the USD cache, with
/// a bar over the frames and a line at the end; nothing rendered.
fn convert_only(
    args: &RenderArgs,
    sequence: &Sequence,
    whens: &[FrameTime],
) -> Result<(), Failure> {
    let input = args.input();
    if !reyes_importers::usd::is_usd(input) {
        return Err(Failure::Usage(format!(
            "{}: --convert-only converts USD stages (.usd, .usda, .usdc, .usdz)",
            input.display()
        )));
    }
    let started = std::time::Instant::now();
    let bar = sequence::frames_bar(args.image.quiet, whens.len(), "converting");
    let warnings = sequence
        .convert_frames(whens, &mut |done| bar.set_position(done as u64))
        .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    Warnings::default().print(input, warnings);
    if !args.image.quiet {
        let cache = args.asset.usd_cache.as_deref().expect("clap requires it");
        println!(
            "converted {} frames of {} into {} in {:.1} s",
            whens.len(),
            input.display(),
            cache.display(),
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// A reference case's scene (which fixes frame and camera, so the asset flags that choose them
/// are refused, and is one frame).
fn load_case_input(args: &RenderArgs, case: &Path) -> Result<SceneDescription, Failure> {
    let a = &args.asset;
    if a.scene.is_some()
        || a.camera.is_some()
        || a.frame.is_some()
        || a.up.is_some()
        || a.scale.is_some()
        || a.animation.is_some()
        || args.frames.is_some()
    {
        return Err(Failure::Usage(format!(
            "{}: --scene, --camera, --animation, --frame, --frames, --up and --scale do not \
             apply with --case: the case says which frame and camera to render",
            case.display()
        )));
    }
    let shutter = shutter_frames(args).map_err(Failure::Usage)?;
    let mut desc = load_case(case, shutter)?;
    if a.subdivide {
        let mut warnings = Vec::new();
        subdivision::apply(&mut desc, Subdivision::CatmullClark, &mut warnings);
        for w in warnings {
            eprintln!("warning: {w}");
        }
    }
    Ok(desc)
}
