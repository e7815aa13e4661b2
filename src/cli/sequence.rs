//! Rendering frames one after another in one process: `reyes render --frames` and `reyes
//! turntable` hand [`run_frames`] the frames and a way to make each one's scene; it renders
//! them through one [`Renderer`] (one thread pool; textures and patch tables kept), names the
//! outputs by frame, skips frames already written, shows a bar over the frames beside the
//! bucket bar, prints a line per frame and a summary, and stops cleanly on Ctrl-C.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use reyes::render::{aovs_for, write_outputs, Renderer};
use reyes::stats::Stats;
use reyes_scene::SceneDescription;

use super::frames::OutputPattern;
use super::Failure;

/// How a run renders and reports, from the command line.
pub struct RunSettings<'a> {
    /// The file rendered, for messages.
    pub input: &'a Path,
    /// Render threads (all cores when `None`).
    pub threads: Option<usize>,
    /// No bars, no lines, no statistics.
    pub quiet: bool,
    /// Frames whose every output exists are not rendered again.
    pub skip_existing: bool,
    /// Where the statistics go as JSON: one file per frame when the name is numbered, else
    /// one object (a single frame's statistics, or every frame's under `frames`).
    pub stats_json: Option<&'a Path>,
}

impl<'a> RunSettings<'a> {
    /// The settings the image flags give, for the file `input`.
    pub fn new(input: &'a Path, image: &'a super::args::ImageArgs) -> RunSettings<'a> {
        RunSettings {
            input,
            threads: image.threads,
            quiet: image.quiet,
            skip_existing: image.skip_existing,
            stats_json: image.stats_json.as_deref(),
        }
    }
}

/// Held while outputs are written and renamed: Ctrl-C waits for it, so an interrupted render
/// never leaves a half-written image or a temporary file behind.
static WRITING: Mutex<()> = Mutex::new(());

/// Makes Ctrl-C (SIGINT, and SIGTERM as a farm's scheduler sends it) stop the render once any
/// output being written is complete, with exit status 130. Nothing is left half-written: a
/// frame in flight is abandoned before its files are created, and files are only created
/// under temporary names that are renamed when whole.
pub fn stop_cleanly_on_interrupt() {
    // A second handler (tests calling the command twice in one process) is not an error.
    let _ = ctrlc::set_handler(|| {
        let _writing = WRITING.lock();
        eprintln!("\ninterrupted: the frame in flight was not written");
        // `_exit`, not `exit`: the render's threads are still running, and `exit` would run
        // the C libraries' exit handlers under them (Embree's task scheduler tearing down
        // while a worker traces a shadow ray), which can end the process by a signal instead
        // of status 130. Nothing is left to flush: outputs are whole or not begun, and
        // standard error is unbuffered.
        // SAFETY: `_exit` only ends the process.
        unsafe { libc::_exit(130) };
    });
}

/// The output names of `desc` as patterns, checked: with more than one frame every output
/// needs a place for the frame number, or every frame would overwrite the last.
fn output_patterns(desc: &SceneDescription, frames: usize) -> Result<Vec<OutputPattern>, Failure> {
    let patterns = desc
        .options
        .outputs
        .iter()
        .map(|o| OutputPattern::new(&o.path))
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::Usage)?;
    if frames > 1 {
        if let Some(p) = patterns.iter().find(|p| !p.is_numbered()) {
            return Err(Failure::Usage(format!(
                "{}: {frames} frames would all be written to this one file: put the frame \
                 number in the name (out.####.exr or out.%04d.exr)",
                p.pattern().display()
            )));
        }
    }
    Ok(patterns)
}

