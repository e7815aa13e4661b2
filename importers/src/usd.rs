//! USD stages (`.usd`, `.usda`, `.usdc`, `.usdz`) through the usd-core helper script.
//!
//! USD is read by Pixar's own library, not re-implemented: `tools/usd2reyes.py` (built into
//! this crate and written to a temporary folder when run) opens the stage with `pxr`, composes
//! it, and writes a native `reyes-scene/1` JSON file with one binary buffer plus a report (the
//! stage's time codes, frame rate, up axis, units and the warnings). [`read`] converts into a
//! temporary folder and loads the result with [`crate::native::read`]; [`convert`] writes the
//! converted scene where the user asks, for `reyes convert`.
//!
//! The Python that runs the script is the first of: `$REYES_PYTHON`, the repository's
//! `.venv-usd/bin/python` (made by the README's set-up), `python3`. When it lacks `pxr` the
//! error names the install command ([`INSTALL_HINT`]).
//!
//! A stage without a camera gets [`defaults::auto_camera`], one without lights
//! [`defaults::default_lights`], as the other asset readers do.

use crate::defaults;
use crate::error::ImportError;
use crate::scene::{ImageSource, SceneDescription};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The converter script, carried inside the binary so an installed `reyes` needs no checkout.
pub(crate) const SCRIPT: &str = include_str!("../../tools/usd2reyes.py");

/// Its UsdSkel module (skinning and blend shapes), which it imports from beside itself.
pub(crate) const SKIN_MODULE: &str = include_str!("../../tools/usd_skin.py");

/// How to get `pxr`, named in the error when it is missing.
pub const INSTALL_HINT: &str = "python3 -m venv .venv-usd && .venv-usd/bin/pip install usd-core \
                                numpy (in the reyes checkout), or set REYES_PYTHON to a Python \
                                that has usd-core and numpy";

/// Choices a USD stage leaves open.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UsdOptions {
    /// The USD time code to convert (`--frame`); default: the stage's startTimeCode when it
    /// authors a time range, else its earliest time samples.
    pub frame: Option<f64>,
    /// Which camera to look through (`--camera`): a prim path or name, or an index in traversal
    /// order; default: the first.
    pub camera: Option<String>,
    /// Shutter open and close in time codes relative to the frame (a reference case's shutter
    /// in frames, as a case counts a USD frame as one time code); default: the camera's.
    /// [`convert_with_shutter_seconds`] takes it in seconds instead.
    pub shutter: Option<[f64; 2]>,
    /// Most objects the converter may expand point instancers into (`--max-objects`); more
    /// is refused before they are made. Default: [`crate::scene::limits::DEFAULT_MAX_OBJECTS`].
    pub max_objects: Option<u64>,
}

/// What the converter says about the stage besides the scene: its time line, axes, units and
/// warnings. It exists for `reyes info` and for the warnings a render prints.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
pub struct StageReport {
    /// The stage's startTimeCode (USD's default 0 when unauthored).
    pub start_time_code: f64,
    /// The stage's endTimeCode.
    pub end_time_code: f64,
    /// timeCodesPerSecond: seconds in the scene are time codes divided by this.
    pub time_codes_per_second: f64,
    /// framesPerSecond, the playback rate.
    pub frames_per_second: f64,
    /// Whether the stage authors a start and end time code.
    pub has_time_range: bool,
    /// `"Y"` or `"Z"`.
    pub up_axis: String,
    /// Metres per scene unit (0.01 when unauthored).
    pub meters_per_unit: f64,
    /// Whether metersPerUnit is authored.
    pub meters_per_unit_authored: bool,
    /// The time code converted, or `None` when the stage has no time line and none was asked.
    pub frame: Option<f64>,
    /// Shutter open and close used, in time codes relative to the frame.
    pub shutter: [f64; 2],
    /// Camera prim paths in traversal order (what `--camera` indexes).
    pub cameras: Vec<String>,
    /// What was skipped or approximated, each naming its prim.
    pub warnings: Vec<String>,
    /// Objects written.
    pub objects: usize,
    /// Whether the stage had a camera (else the auto camera is used).
    pub has_camera: bool,
    /// Whether the stage had lights (else the default lights are used).
    pub has_lights: bool,
}

/// The report file: the stage report, or the converter's error.
#[derive(Deserialize)]
#[serde(untagged)]
enum ReportFile {
    Error { error: ConversionFailure },
    Report(StageReport),
}

