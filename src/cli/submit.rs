//! `reyes submit [SUBMIT OPTIONS] render|turntable ARGS...`: a sequence rendered on a Slurm
//! cluster as a job array, each task rendering a share of the frames with the same command
//! line (`submit_plan` makes the script), submitted with `sbatch`; with `--wait`, the array
//! is watched until it ends and summarised (`submit_report`).
//!
//! Assumes what farms of this kind assume: the scene, its assets and the outputs on a
//! filesystem every node sees under the same paths, and the `reyes` binary that submitted at
//! the path the script records.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use clap::Args;
use reyes_importers::sequence::Sequence;

use super::frames::frame_range;
use super::submit_convert;
use super::submit_plan::{self, Job};
use super::submit_report;
use super::submit_script::{self, SbatchOptions};
use super::submit_tiles;
use super::Failure;

/// The flags of `reyes submit`, before the wrapped command.
#[derive(Args)]
pub struct SubmitArgs {
    /// Frames each task of the array renders (in one process: the file read once).
    #[arg(long, value_name = "N", default_value_t = 1,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub frames_per_task: u32,
    /// The Slurm partition to run in (sbatch --partition).
    #[arg(long, value_name = "NAME")]
    pub partition: Option<String>,
    /// Wall-clock limit per task (sbatch --time: MINUTES, HH:MM:SS, D-HH:MM).
    #[arg(long, value_name = "TIME")]
    pub time: Option<String>,
    /// CPUs per task (sbatch --cpus-per-task); the render uses as many threads unless the
    /// wrapped command gives --threads.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub cpus_per_task: Option<u32>,
    /// Memory per task (sbatch --mem: 4G, 500M).
    #[arg(long, value_name = "SIZE")]
    pub mem: Option<String>,
    /// The job's name (default: reyes-SCENE-NAME); the logs are named after it.
    #[arg(long, value_name = "NAME")]
    pub job_name: Option<String>,
    /// Another sbatch option, as one word (`--sbatch-arg=--qos=low`); repeat for several.
    #[arg(long, value_name = "ARG", allow_hyphen_values = true)]
    pub sbatch_arg: Vec<String>,
    /// Render one frame as COLUMNSxROWS tiles: an array of crop-window tasks (`--crop`) and a
    /// merge job that runs once they all succeed (`--dependency=afterok`) and writes the frame
    /// with `reyes merge`; the wrapped command is one `render` of one frame.
    #[arg(long, value_name = "CxR", value_parser = submit_tiles::parse_tiles)]
    pub tiles: Option<[u32; 2]>,
    /// Print the sbatch script and submit nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Wait until every task has ended, then summarise the tasks and frames; exit status 1 if
    /// a task failed or a frame is missing.
    #[arg(long)]
    pub wait: bool,
    /// Where the per-task logs (NAME.JOBID_TASK.log) and the script go (default: the folder of
    /// the first output).
    #[arg(long, value_name = "DIR")]
    pub log_dir: Option<PathBuf>,
    /// The command each task runs: `render FILE --frames RANGE -o OUT.####.exr ...` or
    /// `turntable ASSET --frames N -o OUT.####.png ...`.
    #[arg(
        required = true,
        trailing_var_arg = true,
        allow_hyphen_values = true,
        value_name = "render|turntable ARGS"
    )]
    pub command: Vec<OsString>,
}

/// `reyes submit`: checks the wrapped command, writes the script and submits it (or prints it
/// with `--dry-run`), and with `--wait` reports how the array ended.
pub fn run_submit(args: SubmitArgs) -> Result<(), Failure> {
    let cwd =
        std::env::current_dir().map_err(|e| Failure::Failed(format!("the current folder: {e}")))?;
    if let Some(tiles) = args.tiles {
        return submit_tiled(&args, tiles, &cwd);
    }
    let mut job = submit_plan::read_job(&args.command, &cwd, &file_frame_range)?;
    let options = sbatch_options(&args, &job, &cwd)?;
    let binary = reyes_binary()?;
    let frames = job.frames.clone();
    let conversion = submit_convert::applies(&job)
        .then(|| submit_convert::prepare(&mut job, Some(&frames), &binary, &options));
    let per_task = args.frames_per_task as usize;
    let script = submit_script::script(&job, per_task, &binary, &options);
    if args.dry_run {
        print_conversion(conversion.as_ref());
        print!("{script}");
        return Ok(());
    }
    check_sbatch()?;
    let write = script_writer(&options)?;
    let converting = submit_conversion(conversion.as_ref(), &write)?;
    let script_path = write(format!("{}.sbatch", options.job_name), &script)?;
    let job_id = sbatch(&script_path, &after(converting.as_ref()))?;
    let shares = submit_script::shares(&job.frames, per_task);
    println!(
        "submitted job {job_id}: {} tasks of up to {per_task} frames ({} frames); script {}, \
         logs {}",
        shares.len(),
        job.frames.len(),
        script_path.display(),
        options
            .log_dir
            .join(format!("{}.{job_id}_*.log", options.job_name))
            .display()
    );
    if !args.wait {
        return Ok(());
    }
    let conversion_failed = wait_for_conversion(converting.as_ref(), &options)?;
    wait_for(&job_id)?;
    report(&job_id, &job, &shares, &options).map_err(|e| match conversion_failed {
        Some(why) => Failure::Failed(format!("job {job_id}: {why}")),
        None => e,
    })
}

