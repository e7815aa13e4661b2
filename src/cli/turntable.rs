//! `reyes turntable`: an asset seen from every side over one full turn, rendered as a numbered
//! sequence in one process (the asset is read and posed once; the frames share textures and
//! patch tables), optionally made into a video and a contact sheet.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use reyes_importers::sequence::{FrameTime, Sequence};
use reyes_importers::turntable::{LightRig, Orbit, Turntable, TurntableOptions};

use super::args::{AssetArgs, ImageArgs};
use super::frames::{parse_frames, FrameSpec};
use super::overrides;
use super::sequence::{self, run_frames, RunSettings};
use super::video::{self, MovieArgs};
use super::Failure;

/// What turns (`--orbit`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OrbitArg {
    /// The camera circles the asset.
    Camera,
    /// The asset turns in front of a still camera.
    Object,
}

/// Where the lights keep their place (`--lights`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LightsArg {
    /// With the camera: every side of the asset is lit alike, as on a studio turntable.
    Camera,
    /// With the asset: the light falls on one side, which comes round and goes.
    World,
}

/// The flags of `reyes turntable`.
#[derive(Args)]
pub struct TurntableArgs {
    /// The asset to turn: any file `reyes render` reads (.gltf/.glb, .obj, .usd*, .json, .bpt).
    pub file: PathBuf,
    #[command(flatten)]
    pub asset: AssetArgs,
    /// Frames in one full turn; the loop is seamless (a frame after the last would equal the
    /// first).
    #[arg(long, value_name = "N", default_value_t = 48,
          value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub frames: u32,
    /// Render only these frames of the turn (`1-12`, `5`, `1-48x4`, as `render --frames`
    /// reads them): a farm task's share, or a look at a few angles. Default: all.
    #[arg(long, value_name = "RANGE", value_parser = parse_frames)]
    pub frame_range: Option<FrameSpec>,
    /// Frames per second: of the turntable's time line and of the video.
    #[arg(long, value_name = "FPS", default_value_t = 24.0, value_parser = parse_fps)]
    pub fps: f32,
    /// What turns: the camera around the asset, or the asset in front of the camera.
    #[arg(long, value_enum, default_value_t = OrbitArg::Camera)]
    pub orbit: OrbitArg,
    /// The camera's elevation above the asset's centre, in degrees (the framing keeps the
    /// asset's bounding sphere in view from every angle).
    #[arg(long, value_name = "DEG", default_value_t = 30.0, allow_negative_numbers = true,
          value_parser = parse_elevation)]
    pub elevation: f32,
    /// Motion blur along the orbit, with a shutter of SHUTTER frames centred on each frame
    /// (0.5 when no value is given: a 180° shutter).
    #[arg(long, value_name = "SHUTTER", num_args = 0..=1, default_missing_value = "0.5",
          value_parser = parse_shutter)]
    pub motion_blur: Option<f32>,
    /// Where the default lights keep their place: with the camera (every side lit alike) or
    /// with the asset (world).
    #[arg(long, value_enum, default_value_t = LightsArg::Camera)]
    pub lights: LightsArg,
    /// Use the asset's own lights instead of the default rig.
    #[arg(long)]
    pub file_lights: bool,
    /// Start from the asset's own camera (it orbits the centre of the asset's bound) instead
    /// of framing the asset.
    #[arg(long)]
    pub file_camera: bool,
    /// Output images; a run of `#` or a `%04d` in the name is the frame number (default:
    /// ASSET-NAME.####.png here). Repeat for several (.exr, .png).
    #[arg(short, long = "output", value_name = "FILE")]
    pub output: Vec<PathBuf>,
    #[command(flatten)]
    pub movie: MovieArgs,
    #[command(flatten)]
    pub image: ImageArgs,
}

/// A number within the range `ok` accepts, else `rule` (what the range is) in the message.
fn number_where(s: &str, ok: impl Fn(f32) -> bool, rule: &str) -> Result<f32, String> {
    let v: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if ok(v) {
        Ok(v)
    } else {
        Err(format!("{s}: {rule}"))
    }
}