#[derive(Deserialize)]
struct ConversionFailure {
    prim: String,
    message: String,
}

/// Whether `path` names a USD file by its extension.
pub fn is_usd(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| ["usd", "usda", "usdc", "usdz"].contains(&e.to_ascii_lowercase().as_str()))
}

/// The `--camera` value the converter takes for a command-line camera choice.
pub fn camera_arg(choice: &crate::gltf::CameraChoice) -> String {
    match choice {
        crate::gltf::CameraChoice::Index(i) => i.to_string(),
        crate::gltf::CameraChoice::Name(name) => name.clone(),
    }
}

/// The Python interpreter to run the converter with: `$REYES_PYTHON`, the checkout's
/// `.venv-usd`, or `python3`.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("REYES_PYTHON") {
        return p.into();
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv-usd/bin/python");
    if venv.exists() {
        return venv;
    }
    "python3".into()
}

/// Converts the stage at `path` into the native scene `output` (JSON, with `<stem>.bin` and any
/// textures extracted from a .usdz beside it) and returns the converter's report. Errors name
/// the stage file and the prim.
pub fn convert(
    path: &Path,
    output: &Path,
    options: &UsdOptions,
) -> Result<StageReport, ImportError> {
    convert_with_shutter_seconds(path, output, options, None)
}

/// As [`convert`], with the shutter given as `shutter_seconds`: `[open, close]` in seconds on
/// the stage's time line (time code / timeCodesPerSecond), which the converter turns into time
/// codes relative to the frame; it replaces [`UsdOptions::shutter`], and without
/// [`UsdOptions::frame`] the frame is the shutter's open. `None` is [`convert`]. It exists
/// because callers that share one clock across formats ([`crate::LoadOptions::shutter`]) know
/// seconds, while only the stage knows its rate.
pub fn convert_with_shutter_seconds(
    path: &Path,
    output: &Path,
    options: &UsdOptions,
    shutter_seconds: Option<[f64; 2]>,
) -> Result<StageReport, ImportError> {
    let job = UsdJob {
        frame: options.frame,
        shutter_seconds,
    };
    let mut reports = convert_batch(path, options, &[(job, output.to_path_buf())])?;
    Ok(reports.remove(0))
}

/// One frame of a batch conversion ([`convert_batch`]): the time code (`None`: as
/// [`UsdOptions::frame`] says when unset) and the shutter in seconds, as
/// [`convert_with_shutter_seconds`] takes them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UsdJob {
    /// The time code to convert.
    pub frame: Option<f64>,
    /// The shutter in seconds on the stage's time line (replaces the options' shutter).
    pub shutter_seconds: Option<[f64; 2]>,
}

