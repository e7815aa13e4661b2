//! The command line's overrides of a scene's own settings, shared by `reyes render` and
//! `reyes turntable`: render options (checked against the limits, with the flag named), the
//! pixel filter, the lens, and the outputs.

use std::path::{Path, PathBuf};

use reyes_scene::crop;
use reyes_scene::limits::{check_options, Budget};
use reyes_scene::{ExrCompression, Output, SceneDescription};

use super::args::ImageArgs;

/// Applies the image flags to the scene's options and checks them (a value out of range is
/// refused naming its flag). `--filter` replaces the scene's pixel filter before the check, so
/// a flag and a file are held to the same limits.
pub fn apply_options(desc: &mut SceneDescription, args: &ImageArgs) -> Result<(), String> {
    let o = &mut desc.options;
    if let Some(r) = args.res {
        // The scene's own crop window is the same part of the frame at the new size.
        o.crop_window = o.crop_window.map(|w| crop::rescale(w, o.resolution, r));
        o.resolution = r;
    }
    if let Some(p) = args.pixel_samples {
        o.pixel_samples = p;
    }
    if let Some(seed) = args.seed {
        o.seed = seed;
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
    if let Some(t) = args.opacity_threshold {
        o.opacity_threshold = t;
    }
    if let Some(b) = args.bucket_size {
        o.bucket_size = b;
    }
    if let Some(g) = args.max_grid_size {
        o.max_grid_size = g;
    }
    if let Some(filter) = args.filter {
        o.pixel_filter = filter;
    }
    if let Some(corners) = &args.crop {
        let window = crop::crop_window_pixels(corners, o.resolution)
            .map_err(|e| format!("--crop {}: {e}", corners.join(" ")))?;
        o.crop_window = Some(window);
    }
    let budget = Budget {
        max_micropolygons: args.max_micropolygons,
        ..Budget::default()
    };
    check_options(o)
        .map_err(|e| {
            let flag = match e.field {
                "resolution" => "--res",
                "pixel_samples" => "--pixel-samples",
                "shading_rate" => "--shading-rate",
                "motion_factor" => "--motion-factor",
                "time_intervals" => "--time-intervals",
                "opacity_threshold" => "--opacity-threshold",
                "bucket_size" => "--bucket-size",
                "max_grid_size" => "--max-grid-size",
                "pixel_filter.width" => "--filter width",
                "crop_window" => "--crop",
                other => other,
            };
            format!("{flag} {}: {}", e.value, e.rule)
        })
        .and_then(|()| budget.check_micropolygons(o))?;
    if args.threads == Some(0) {
        return Err("--threads 0: need at least one thread".into());
    }
    Ok(())
}

/// Applies `--fstop` and `--focus-distance` to the camera (a lens needs both, given or the
/// file's).
pub fn apply_lens(desc: &mut SceneDescription, args: &ImageArgs) -> Result<(), String> {
    let camera = &mut desc.camera;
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

/// Sets the outputs: `given` (`-o`, repeatable) when there are any, else the scene's own, else
/// `STEM.exr` and `STEM.png` here, `STEM.####.*` when `numbered` (a sequence's frames). Each
/// output made here gets the Z and N channels (EXR) and `--half`; every one gets
/// `--exr-compression` when it is given. A name that is neither .exr nor .png is refused.
pub fn set_outputs(
    desc: &mut SceneDescription,
    given: &[PathBuf],
    image: &ImageArgs,
    input: &Path,
    numbered: bool,
) -> Result<(), String> {
    let o = &mut desc.options;
    let output = |path: PathBuf| Output {
        path,
        aovs: vec!["Z".into(), "N".into()],
        half_float: image.half,
        compression: ExrCompression::default(),
    };
    if !given.is_empty() {
        o.outputs = given.iter().cloned().map(output).collect();
    } else if o.outputs.is_empty() {
        let stem = input
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "render".into());
        let number = if numbered { ".####" } else { "" };
        o.outputs = ["exr", "png"]
            .iter()
            .map(|ext| output(PathBuf::from(format!("{stem}{number}.{ext}"))))
            .collect();
    }
    if let Some(compression) = image.exr_compression {
        for out in &mut o.outputs {
            out.compression = compression;
        }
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

/// Checks before rendering that every output can be written (its folder exists and takes a
/// new file, or the file exists and opens for writing), so a render is not lost to a path it
/// could never have written. A file made for the check is removed again.
pub fn check_writable(outputs: &[Output]) -> Result<(), String> {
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
