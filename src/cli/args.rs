//! The flags of `reyes render` and `reyes info`, and the parsers that check their values before
//! anything is loaded.

use std::path::{Path, PathBuf};

use clap::Args;

use super::frames::{parse_frames, FrameSpec};
use super::video::MovieArgs;
use reyes_importers::files::References;
use reyes_importers::gltf::{AnimationChoice, CameraChoice};
use reyes_importers::subdivision::Subdivision;
use reyes_importers::LoadOptions;
use reyes_scene::limits::{self, Budget};
use reyes_scene::time::frame_to_seconds;
use reyes_scene::{ExrCompression, FilterKind, PixelFilter};

/// Choices an asset file leaves open.
#[derive(Args)]
pub struct AssetArgs {
    /// glTF: which scene of the file to read (index; default: the file's default scene).
    #[arg(long, value_name = "N")]
    pub scene: Option<usize>,
    /// glTF and USD: which camera to look through: its name (glTF: or its node's; USD: or its
    /// prim path), or an index into the file's cameras (USD: in traversal order); default: the
    /// first.
    #[arg(long, value_name = "NAME|INDEX")]
    pub camera: Option<String>,
    /// glTF: which animation to play: its name or index (`reyes info` lists them), or `all`
    /// at once; default: the first, as Blender plays it.
    #[arg(long, value_name = "NAME|INDEX|all")]
    pub animation: Option<String>,
    /// OBJ: the file's up axis, y (default) or z.
    #[arg(long, value_name = "AXIS", value_parser = ["y", "z"])]
    pub up: Option<String>,
    /// OBJ: metres per file unit (default 1).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub scale: Option<f32>,
    /// glTF: the frame to show, at 24 frames per second from frame 1 (time = (F − 1) / 24 s, as
    /// the reference cases count frames); default: time 0. USD: the time code; default: the
    /// stage's startTimeCode.
    #[arg(long, value_name = "F", allow_negative_numbers = true, value_parser = parse_finite_f32)]
    pub frame: Option<f32>,
    /// Render every polygon mesh as a Catmull-Clark subdivision surface (its limit surface).
    #[arg(long)]
    pub subdivide: bool,
    /// glTF and OBJ: read buffers, images, MTL libraries and texture maps the file names
    /// outside its folder tree too (by default they are refused, symlinks followed).
    #[arg(long)]
    pub allow_external_files: bool,
    /// Most primitives (patches, mesh faces) the scene may expand to, includes and instances
    /// counted (default 10000000).
    #[arg(long, value_name = "N", default_value_t = limits::DEFAULT_MAX_PRIMITIVES)]
    pub max_primitives: u64,
    /// Most mesh triangles the scene may expand to, includes and instances counted (default
    /// 20000000).
    #[arg(long, value_name = "N", default_value_t = limits::DEFAULT_MAX_TRIANGLES)]
    pub max_triangles: u64,
    /// Most objects the scene may expand to, includes and instances counted (default
    /// 1000000).
    #[arg(long, value_name = "N", default_value_t = limits::DEFAULT_MAX_OBJECTS)]
    pub max_objects: u64,
    /// USD: keep the converted frames in DIR and read them from there when the stage, frame,
    /// shutter and camera are the same, so a stage is converted once for many renders
    /// (`reyes submit` converts a sequence's frames this way before its array starts).
    #[arg(long, value_name = "DIR")]
    pub usd_cache: Option<PathBuf>,
}