/// Converts the stage at `path` at every job's frame into its output (scene JSON, with its
/// buffer and extracted textures beside it) in one run of the converter, which opens the stage
/// once: a sequence converts its frames in batches this way. The camera and the time-code
/// shutter of `options` apply to every job. Returns each job's report, in order; an error
/// names the stage and the prim.
pub fn convert_batch(
    path: &Path,
    options: &UsdOptions,
    jobs: &[(UsdJob, PathBuf)],
) -> Result<Vec<StageReport>, ImportError> {
    let invalid = |location: &str, message: String| ImportError::Invalid {
        path: path.to_path_buf(),
        location: location.to_string(),
        message,
    };
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| ImportError::Io { path, source }
    };
    crate::files::check_bounded(path, crate::files::Kind::Scene)?;
    // An absolute path, so that a file named `-x.usda` reaches the converter as a path.
    let path_arg = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let work = tempfile::tempdir().map_err(io(&std::env::temp_dir()))?;
    let script = work.path().join("usd2reyes.py");
    std::fs::write(&script, SCRIPT).map_err(io(&script))?;
    let skin_module = work.path().join("usd_skin.py");
    std::fs::write(&skin_module, SKIN_MODULE).map_err(io(&skin_module))?;
    let reports: Vec<PathBuf> = (0..jobs.len())
        .map(|i| work.path().join(format!("report-{i}.json")))
        .collect();
    let list: Vec<serde_json::Value> = jobs
        .iter()
        .zip(&reports)
        .map(|((job, output), report)| {
            serde_json::json!({
                "output": output,
                "report": report,
                "frame": job.frame,
                "shutter_seconds": job.shutter_seconds,
            })
        })
        .collect();
    let jobs_file = work.path().join("jobs.json");
    std::fs::write(&jobs_file, serde_json::Value::Array(list).to_string())
        .map_err(io(&jobs_file))?;
    let python = python();
    let mut command = Command::new(&python);
    command
        .arg(&script)
        .arg(&path_arg)
        .arg("--jobs")
        .arg(&jobs_file)
        .env("PXR_USDC_EMIT_DEPRECATION_WARNINGS", "0");
    if let Some(c) = &options.camera {
        command.arg(format!("--camera={c}"));
    }
    let max_objects = options
        .max_objects
        .unwrap_or(crate::scene::limits::DEFAULT_MAX_OBJECTS);
    command.arg(format!("--max-objects={max_objects}"));
    let seconds_given = jobs.iter().any(|(job, _)| job.shutter_seconds.is_some());
    if let (Some([open, close]), false) = (options.shutter, seconds_given) {
        command
            .arg("--shutter")
            .arg(open.to_string())
            .arg(close.to_string());
    }
    let run = command.output().map_err(|e| {
        invalid(
            "USD",
            format!(
                "cannot run {} for the USD converter ({e}): {INSTALL_HINT}",
                python.display()
            ),
        )
    })?;
    let stderr = String::from_utf8_lossy(&run.stderr);
    if run.status.code() == Some(3) {
        return Err(invalid(
            "USD",
            format!(
                "{} has no usd-core (pxr) or numpy: {INSTALL_HINT}",
                python.display()
            ),
        ));
    }
    let mut out = Vec::with_capacity(jobs.len());
    for report in &reports {
        let text =
            crate::files::read_text_lossy(report, crate::files::Kind::Text).map_err(|_| {
                invalid(
                    "USD",
                    format!(
                        "the converter failed ({}): {}",
                        run.status,
                        stderr.trim().lines().last().unwrap_or("no message")
                    ),
                )
            })?;
        match serde_json::from_str::<ReportFile>(&text) {
            Ok(ReportFile::Report(report)) => out.push(report),
            Ok(ReportFile::Error { error }) => return Err(invalid(&error.prim, error.message)),
            Err(_) => {
                return Err(invalid(
                    "USD",
                    format!("the converter failed ({}): {}", run.status, stderr.trim()),
                ))
            }
        }
    }
    if !run.status.success() {
        return Err(invalid(
            "USD",
            format!("the converter failed ({}): {}", run.status, stderr.trim()),
        ));
    }
    Ok(out)
}

/// Reads the stage at `path` into a scene description (converted in a temporary folder), with
/// the converter's report. A stage without camera or lights gets the default ones. The
/// camera's shutter is the one converted, in the scene's seconds ([`shutter_seconds`]), so
/// that it lines up with the transform samples whatever the stage's rate.
pub fn read(
    path: &Path,
    options: &UsdOptions,
) -> Result<(SceneDescription, StageReport), ImportError> {
    read_with_shutter_seconds(path, options, None)
}

/// As [`read`], with the shutter in seconds as [`convert_with_shutter_seconds`] takes it.
pub fn read_with_shutter_seconds(
    path: &Path,
    options: &UsdOptions,
    shutter_seconds: Option<[f64; 2]>,
) -> Result<(SceneDescription, StageReport), ImportError> {
    let job = UsdJob {
        frame: options.frame,
        shutter_seconds,
    };
    let mut frames = read_batch(path, options, &[job])?;
    Ok(frames.remove(0))
}

/// As [`read_with_shutter_seconds`] for several frames of one stage, converted in one run of
/// the converter ([`convert_batch`]): each job's scene and report, in order.
pub fn read_batch(
    path: &Path,
    options: &UsdOptions,
    jobs: &[UsdJob],
) -> Result<Vec<(SceneDescription, StageReport)>, ImportError> {
    let work = tempfile::tempdir().map_err(|source| ImportError::Io {
        path: std::env::temp_dir(),
        source,
    })?;
    let outputs: Vec<(UsdJob, PathBuf)> = jobs
        .iter()
        .enumerate()
        .map(|(i, job)| (*job, work.path().join(format!("frame-{i}/scene.json"))))
        .collect();
    let reports = convert_batch(path, options, &outputs)?;
    outputs
        .iter()
        .zip(reports)
        .map(|((_, json), report)| read_converted(path, json, report, work.path()))
        .collect()
}

