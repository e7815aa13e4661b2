//! A USD stage converted once for a whole submission: `reyes submit render STAGE.usd ...`
//! submits a conversion job first (`reyes render ... --usd-cache DIR --convert-only`, every
//! frame of the submission, the stage opened once per batch of frames) and makes the array
//! depend on it (`--dependency=afterok`), and every task reads its frames from the cache
//! folder (`--usd-cache DIR`) instead of running the converter: the stage is converted once,
//! not once per task, and the nodes need no Python or usd-core.

use std::path::{Path, PathBuf};

use super::submit_plan::{Job, Wrapped};
use super::submit_script::{frame_list, resource_lines, shell_quote, SbatchOptions, LOG_MARK};

/// The conversion job of a submission: its script and where its log goes.
pub struct Conversion {
    /// The sbatch script.
    pub script: String,
    /// The job's name (its log is NAME.JOBID.log in the log folder).
    pub name: String,
}

/// Whether `job` renders a USD stage, which is then converted ahead of the array.
pub fn applies(job: &Job) -> bool {
    job.wrapped == Wrapped::Render && reyes_importers::usd::is_usd(&job.input)
}

/// The cache folder of a submission: beside its logs, named after the job.
pub fn cache_dir(options: &SbatchOptions) -> PathBuf {
    options
        .log_dir
        .join(format!("{}.usd-cache", options.job_name))
}

/// Points every task of `job` at the cache and returns the conversion job that fills it:
/// every frame of `frames` (`None`: the one frame of a tiled render, which the command's own
/// `--frame` chooses).
pub fn prepare(
    job: &mut Job,
    frames: Option<&[i32]>,
    binary: &Path,
    options: &SbatchOptions,
) -> Conversion {
    let cache = cache_dir(options);
    job.args.push("--usd-cache".into());
    job.args.push(cache.to_string_lossy().into_owned());
    let name = format!("{}-convert", options.job_name);
    let mut s = format!(
        "#!/bin/bash\n# Written by `reyes submit`: the USD stage\n#   {}\n# converted once, into \
         {}, for every task of the array that depends on this job.\n",
        job.input.display(),
        cache.display()
    );
    s += &format!("#SBATCH --job-name={name}\n");
    s += &format!(
        "#SBATCH --output={}\n",
        options.log_dir.join(format!("{name}.%j.log")).display()
    );
    s += &format!("#SBATCH --chdir={}\n", options.workdir.display());
    s += &resource_lines(options);
    // The tasks' own command line, so the frames converted are the ones they ask for (same
    // time codes, shutter and camera); its --skip-existing does not apply to converting:
    // every frame is converted afresh, in case the stage changed since the last submission.
    let mut words = vec![shell_quote(&binary.to_string_lossy()), "render".into()];
    words.extend(job.args.iter().map(|a| shell_quote(a)));
    if let Some(frames) = frames {
        words.extend(["--frames".into(), frame_list(frames)]);
    }
    words.push("--convert-only".into());
    s += &format!("\n{}\nstatus=$?\n", words.join(" "));
    s += &format!("echo \"{LOG_MARK} convert exit $status\"\nexit $status\n");
    Conversion { script: s, name }
}

/// Why the conversion job failed, read from its log: `None` when it succeeded.
pub fn failure(log: &Path) -> Option<String> {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    if text.contains(&format!("{LOG_MARK} convert exit 0")) {
        return None;
    }
    // The render's error line, else the log's last words.
    let last = text
        .lines()
        .find(|l| l.starts_with("error:"))
        .or_else(|| {
            text.lines()
                .rev()
                .find(|l| !l.trim().is_empty() && !l.starts_with(LOG_MARK))
        })
        .unwrap_or("no message");
    Some(format!(
        "the USD conversion failed ({last}); its log: {}",
        log.display()
    ))
}