/// Turns the asset flags into what the importers take, so `render` and `info` read a file the
/// same way.
impl AssetArgs {
    /// The importer options these flags ask for.
    pub fn load_options(&self) -> Result<LoadOptions, String> {
        if let Some(s) = self.scale {
            if !(s.is_finite() && s > 0.0) {
                return Err(format!("--scale {s}: must be a positive number"));
            }
        }
        if let Some(f) = self.frame {
            if !f.is_finite() {
                return Err(format!("--frame {f}: must be a number"));
            }
        }
        Ok(LoadOptions {
            scene: self.scene,
            camera: self.camera.as_deref().map(CameraChoice::parse),
            animation: self.animation.as_deref().map(AnimationChoice::parse),
            up_z: self.up.as_deref() == Some("z"),
            scale: self.scale,
            time: self.frame.map(frame_to_seconds),
            subdivision: if self.subdivide {
                Subdivision::CatmullClark
            } else {
                Subdivision::Auto
            },
            frame: self.frame.map(f64::from),
            shutter: None,
            usd_shutter_frames: None,
            references: if self.allow_external_files {
                References::External
            } else {
                References::Confined
            },
            budget: Budget {
                max_primitives: self.max_primitives,
                max_triangles: self.max_triangles,
                max_objects: self.max_objects,
                ..Budget::default()
            },
            usd_cache: self.usd_cache.clone(),
        })
    }
}

/// The flags of `reyes render`: what to read, and the options that override the scene's own.
#[derive(Args)]
pub struct RenderArgs {
    /// The scene or asset file (not with --case).
    #[arg(
        id = "scene_file",
        value_name = "SCENE",
        required_unless_present = "case",
        conflicts_with = "case"
    )]
    pub scene: Option<PathBuf>,
    /// Render a reference case (`reyes-case/1`, see ../shared/cases/README.md): its scene,
    /// camera, lights, materials, background, frame and filter. Other flags still override it.
    #[arg(long, value_name = "CASE")]
    pub case: Option<PathBuf>,
    #[command(flatten)]
    pub asset: AssetArgs,
    /// Render a sequence of frames in one process (the file is read once): `1-48`, `1-48x2`
    /// (every second), `1,5,9`, a mix (`1-10,20`), or `all` (the file's own range: a glTF
    /// animation's length at 24 fps, a USD stage's start to end time codes, a native scene's
    /// time samples). Outputs need the frame number in their names (`-o out.####.exr`).
    #[arg(long, value_name = "RANGE", value_parser = parse_frames, conflicts_with = "frame")]
    pub frames: Option<FrameSpec>,
    /// Output image; the extension picks the format: .exr (linear RGBA + Z + N) or .png (sRGB).
    /// A run of `#` or a `%04d` in the name is the frame number (`out.####.exr`). Repeat for
    /// several. Default: the scene's outputs, else SCENE-NAME.exr and .png here (with
    /// --frames, SCENE-NAME.####.exr and .png).
    #[arg(short, long = "output", value_name = "FILE")]
    pub output: Vec<PathBuf>,
    /// Shutter open and close in frames relative to the frame (`--shutter -0.25 0.25` is a
    /// 180° shutter centred on the frame); default: the file's (or the case's) shutter.
    #[arg(long, num_args = 2, value_names = ["OPEN", "CLOSE"], allow_negative_numbers = true)]
    pub shutter: Option<Vec<f32>>,
    /// Render without motion blur: the shutter closes at its opening.
    #[arg(long, conflicts_with = "shutter")]
    pub no_motion_blur: bool,
    /// USD: convert the stage at every frame into the --usd-cache folder and render nothing
    /// (frames are converted afresh, in batches with the stage opened once per batch).
    #[arg(long, requires = "usd_cache", conflicts_with = "case")]
    pub convert_only: bool,
    #[command(flatten)]
    pub movie: MovieArgs,
    /// Frames per second of the --video (default: a USD stage's framesPerSecond, else 24; the
    /// frames' own times are unchanged).
    #[arg(long, value_name = "FPS", requires = "video", value_parser = super::turntable::parse_fps)]
    pub video_fps: Option<f32>,
    #[command(flatten)]
    pub image: ImageArgs,
}