/// The native scene the converter wrote to `json` (in the folder `work`: a temporary one, or
/// an entry of a [`crate::usd_cache::UsdCache`]) for the stage at `path`, its images read into
/// memory, with the default camera and lights where the
/// stage has none and the converted shutter in the scene's seconds ([`shutter_seconds`]), so
/// that it lines up with the transform samples whatever the stage's rate.
pub(crate) fn read_converted(
    path: &Path,
    json: &Path,
    report: StageReport,
    work: &Path,
) -> Result<(SceneDescription, StageReport), ImportError> {
    let mut scene = crate::native::read(json).map_err(|e| match e {
        ImportError::Invalid {
            location, message, ..
        } => ImportError::Invalid {
            path: path.to_path_buf(),
            location: format!("converted scene: {location}"),
            message,
        },
        ImportError::Io { source, .. } => ImportError::Io {
            path: path.to_path_buf(),
            source,
        },
    })?;
    embed_converted_images(&mut scene, work)?;
    if !report.has_camera {
        let (min, max) = defaults::world_bound(&scene.objects).unwrap_or_default();
        let [w, h] = scene.options.resolution;
        scene.camera = defaults::auto_camera(min, max, w as f32 / h as f32);
    }
    if !report.has_lights {
        scene.lights = defaults::default_lights();
    }
    if let Some(shutter) = self::shutter_seconds(&report) {
        scene.camera.shutter = shutter;
    }
    Ok((scene, report))
}

/// The stage's authored time range, `(startTimeCode, endTimeCode)`, or `None` when it has none
/// (a stage without a time line), for `--frames all`. It converts the stage once at its
/// start to read the converter's report.
pub fn stage_range(path: &Path) -> Result<Option<(f64, f64)>, ImportError> {
    let work = tempfile::tempdir().map_err(|source| ImportError::Io {
        path: std::env::temp_dir(),
        source,
    })?;
    let report = convert(
        path,
        &work.path().join("scene.json"),
        &UsdOptions::default(),
    )?;
    Ok(report
        .has_time_range
        .then_some((report.start_time_code, report.end_time_code)))
}

/// The shutter the converter used, `[open, close]` in the scene's seconds: (frame + offset) /
/// timeCodesPerSecond; `None` when the stage was converted at its earliest samples (no time
/// line). Equal ends mean no blur, at the frame's time. It exists so that a reader of the
/// converted scene knows the instant (or interval) its samples describe.
pub fn shutter_seconds(report: &StageReport) -> Option<[f32; 2]> {
    let frame = report.frame?;
    let tcps = if report.time_codes_per_second > 0.0 {
        report.time_codes_per_second
    } else {
        24.0
    };
    Some(report.shutter.map(|s| ((frame + s) / tcps) as f32))
}

/// Reads the images the converter wrote into the temporary folder `work` (textures extracted
/// from a `.usdz`) into memory, so that they outlive the folder, which is removed when the
/// stage has been read but before the renderer loads its textures.
fn embed_converted_images(scene: &mut SceneDescription, work: &Path) -> Result<(), ImportError> {
    for material in &mut scene.materials {
        for texture in material.textures_mut() {
            let ImageSource::File(file) = &texture.image else {
                continue;
            };
            if !file.starts_with(work) {
                continue;
            }
            let bytes = crate::files::read_bounded(file, crate::files::Kind::Image)?;
            let name = file
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
            texture.image = ImageSource::Embedded {
                name,
                bytes: bytes.into(),
            };
        }
    }
    Ok(())
}

/// The lines `reyes info` prints about a stage: time line, axes and units, cameras.
pub fn describe(report: &StageReport) -> Vec<String> {
    let mut lines = vec![
        format!(
            "stage: time codes {} to {}{}, {} time codes per second, {} frames per second",
            report.start_time_code,
            report.end_time_code,
            if report.has_time_range {
                ""
            } else {
                " (not authored)"
            },
            report.time_codes_per_second,
            report.frames_per_second
        ),
        format!(
            "stage: upAxis {}, metersPerUnit {}{}",
            report.up_axis,
            report.meters_per_unit,
            if report.meters_per_unit_authored {
                ""
            } else {
                " (unauthored: USD's default)"
            }
        ),
        match report.frame {
            Some(f) => format!(
                "converted at time code {f} ({} s), shutter {:?} time codes",
                f / report.time_codes_per_second,
                report.shutter
            ),
            None => "converted at the earliest time samples (no time line)".to_string(),
        },
    ];
    lines.push(format!("stage cameras: {}", report.cameras.len()));
    lines.extend(report.cameras.iter().map(|c| format!("  {c}")));
    lines
}