/// The `reyes` binary that runs the submission, whose path the scripts record.
fn reyes_binary() -> Result<PathBuf, Failure> {
    std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .map_err(|e| Failure::Failed(format!("the reyes binary's path: {e}")))
}

/// A conversion job submitted: its id and name.
struct Converting {
    id: String,
    name: String,
}

/// `--dry-run`: the conversion job's script (if any), before the scripts that depend on it.
fn print_conversion(conversion: Option<&submit_convert::Conversion>) {
    if let Some(conversion) = conversion {
        print!(
            "{}\n# and, once the stage is converted:\n",
            conversion.script
        );
    }
}

/// Writes the conversion job's script (if any) and submits it.
fn submit_conversion(
    conversion: Option<&submit_convert::Conversion>,
    write: &dyn Fn(String, &str) -> Result<PathBuf, Failure>,
) -> Result<Option<Converting>, Failure> {
    let Some(conversion) = conversion else {
        return Ok(None);
    };
    let path = write(format!("{}.sbatch", conversion.name), &conversion.script)?;
    let id = sbatch(&path, &[])?;
    println!("submitted job {id}: the USD stage converted once, before the frames");
    Ok(Some(Converting {
        id,
        name: conversion.name.clone(),
    }))
}

/// The sbatch flags of a job that runs once `job` has succeeded (none without it). A job whose
/// dependency has failed is cancelled rather than left pending for ever.
fn after(job: Option<&Converting>) -> Vec<String> {
    job.map(|c| after_ok(&c.id)).unwrap_or_default()
}

/// The sbatch flags of a job that runs once job `id` has succeeded, cancelled if it fails.
fn after_ok(id: &str) -> Vec<String> {
    vec![
        format!("--dependency=afterok:{id}"),
        "--kill-on-invalid-dep=yes".into(),
    ]
}

/// Waits for the conversion job (if any) and says why it failed, if it did.
fn wait_for_conversion(
    job: Option<&Converting>,
    options: &SbatchOptions,
) -> Result<Option<String>, Failure> {
    let Some(job) = job else {
        return Ok(None);
    };
    wait_for(&job.id)?;
    let log = options.log_dir.join(format!("{}.{}.log", job.name, job.id));
    Ok(submit_convert::failure(&log))
}

/// A function writing a script into the log folder (made here), returning its path.
fn script_writer(
    options: &SbatchOptions,
) -> Result<impl Fn(String, &str) -> Result<PathBuf, Failure> + '_, Failure> {
    std::fs::create_dir_all(&options.log_dir)
        .map_err(|e| Failure::Failed(format!("{}: {e}", options.log_dir.display())))?;
    Ok(move |name: String, text: &str| {
        let path = options.log_dir.join(name);
        std::fs::write(&path, text)
            .map(|()| path.clone())
            .map_err(|e| Failure::Failed(format!("{}: {e}", path.display())))
    })
}

