//! The `reyes` command line: render a scene, or describe what a file holds.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use reyes::render::{aovs_for, render, write_outputs};
use reyes_importers::gltf::CameraChoice;
use reyes_importers::subdivision::{self, Subdivision};
use reyes_importers::usd;
use reyes_importers::{load_scene_with, LoadOptions};
use reyes_scene::limits::check_options;
use reyes_scene::time::{frame_to_seconds, seconds_to_frame, FRAMES_PER_SECOND};
use reyes_scene::{Output, Primitive, SceneDescription};

/// A Reyes (micropolygon) renderer.
#[derive(Parser)]
#[command(
    name = "reyes",
    version,
    about,
    long_about = None,
    after_help = "Render options (see `reyes render --help`):\n  \
        reyes render SCENE [-o OUT.exr|OUT.png]... [--res WxH] [--pixel-samples N|NxM]\n               \
        [--shading-rate R] [--bucket-size N] [--max-grid-size N] [--threads N] [--half] [--quiet]"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene or asset file: native .json, .gltf/.glb, .obj, .usd/.usda/.usdc/.usdz, or a .bpt / Newell teaset patch file.
    Render(RenderArgs),
    /// Convert a USD stage to a native scene (JSON plus a .bin buffer beside it) for inspection
    /// and editing.
    Convert {
        /// The USD file (.usd, .usda, .usdc, .usdz).
        file: PathBuf,
        /// The native scene to write (.json); its buffer is written beside it as STEM.bin.
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
        /// The USD time code to convert (default: the stage's startTimeCode).
        #[arg(long, value_name = "F")]
        frame: Option<f64>,
        /// Which camera to use: its prim path or name, or an index in traversal order (default:
        /// the first).
        #[arg(long, value_name = "PATH|INDEX")]
        camera: Option<String>,
        /// Shutter open and close in time codes relative to the frame (default: the camera's).
        #[arg(long, num_args = 2, value_names = ["OPEN", "CLOSE"], allow_negative_numbers = true)]
        shutter: Option<Vec<f64>>,
    },
    /// Print what a scene file holds: options, camera, lights, materials, objects, primitives.
    Info {
        /// The scene file.
        file: PathBuf,
        #[command(flatten)]
        asset: AssetArgs,
    },
}

/// Choices an asset file leaves open.
#[derive(Args)]
struct AssetArgs {
    /// glTF: which scene of the file to read (index; default: the file's default scene).
    #[arg(long, value_name = "N")]
    scene: Option<usize>,
    /// glTF and USD: which camera to look through: its name (glTF: or its node's; USD: or its
    /// prim path), or an index into the file's cameras (USD: in traversal order); default: the
    /// first.
    #[arg(long, value_name = "NAME|INDEX")]
    camera: Option<String>,
    /// OBJ: the file's up axis, y (default) or z.
    #[arg(long, value_name = "AXIS", value_parser = ["y", "z"])]
    up: Option<String>,
    /// OBJ: metres per file unit (default 1).
    #[arg(long, value_name = "S")]
    scale: Option<f32>,
    /// glTF: the frame to show, at 24 frames per second from frame 1 (time = (F − 1) / 24 s, as
    /// the reference cases count frames); default: time 0. USD: the time code; default: the
    /// stage's startTimeCode.
    #[arg(long, value_name = "F")]
    frame: Option<f32>,
    /// Render every polygon mesh as a Catmull-Clark subdivision surface (its limit surface).
    #[arg(long)]
    subdivide: bool,
}

impl AssetArgs {
    /// The importer options these flags ask for.
    fn load_options(&self) -> Result<LoadOptions, String> {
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
            up_z: self.up.as_deref() == Some("z"),
            scale: self.scale,
            time: self.frame.map(frame_to_seconds),
            subdivision: if self.subdivide {
                Subdivision::CatmullClark
            } else {
                Subdivision::Auto
            },
            frame: self.frame.map(f64::from),
        })
    }
}

#[derive(Args)]
struct RenderArgs {
    /// The scene or asset file (not with --case).
    #[arg(required_unless_present = "case", conflicts_with = "case")]
    scene: Option<PathBuf>,
    /// Render a reference case (`reyes-case/1`, see ../shared/cases/README.md): its scene,
    /// camera, lights, materials, background, frame and filter. Other flags still override it.
    #[arg(long, value_name = "CASE")]
    case: Option<PathBuf>,
    #[command(flatten)]
    asset: AssetArgs,
    /// Output image; the extension picks the format: .exr (linear RGBA + Z + N) or .png (sRGB).
    /// Repeat for several. Default: the scene's outputs, else SCENE-NAME.exr and .png here.
    #[arg(short, long = "output", value_name = "FILE")]
    output: Vec<PathBuf>,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", value_parser = parse_resolution)]
    res: Option<[u32; 2]>,
    /// Stratified samples per pixel: N (N×N) or NxM.
    #[arg(long, value_name = "N", value_parser = parse_pixel_samples)]
    pixel_samples: Option<[u32; 2]>,
    /// Target micropolygon area in pixels (RenderMan's ShadingRate).
    #[arg(long, value_name = "R")]
    shading_rate: Option<f32>,
    /// Bucket edge in pixels.
    #[arg(long, value_name = "N")]
    bucket_size: Option<u32>,
    /// Most micropolygons per grid.
    #[arg(long, value_name = "N")]
    max_grid_size: Option<u32>,
    /// Render threads (default: all cores).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Write EXR channels as 16-bit halves.
    #[arg(long)]
    half: bool,
    /// No progress bar and no statistics.
    #[arg(short, long)]
    quiet: bool,
}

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