/// `--fps` (and `render --video-fps`): above 0, at most 1000.
pub(super) fn parse_fps(s: &str) -> Result<f32, String> {
    number_where(
        s,
        |v| v > 0.0 && v <= 1000.0,
        "frames per second must be above 0 and at most 1000",
    )
}

/// `--elevation`: strictly between −90 and 90 degrees (straight down or up has no orbit).
fn parse_elevation(s: &str) -> Result<f32, String> {
    number_where(
        s,
        |v| v.abs() < 90.0,
        "the elevation must be between −90 and 90 degrees",
    )
}

/// `--motion-blur SHUTTER`: 0 to 1000 frames.
fn parse_shutter(s: &str) -> Result<f32, String> {
    number_where(
        s,
        |v| (0.0..=1000.0).contains(&v),
        "the shutter must be 0 to 1000 frames",
    )
}

/// `reyes turntable`: reads and poses the asset once (at `--frame`, default its first), frames
/// it, renders every frame of the turn and makes the video and contact sheet asked for.
pub fn run_turntable(args: TurntableArgs) -> Result<(), Failure> {
    let settings = RunSettings::new(&args.file, &args.image);
    video::check_ffmpeg(&args.movie).map_err(Failure::Usage)?;
    sequence::stop_cleanly_on_interrupt();
    let options = args.asset.load_options().map_err(Failure::Usage)?;
    let (asset_file, warnings) = Sequence::open(&args.file, &options).map_err(|e| e.to_string())?;
    let (mut asset, more) = asset_file
        .scene_at(&FrameTime::of(&options))
        .map_err(|e| e.to_string())?;
    for w in warnings.into_iter().chain(more) {
        eprintln!("warning: {}: {w}", args.file.display());
    }
    overrides::apply_options(&mut asset, &args.image).map_err(Failure::Usage)?;
    let outputs = if args.output.is_empty() {
        let stem = args
            .file
            .file_stem()
            .map_or_else(|| "turntable".into(), |s| s.to_string_lossy().into_owned());
        vec![PathBuf::from(format!("{stem}.####.png"))]
    } else {
        args.output.clone()
    };
    overrides::set_outputs(&mut asset, &outputs, &args.image, &args.file, true)
        .map_err(Failure::Usage)?;
    let movie = video::plan(&args.movie, &asset.options.outputs).map_err(Failure::Usage)?;
    let turntable_options = TurntableOptions {
        frames: args.frames,
        fps: args.fps,
        elevation_deg: args.elevation,
        orbit: match args.orbit {
            OrbitArg::Camera => Orbit::Camera,
            OrbitArg::Object => Orbit::Object,
        },
        lights: match args.lights {
            LightsArg::Camera => LightRig::Camera,
            LightsArg::World => LightRig::World,
        },
        shutter_frames: args.motion_blur,
        file_camera: args.file_camera,
        file_lights: args.file_lights,
    };
    let (turntable, warnings) = Turntable::new(asset, turntable_options)
        .map_err(|e| Failure::Failed(format!("{}: {e}", args.file.display())))?;
    for w in warnings {
        eprintln!("warning: {}: {w}", args.file.display());
    }
    let numbers = match &args.frame_range {
        None | Some(FrameSpec::All) => turntable.frames(),
        Some(FrameSpec::List(list)) => {
            if let Some(bad) = list.iter().find(|&&f| f < 1 || f > args.frames as i32) {
                return Err(Failure::Usage(format!(
                    "--frame-range: frame {bad} is not in the turn's frames 1-{}",
                    args.frames
                )));
            }
            list.clone()
        }
    };
    let frames: Vec<Option<i32>> = numbers.iter().copied().map(Some).collect();
    run_frames(&frames, &settings, &mut |frame| {
        let mut desc = turntable.frame(frame.unwrap_or(1));
        overrides::apply_lens(&mut desc, &args.image).map_err(Failure::Usage)?;
        Ok(desc)
    })?;
    movie.make(&numbers, args.fps, args.image.quiet)
}