/// `reyes submit --tiles`: the tile array, then the merge job depending on it; with `--wait`,
/// waits for both and fails unless every output was written.
fn submit_tiled(args: &SubmitArgs, tiles: [u32; 2], cwd: &Path) -> Result<(), Failure> {
    let mut tiled = submit_tiles::read_tiled(&args.command, cwd, tiles)?;
    let options = sbatch_options(args, &tiled.job, cwd)?;
    let binary = reyes_binary()?;
    let conversion = submit_convert::applies(&tiled.job)
        .then(|| submit_convert::prepare(&mut tiled.job, None, &binary, &options));
    let array = submit_tiles::tiles_script(&tiled, &binary, &options);
    let merge = submit_tiles::merge_script(&tiled, &binary, &options);
    if args.dry_run {
        print_conversion(conversion.as_ref());
        print!(
            "{array}
# and, once every tile has succeeded:
{merge}"
        );
        return Ok(());
    }
    check_sbatch()?;
    let write = script_writer(&options)?;
    let converting = submit_conversion(conversion.as_ref(), &write)?;
    let array_path = write(format!("{}.sbatch", options.job_name), &array)?;
    let merge_path = write(format!("{}-merge.sbatch", options.job_name), &merge)?;
    let array_id = sbatch(&array_path, &after(converting.as_ref()))?;
    let merge_id = sbatch(&merge_path, &after_ok(&array_id))?;
    println!(
        "submitted job {array_id}: {} tiles; merge job {merge_id} after it; scripts in {}",
        tiled.windows.len(),
        options.log_dir.display()
    );
    if !args.wait {
        return Ok(());
    }
    let conversion_failed = wait_for_conversion(converting.as_ref(), &options)?;
    wait_for(&array_id)?;
    wait_for(&merge_id)?;
    if let Some(why) = conversion_failed {
        return Err(Failure::Failed(format!("job {array_id}: {why}")));
    }
    let missing_tiles: Vec<String> = tiled
        .tiles
        .iter()
        .filter(|t| !t.exists())
        .map(|t| t.display().to_string())
        .collect();
    let missing: Vec<String> = tiled
        .outputs
        .iter()
        .filter(|o| !o.exists())
        .map(|o| o.display().to_string())
        .collect();
    if missing.is_empty() {
        for out in &tiled.outputs {
            println!("wrote {}", out.display());
        }
        return Ok(());
    }
    Err(Failure::Failed(format!(
        "job {array_id}: the frame was not written ({}); tiles missing: {} (logs in {}; \
         resubmit the same command to render only those)",
        missing.join(", "),
        if missing_tiles.is_empty() {
            "none".to_string()
        } else {
            missing_tiles.join(", ")
        },
        options.log_dir.display()
    )))
}

/// `render --frames all`: the file's own frame range, read as `reyes render` reads it.
fn file_frame_range(
    input: &Path,
    options: &reyes_importers::LoadOptions,
) -> Result<Vec<i32>, Failure> {
    let (sequence, _) = Sequence::open(input, options).map_err(|e| e.to_string())?;
    match sequence.frame_range().map_err(|e| e.to_string())? {
        Some((first, last)) => frame_range(first, last).map_err(Failure::Usage),
        None => Err(Failure::Usage(format!(
            "{}: --frames all: the file has no frame range of its own: give the frames, as \
             --frames 1-48",
            input.display()
        ))),
    }
}

/// The `#SBATCH` settings from the submit flags, checked so each is one line of the script.
fn sbatch_options(args: &SubmitArgs, job: &Job, cwd: &Path) -> Result<SbatchOptions, Failure> {
    let job_name = match &args.job_name {
        Some(name) => name.clone(),
        None => format!(
            "reyes-{}",
            job.input
                .file_stem()
                .map_or_else(|| "job".into(), |s| s.to_string_lossy().into_owned())
        ),
    };
    if job_name.is_empty()
        || job_name.contains(['/', '%'])
        || job_name.contains(char::is_whitespace)
    {
        return Err(Failure::Usage(format!(
            "--job-name '{job_name}': a name without spaces, '/' or '%' (the logs are named \
             after it)"
        )));
    }
    let given = [&args.partition, &args.time, &args.mem];
    for value in given.into_iter().flatten().chain(&args.sbatch_arg) {
        if value.contains(['\n', '\r']) || value.trim().is_empty() {
            return Err(Failure::Usage(format!(
                "reyes submit: '{value}' is not one line of an sbatch script"
            )));
        }
    }
    let log_dir = match &args.log_dir {
        Some(dir) => std::path::absolute(cwd.join(dir))
            .map_err(|e| Failure::Usage(format!("--log-dir {}: {e}", dir.display())))?,
        None => job.outputs[0]
            .path_for(0)
            .parent()
            .map_or_else(|| cwd.to_path_buf(), Path::to_path_buf),
    };
    Ok(SbatchOptions {
        job_name,
        log_dir,
        workdir: cwd.to_path_buf(),
        partition: args.partition.clone(),
        time: args.time.clone(),
        cpus_per_task: args.cpus_per_task,
        mem: args.mem.clone(),
        extra: args.sbatch_arg.clone(),
    })
}