/// Renders `frames` (`None`: one frame, not numbered) with `scene_for` giving each frame's
/// scene, its options and outputs already set (output names may hold the frame-number
/// placeholder). Errors stop the run at the frame that failed; frames written before it stay.
pub fn run_frames(
    frames: &[Option<i32>],
    settings: &RunSettings,
    scene_for: &mut dyn FnMut(Option<i32>) -> Result<SceneDescription, Failure>,
) -> Result<(), Failure> {
    let Some(&first_frame) = frames.first() else {
        return Err(Failure::Usage("no frames to render".into()));
    };
    let mut first = Some(scene_for(first_frame)?);
    let patterns = output_patterns(first.as_ref().expect("just made"), frames.len())?;
    let stats_pattern = settings
        .stats_json
        .map(OutputPattern::new)
        .transpose()
        .map_err(Failure::Usage)?;
    let mut renderer = Renderer::new(settings.threads).map_err(|e| e.to_string())?;
    let bars = Bars::new(settings.quiet, frames.len());
    let mut report = Report::default();
    let started = Instant::now();
    for (index, &frame) in frames.iter().enumerate() {
        let mut desc = match first.take() {
            Some(desc) => desc,
            None => scene_for(frame)?,
        };
        let number = frame.unwrap_or(1);
        for (out, pattern) in desc.options.outputs.iter_mut().zip(&patterns) {
            out.path = pattern.path_for(number);
        }
        if settings.skip_existing && desc.options.outputs.iter().all(|o| o.path.exists()) {
            report.skipped += 1;
            bars.line(&format!(
                "{}: skipped, its outputs exist",
                frame_name(frame)
            ));
            bars.frame_done(index + 1);
            continue;
        }
        super::overrides::check_writable(&desc.options.outputs)?;
        let aovs = aovs_for(&desc.options.outputs);
        let bucket_bar = bars.bucket_bar();
        let t = Instant::now();
        let (image, stats) = renderer
            .render(&desc, aovs, &|done, total| {
                bucket_bar.set_length(total);
                bucket_bar.set_position(done);
            })
            .map_err(|e| format!("{}: {}{e}", settings.input.display(), frame_prefix(frame)))?;
        {
            let _writing = WRITING.lock();
            write_outputs(&image, &desc.options.outputs, desc.options.background)
                .map_err(|e| e.to_string())?;
        }
        let elapsed = t.elapsed();
        bucket_bar.finish_and_clear();
        if settings.quiet {
            // The statistics that list them are not printed: a texture that failed is still said.
            for w in &stats.warnings {
                eprintln!("warning: {}: {w}", settings.input.display());
            }
        }
        bars.frame_done(index + 1);
        let written: Vec<PathBuf> = desc
            .options
            .outputs
            .iter()
            .map(|o| o.path.clone())
            .collect();
        if let Some(pattern) = &stats_pattern {
            if pattern.is_numbered() || frames.len() == 1 {
                write_json(&pattern.path_for(number), &stats.to_json())?;
            } else {
                report
                    .json
                    .push(serde_json::json!({"frame": number, "stats": stats.to_json()}));
            }
        }
        if frames.len() == 1 && frame.is_none() {
            if !settings.quiet {
                print_single(settings.input, &desc, &stats, &written, settings.stats_json);
            }
        } else {
            bars.line(&frame_line(frame, elapsed, &stats, &written));
        }
        report.add(elapsed, &stats);
    }
    bars.finish();
    if let Some(pattern) = &stats_pattern {
        if !report.json.is_empty() {
            let frames = serde_json::Value::Array(std::mem::take(&mut report.json));
            write_json(pattern.pattern(), &serde_json::json!({ "frames": frames }))?;
        }
    }
    if !settings.quiet && (frames.len() > 1 || frame_is_numbered(frames)) {
        println!("{}", report.summary(frames.len(), started.elapsed()));
    }
    Ok(())
}

/// Whether the one frame of a run was asked for by number (`--frames 7`).
fn frame_is_numbered(frames: &[Option<i32>]) -> bool {
    frames.first().is_some_and(Option::is_some)
}

/// `frame 7`, or `the frame` for a render not given a frame number.
fn frame_name(frame: Option<i32>) -> String {
    frame.map_or_else(|| "the frame".to_string(), |f| format!("frame {f}"))
}

/// `frame 7: ` before a message about a numbered frame.
fn frame_prefix(frame: Option<i32>) -> String {
    frame.map_or_else(String::new, |f| format!("frame {f}: "))
}

/// The line printed when a frame of a sequence is done.
fn frame_line(frame: Option<i32>, elapsed: Duration, stats: &Stats, written: &[PathBuf]) -> String {
    let peak = stats
        .peak_rss_bytes
        .map_or_else(|| "?".to_string(), |b| format!("{} MiB", b >> 20));
    let outputs: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    format!(
        "{}: {:.2} s, {} micropolygons, peak memory {peak} → {}",
        frame_name(frame),
        elapsed.as_secs_f64(),
        stats.micropolygons,
        outputs.join(", ")
    )
}