fn parse_resolution(s: &str) -> Result<[u32; 2], String> {
    let r = parse_pair(s, "resolution", false)?;
    if r[0] > 32768 || r[1] > 32768 {
        return Err(format!("resolution {s} is larger than 32768 on a side"));
    }
    Ok(r)
}

fn parse_pixel_samples(s: &str) -> Result<[u32; 2], String> {
    let r = parse_pair(s, "pixel sample count", true)?;
    if r[0] > 64 || r[1] > 64 {
        return Err(format!("pixel samples {s}: at most 64 per axis"));
    }
    Ok(r)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => run_render(args),
        Command::Info { file, asset } => run_info(&file, &asset),
        Command::Convert {
            file,
            output,
            frame,
            camera,
            shutter,
        } => run_convert(&file, &output, frame, camera, shutter),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

/// Loads a scene or asset file, printing the reader's warnings to standard error.
fn load(path: &Path, options: &LoadOptions) -> Result<SceneDescription, String> {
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
            "bucket_size" => "--bucket-size",
            "max_grid_size" => "--max-grid-size",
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

impl RenderArgs {
    /// The file the render reads: the case or the scene.
    fn input(&self) -> &Path {
        self.case
            .as_deref()
            .or(self.scene.as_deref())
            .expect("clap requires a scene or a case")
    }
}

/// Loads a reference case's scene with the case applied, printing warnings.
fn load_case(path: &Path) -> Result<SceneDescription, String> {
    let case = reyes_importers::case::read_case(path).map_err(|e| e.to_string())?;
    let (scene, warnings) = reyes_importers::case::case_scene(&case).map_err(|e| e.to_string())?;
    let prefix = format!("{}: ", path.display());
    for w in case.warnings.iter().chain(&warnings) {
        // Some warnings name the case file already.
        eprintln!("warning: {prefix}{}", w.strip_prefix(&prefix).unwrap_or(w));
    }
    Ok(scene)
}

fn run_render(args: RenderArgs) -> Result<(), String> {
    let mut desc = match &args.case {
        Some(case) => {
            let a = &args.asset;
            if a.scene.is_some()
                || a.camera.is_some()
                || a.frame.is_some()
                || a.up.is_some()
                || a.scale.is_some()
            {
                return Err(format!(
                    "{}: --scene, --camera, --frame, --up and --scale do not apply with --case: \
                     the case says which frame and camera to render",
                    case.display()
                ));
            }
            let mut desc = load_case(case)?;
            if a.subdivide {
                let mut warnings = Vec::new();
                subdivision::apply(&mut desc, Subdivision::CatmullClark, &mut warnings);
                for w in warnings {
                    eprintln!("warning: {w}");
                }
            }
            desc
        }
        None => load(args.input(), &args.asset.load_options()?)?,
    };
    apply_overrides(&mut desc, &args)?;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} rendering [{bar:40}] {pos}/{len} buckets ({elapsed})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar
    };
    let aovs = aovs_for(&desc.options.outputs);
    let (frame, stats) = render(&desc, aovs, args.threads, &|done, total| {
        bar.set_length(total);
        bar.set_position(done);
    })
    .map_err(|e| format!("{}: {e}", args.input().display()))?;
    bar.finish_and_clear();
    write_outputs(&frame, &desc.options.outputs, desc.options.background)
        .map_err(|e| e.to_string())?;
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
    }
    Ok(())
}

/// `reyes convert`: a USD stage to a native scene file, then read back to check it loads.
fn run_convert(
    file: &Path,
    output: &Path,
    frame: Option<f64>,
    camera: Option<String>,
    shutter: Option<Vec<f64>>,
) -> Result<(), String> {
    if !usd::is_usd(file) {
        return Err(format!(
            "{}: convert reads USD files (.usd, .usda, .usdc, .usdz)",
            file.display()
        ));
    }
    if let Some(f) = frame.filter(|f| !f.is_finite()) {
        return Err(format!("--frame {f}: must be a number"));
    }
    let options = usd::UsdOptions {
        frame,
        camera,
        shutter: shutter.map(|s| [s[0], s[1]]),
    };
    let report = usd::convert(file, output, &options).map_err(|e| e.to_string())?;
    for w in &report.warnings {
        eprintln!("warning: {}: {w}", file.display());
    }
    for line in usd::describe(&report) {
        println!("{line}");
    }
    println!("wrote {} ({} objects)", output.display(), report.objects);
    if let Err(e) = reyes_importers::native::read(output) {
        eprintln!("warning: the converted scene does not load in this build: {e}");
    }
    Ok(())
}