/// The flags of `reyes render` and `reyes turntable` that set how an image is made and
/// reported: the options that override a scene's own, the lens, threads and statistics.
#[derive(Args)]
pub struct ImageArgs {
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", value_parser = parse_resolution)]
    pub res: Option<[u32; 2]>,
    /// Stratified samples per pixel: N (N×N) or NxM.
    #[arg(long, value_name = "N", value_parser = parse_pixel_samples)]
    pub pixel_samples: Option<[u32; 2]>,
    /// Seed of the sample pattern (default: the scene's, else 0): another seed moves every
    /// pixel sample, so two renders differ only by their noise; the same seed gives the same
    /// image bit for bit.
    #[arg(long, value_name = "N")]
    pub seed: Option<u32>,
    /// Target micropolygon area in pixels (RenderMan's ShadingRate; at least 0.01).
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub shading_rate: Option<f32>,
    /// Most micropolygons the shading rate may ask for over one layer of the image (pixels /
    /// shading rate; default 1000000000).
    #[arg(long, value_name = "N", default_value_t = limits::DEFAULT_MAX_MICROPOLYGONS)]
    pub max_micropolygons: u64,
    /// How much coarser blurred surfaces are diced: the shading rate times 1 + F · blur / 16,
    /// blur in pixels (RenderMan's motionfactor; 0 dices at the shading rate everywhere).
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    pub motion_factor: Option<f32>,
    /// Accumulated opacity at which a sample counts as opaque and the transparent points
    /// behind are pruned (RenderMan's othreshold; above 0, at most 1; default 0.996).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub opacity_threshold: Option<f32>,
    /// Most time intervals a moving grid's shutter is cut into for the hider's bounds (a power
    /// of two, 1 to 32; 1: bounds over the whole shutter).
    #[arg(long, value_name = "N")]
    pub time_intervals: Option<u32>,
    /// Bucket edge in pixels.
    #[arg(long, value_name = "N")]
    pub bucket_size: Option<u32>,
    /// Most micropolygons per grid.
    #[arg(long, value_name = "N")]
    pub max_grid_size: Option<u32>,
    /// Render threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Write EXR channels as 16-bit halves.
    #[arg(long)]
    pub half: bool,
    /// How flat EXR outputs' scanline blocks are compressed, by OpenEXR's names: `zip` (16
    /// rows a block, the default), `zips` (one row a block) or `none` (fastest to write,
    /// largest). Applies to every flat EXR output, the scene's own too.
    #[arg(long, value_name = "NAME", value_parser = parse_exr_compression)]
    pub exr_compression: Option<ExrCompression>,
    /// No progress bar and no statistics.
    #[arg(short, long)]
    pub quiet: bool,
    /// Write the render's statistics to FILE as one JSON object (also with --quiet).
    #[arg(long, value_name = "FILE")]
    pub stats_json: Option<PathBuf>,
    /// Lens f-stop, for depth of field (with a focus distance, given or the file's).
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    pub fstop: Option<f32>,
    /// Distance in metres to the plane in focus, along the view axis.
    #[arg(long, value_name = "D", allow_negative_numbers = true)]
    pub focus_distance: Option<f32>,
    /// Pixel filter: box, triangle, gaussian, catmull-rom, mitchell or blackman-harris, with an
    /// optional total width in pixels, W or WxH (`box:1`, `gaussian:3`); default width: the
    /// shape's own (box 1, triangle and gaussian 2, catmull-rom and mitchell 4,
    /// blackman-harris 3).
    #[arg(long, value_name = "NAME[:WIDTH]", value_parser = parse_filter)]
    pub filter: Option<PixelFilter>,
    /// Render only a window of the frame, at the whole frame's sample positions (a tile of
    /// it, bit for bit): corners X0 Y0 X1 Y1 in pixels (X1, Y1 exclusive: `--crop 0 0 960
    /// 540`), or as fractions of the frame when any is written with a decimal point
    /// (RenderMan's CropWindow: `--crop 0.5 0 1.0 0.5`). The EXR keeps the whole frame as its
    /// display window and the tile as its data window.
    #[arg(long, num_args = 4, value_names = ["X0", "Y0", "X1", "Y1"])]
    pub crop: Option<Vec<String>>,
    /// Render only the frames whose outputs do not exist yet (resume a stopped sequence).
    #[arg(long)]
    pub skip_existing: bool,
}

/// What the render flags say about the input, for messages and default output names.
impl RenderArgs {
    /// The file the render reads: the case or the scene.
    pub fn input(&self) -> &Path {
        self.case
            .as_deref()
            .or(self.scene.as_deref())
            .expect("clap requires a scene or a case")
    }
}