/// Refuses, naming the packages, when Slurm's client commands are not installed.
fn check_sbatch() -> Result<(), Failure> {
    let found = Command::new("sbatch")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if found {
        Ok(())
    } else {
        Err(Failure::Usage(
            "reyes submit: sbatch is not on PATH: install Slurm's client commands (Debian and \
             Ubuntu: apt install slurm-client, on a cluster's submit host), or try a one-node \
             Slurm on this machine with tools/slurm-local.sh start (slurm-wlm and munge); \
             --dry-run prints the script without Slurm"
                .into(),
        ))
    }
}

/// Submits the script; the job's id.
fn sbatch(script: &Path, extra: &[String]) -> Result<String, Failure> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .args(extra)
        .arg(script)
        .output()
        .map_err(|e| Failure::Failed(format!("sbatch: {e}")))?;
    if !out.status.success() {
        return Err(Failure::Failed(format!(
            "sbatch {} refused the job: {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    // `--parsable` prints `ID` or `ID;CLUSTER`.
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text
        .trim()
        .split(';')
        .next()
        .unwrap_or_default()
        .to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(Failure::Failed(format!(
            "sbatch printed '{}', not a job id",
            text.trim()
        )));
    }
    Ok(id)
}

/// Blocks until no task of the array is queued or running (as `squeue` sees it), saying on
/// standard error how many are left when that changes.
fn wait_for(job_id: &str) -> Result<(), Failure> {
    let mut left_before = usize::MAX;
    let mut failures = 0;
    let mut round = 0u32;
    loop {
        let out = Command::new("squeue")
            .args(["-h", "-r", "-j", job_id, "-o", "%i %t"])
            .output()
            .map_err(|e| Failure::Failed(format!("squeue: {e}")))?;
        let stderr = String::from_utf8_lossy(&out.stderr);
        if out.status.success() {
            failures = 0;
            let left = String::from_utf8_lossy(&out.stdout).lines().count();
            if left == 0 {
                return Ok(());
            }
            if left != left_before {
                eprintln!("job {job_id}: tasks queued or running: {left}");
                left_before = left;
            }
        } else if stderr.contains("Invalid job id") {
            // Finished and already purged from the controller's memory.
            return Ok(());
        } else {
            failures += 1;
            if failures >= 10 {
                return Err(Failure::Failed(format!(
                    "squeue -j {job_id} keeps failing: {}",
                    stderr.trim()
                )));
            }
        }
        // Quick at first (short tasks), then every 5 s so a long array does not load the
        // controller.
        std::thread::sleep(Duration::from_millis(if round < 30 { 500 } else { 5000 }));
        round = round.saturating_add(1);
    }
}

/// Reads every task's log (and `sacct`'s states where accounting exists), prints the summary,
/// and fails when a task failed or a frame is missing.
fn report(
    job_id: &str,
    job: &Job,
    shares: &[Vec<i32>],
    options: &SbatchOptions,
) -> Result<(), Failure> {
    let sacct = submit_report::sacct_states(job_id);
    let tasks: Vec<submit_report::TaskResult> = shares
        .iter()
        .enumerate()
        .map(|(i, share)| {
            let task = i + 1;
            let log = options
                .log_dir
                .join(format!("{}.{job_id}_{task}.log", options.job_name));
            let text = std::fs::read_to_string(&log).unwrap_or_default();
            let mut result = submit_report::read_task_log(task, share, &log, &text);
            if let Some((ok, state)) = sacct.as_ref().and_then(|s| s.get(&task)) {
                result.ok = *ok;
                result.state.clone_from(state);
            }
            result
        })
        .collect();
    print!("{}", submit_report::summary(job_id, job, &tasks));
    let failed = tasks.iter().filter(|t| !t.ok).count();
    let missing = job
        .frames
        .iter()
        .filter(|&&f| !submit_report::frame_done(job, f))
        .count();
    if failed == 0 && missing == 0 {
        Ok(())
    } else {
        Err(Failure::Failed(format!(
            "job {job_id}: {failed} of {} tasks failed, {missing} of {} frames missing \
             (resubmit the same command to render only those)",
            tasks.len(),
            job.frames.len()
        )))
    }
}