fn run_info(file: &Path, asset: &AssetArgs) -> Result<(), String> {
    let options = asset.load_options()?;
    let (desc, stage) = if usd::is_usd(file) {
        let usd_options = usd::UsdOptions {
            frame: options.frame,
            camera: options.camera.as_ref().map(usd::camera_arg),
            shutter: None,
        };
        let (desc, report) = usd::read(file, &usd_options).map_err(|e| e.to_string())?;
        for w in &report.warnings {
            eprintln!("warning: {}: {w}", file.display());
        }
        (desc, Some(report))
    } else {
        (load(file, &options)?, None)
    };
    let o = &desc.options;
    println!("{}", file.display());
    for line in stage.iter().flat_map(usd::describe) {
        println!("{line}");
    }
    println!(
        "options: {}×{}, pixel samples {}×{}, shading rate {}, bucket size {}, max grid size {}, filter {:?} {}×{}",
        o.resolution[0],
        o.resolution[1],
        o.pixel_samples[0],
        o.pixel_samples[1],
        o.shading_rate,
        o.bucket_size,
        o.max_grid_size,
        o.pixel_filter.kind,
        o.pixel_filter.width[0],
        o.pixel_filter.width[1]
    );
    let c = &desc.camera;
    println!(
        "camera: {:?}, near {} far {}, shutter {:?}{}",
        c.projection,
        c.near,
        c.far,
        c.shutter,
        c.fstop.map(|f| format!(", f/{f}")).unwrap_or_default()
    );
    println!("lights: {}", desc.lights.len());
    for l in &desc.lights {
        println!("  {l:?}");
    }
    println!("materials: {}", desc.materials.len());
    for m in &desc.materials {
        println!("  {}: {:?}", m.name, m.model);
        for (slot, t) in m.textures.iter() {
            println!("    {slot} texture: {} (uv set {})", t.image, t.uv_set);
        }
    }
    println!("objects: {}", desc.objects.len());
    let built =
        reyes::scene::Scene::build(&desc).map_err(|e| format!("{}: {e}", file.display()))?;
    for w in &built.warnings {
        eprintln!("warning: {}: {w}", file.display());
    }
    let mut counts = vec![0usize; desc.objects.len()];
    for p in &built.primitives {
        counts[p.attributes().object as usize] += 1;
    }
    for (obj, count) in desc.objects.iter().zip(counts) {
        let material = obj
            .material
            .map(|m| desc.materials[m].name.clone())
            .unwrap_or_else(|| "default".into());
        let size = match &obj.primitive {
            Primitive::PolygonMesh {
                points,
                face_vertex_counts,
                ..
            } => format!(
                " ({} faces, {} points)",
                face_vertex_counts.len(),
                points.len()
            ),
            Primitive::SubdivisionMesh(m) => format!(
                " ({} faces, {} points)",
                m.face_vertex_counts.len(),
                m.points.len()
            ),
            _ => String::new(),
        };
        println!(
            "  {}: {}{size} → {} primitives, material {}, {} transform sample(s)",
            obj.name,
            obj.primitive.type_name(),
            count,
            material,
            obj.object_to_world.len()
        );
    }
    let is_gltf = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"));
    if is_gltf {
        let inv = reyes_importers::gltf::inventory(file).map_err(|e| e.to_string())?;
        println!(
            "file: {} nodes, {} meshes, {} skins, {} images, {} textures",
            inv.nodes, inv.meshes, inv.skins, inv.images, inv.textures
        );
        if !inv.extensions_used.is_empty() {
            println!("extensions used: {}", inv.extensions_used.join(", "));
        }
        println!("cameras in the file: {}", inv.cameras.len());
        for c in &inv.cameras {
            println!("  {c}");
        }
        let ranges = reyes_importers::gltf::animation_ranges(file).map_err(|e| e.to_string())?;
        println!("animations: {}", ranges.len());
        for (name, start, end) in ranges {
            println!(
                "  {name}: {start:.3} s to {end:.3} s (frames {:.1} to {:.1} at {FRAMES_PER_SECOND} fps)",
                seconds_to_frame(start),
                seconds_to_frame(end)
            );
        }
    }
    let (mut bicubic, mut bilinear) = (0, 0);
    for p in &built.primitives {
        match p {
            reyes::primitives::Primitive::Bicubic(_) => bicubic += 1,
            reyes::primitives::Primitive::Bilinear(_) => bilinear += 1,
        }
    }
    println!("primitives: {bicubic} bicubic patches, {bilinear} bilinear patches");
    Ok(())
}