/// `--exr-compression`: one of OpenEXR's names we write.
pub fn parse_exr_compression(s: &str) -> Result<ExrCompression, String> {
    ExrCompression::named(s).ok_or_else(|| {
        format!(
            "unknown compression `{s}`; the compressions are {}",
            ExrCompression::names()
        )
    })
}

/// A number that must be finite (`--frame`): `inf`, `nan` and values past the type's range
/// (`1e300` as an `f32`) are usage errors, not silently infinite.
pub fn parse_finite_f32(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("'{s}' is not a finite number")),
        Err(_) => Err(format!("'{s}' is not a number")),
    }
}

/// As [`parse_finite_f32`], at double precision (`reyes convert --frame`, a USD time code).
pub fn parse_finite_f64(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("'{s}' is not a finite number")),
        Err(_) => Err(format!("'{s}' is not a number")),
    }
}

/// Parses `AxB` (or, when `square`, a lone `N` as `NxN`) into two positive integers; `what`
/// names the value in the message, so `--res` and `--pixel-samples` share one parser.
fn parse_pair(s: &str, what: &str, square: bool) -> Result<[u32; 2], String> {
    let parse = |x: &str| {
        x.trim()
            .parse::<u32>()
            .ok()
            .filter(|&v| v > 0)
            .ok_or_else(|| format!("'{s}' is not a valid {what}"))
    };
    match s.split_once(['x', 'X']) {
        Some((a, b)) => Ok([parse(a)?, parse(b)?]),
        None if square => {
            let n = parse(s)?;
            Ok([n, n])
        }
        None => Err(format!("'{s}' is not a valid {what}: use WIDTHxHEIGHT")),
    }
}

/// `--res WxH`: rejected by clap, with the flag named, when malformed or too large.
fn parse_resolution(s: &str) -> Result<[u32; 2], String> {
    let r = parse_pair(s, "resolution", false)?;
    if r[0] > 32768 || r[1] > 32768 {
        return Err(format!("resolution {s} is larger than 32768 on a side"));
    }
    Ok(r)
}

/// `--pixel-samples N|NxM`: rejected by clap, with the flag named, when malformed or too many.
fn parse_pixel_samples(s: &str) -> Result<[u32; 2], String> {
    let r = parse_pair(s, "pixel sample count", true)?;
    if r[0] > 64 || r[1] > 64 {
        return Err(format!("pixel samples {s}: at most 64 per axis"));
    }
    Ok(r)
}

/// `--filter NAME[:WIDTH]`: a pixel filter as the scene format names it, with its total width
/// in pixels (`W` or `WXxWY`) or, without one, the shape's own ([`FilterKind::default_width`]).
/// Unknown names and widths that are not numbers are refused here, with the names listed; the
/// width's range is checked with the other options (`check_options`), so both say the same.
pub fn parse_filter(s: &str) -> Result<PixelFilter, String> {
    const NAMES: &str = "box, triangle, gaussian, catmull-rom, mitchell or blackman-harris";
    let (name, width) = match s.split_once(':') {
        Some((name, width)) => (name, Some(width)),
        None => (s, None),
    };
    let kind = match name.trim().to_ascii_lowercase().as_str() {
        "box" => FilterKind::Box,
        "triangle" => FilterKind::Triangle,
        "gaussian" => FilterKind::Gaussian,
        "catmull-rom" => FilterKind::CatmullRom,
        "mitchell" => FilterKind::Mitchell,
        "blackman-harris" => FilterKind::BlackmanHarris,
        _ => return Err(format!("unknown filter '{name}': use {NAMES}")),
    };
    let number = |w: &str| {
        w.trim()
            .parse::<f32>()
            .map_err(|_| format!("filter width '{w}' is not a number (use NAME:W or NAME:WxH)"))
    };
    let width = match width {
        None => [kind.default_width(); 2],
        Some(w) => match w.split_once(['x', 'X']) {
            Some((x, y)) => [number(x)?, number(y)?],
            None => [number(w)?; 2],
        },
    };
    Ok(PixelFilter { kind, width })
}