/// What `reyes render` printed before sequences existed, kept for a single frame: the
/// settings, the statistics and the files written.
fn print_single(
    input: &Path,
    desc: &SceneDescription,
    stats: &Stats,
    written: &[PathBuf],
    stats_json: Option<&Path>,
) {
    let o = &desc.options;
    println!(
        "{}: {}×{}, {}×{} pixel samples, shading rate {}",
        input.display(),
        o.resolution[0],
        o.resolution[1],
        o.pixel_samples[0],
        o.pixel_samples[1],
        o.shading_rate
    );
    println!("{stats}");
    for path in written {
        println!("wrote {}", path.display());
    }
    if let Some(path) = stats_json {
        println!("wrote {}", path.display());
    }
}

/// Writes `value` as pretty JSON with a final newline.
fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), Failure> {
    let mut text = serde_json::to_string_pretty(value).expect("JSON values serialise");
    text.push('\n');
    std::fs::write(path, text).map_err(|e| Failure::Failed(format!("{}: {e}", path.display())))
}

/// The figures of a run, for its summary.
#[derive(Default)]
struct Report {
    rendered: usize,
    skipped: usize,
    render_time: Duration,
    micropolygons: u64,
    peak_rss: Option<u64>,
    /// Each frame's statistics, for a `--stats-json` file without a frame number.
    json: Vec<serde_json::Value>,
}

impl Report {
    fn add(&mut self, elapsed: Duration, stats: &Stats) {
        self.rendered += 1;
        self.render_time += elapsed;
        self.micropolygons += stats.micropolygons;
        self.peak_rss = self.peak_rss.max(stats.peak_rss_bytes);
    }

    fn summary(&self, frames: usize, wall: Duration) -> String {
        let per_frame = if self.rendered > 0 {
            self.render_time.as_secs_f64() / self.rendered as f64
        } else {
            0.0
        };
        let peak = self
            .peak_rss
            .map_or_else(String::new, |b| format!(", peak memory {} MiB", b >> 20));
        format!(
            "{frames} frames: {} rendered, {} skipped, in {:.1} s ({per_frame:.2} s per frame \
             rendered, {} micropolygons){peak}",
            self.rendered,
            self.skipped,
            wall.as_secs_f64(),
            self.micropolygons
        )
    }
}

/// A bar over `frames` frames with an ETA, its line starting with `label` (hidden when
/// `quiet`).
pub fn frames_bar(quiet: bool, frames: usize, label: &str) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(frames as u64);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{label} [{{bar:40}}] {{pos}}/{{len}} ({{elapsed}}, ETA {{eta}})"
        ))
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar
}

/// The progress display: a bar over the frames (with an ETA) above the current frame's bucket
/// bar, or nothing with `--quiet`.
struct Bars {
    multi: Option<MultiProgress>,
    frames: Option<ProgressBar>,
}

impl Bars {
    fn new(quiet: bool, frames: usize) -> Bars {
        if quiet {
            return Bars {
                multi: None,
                frames: None,
            };
        }
        let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
        let bar = (frames > 1).then(|| multi.add(frames_bar(false, frames, "frames   ")));
        Bars {
            multi: Some(multi),
            frames: bar,
        }
    }

    /// A bar over the buckets of the frame about to render (hidden when quiet).
    fn bucket_bar(&self) -> ProgressBar {
        let Some(multi) = &self.multi else {
            return ProgressBar::hidden();
        };
        let bar = multi.add(ProgressBar::new(0));
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} rendering [{bar:40}] {pos}/{len} buckets ({elapsed})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar
    }

    fn frame_done(&self, done: usize) {
        if let Some(bar) = &self.frames {
            bar.set_position(done as u64);
        }
    }

    /// Prints a line above the bars (standard output), unless quiet.
    fn line(&self, text: &str) {
        match &self.multi {
            None => {}
            Some(multi) => {
                multi.suspend(|| println!("{text}"));
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.frames {
            bar.finish_and_clear();
        }
    }
}
