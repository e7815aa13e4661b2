//! The sbatch script `reyes submit` writes: a job array of one task per share of the frames,
//! each task running the recorded `reyes` binary with the wrapped command line (`submit_plan`)
//! and its share, between two lines in its log that `submit_report` reads back (when it
//! started and on which node, when it ended and how, and the render's CPU time).

use std::path::{Path, PathBuf};

use super::submit_plan::Job;

/// `frames` cut into shares of `per_task` frames each, in order.
pub fn shares(frames: &[i32], per_task: usize) -> Vec<Vec<i32>> {
    frames
        .chunks(per_task.max(1))
        .map(<[i32]>::to_vec)
        .collect()
}

/// A share as `--frames` reads it: runs of consecutive frames as `A-B`, joined by commas.
pub fn frame_list(frames: &[i32]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < frames.len() {
        let mut j = i;
        while j + 1 < frames.len() && frames[j + 1] == frames[j] + 1 {
            j += 1;
        }
        parts.push(if j == i {
            frames[i].to_string()
        } else {
            format!("{}-{}", frames[i], frames[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

/// A word as bash reads it back unchanged: plain when it holds only safe characters, else in
/// single quotes.
pub fn shell_quote(word: &str) -> String {
    let safe = !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_./=,+-:@%".contains(c));
    if safe {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// What the `#SBATCH` lines say besides the array, from the submit options.
#[derive(Debug, Clone, Default)]
pub struct SbatchOptions {
    /// `--job-name`.
    pub job_name: String,
    /// Where the per-task logs go (absolute).
    pub log_dir: PathBuf,
    /// The folder the tasks run in (absolute).
    pub workdir: PathBuf,
    /// `--partition`, `--time`, `--cpus-per-task`, `--mem` as given.
    pub partition: Option<String>,
    /// Wall-clock limit per task.
    pub time: Option<String>,
    /// CPUs per task.
    pub cpus_per_task: Option<u32>,
    /// Memory per task.
    pub mem: Option<String>,
    /// Further sbatch options, one `#SBATCH` line each.
    pub extra: Vec<String>,
}

/// The line a task writes to its log before and after rendering; `reyes submit --wait` reads
/// it back (`submit_report`).
pub const LOG_MARK: &str = "reyes-submit:";

/// The per-task log's file name pattern (Slurm fills in `%A`, the array's job id, and `%a`,
/// the task).
pub fn log_pattern(job_name: &str) -> String {
    format!("{job_name}.%A_%a.log")
}

/// The `#SBATCH` lines of the submit flags every script of a job shares: partition, time,
/// CPUs, memory and the extra sbatch options.
pub fn resource_lines(options: &SbatchOptions) -> String {
    let mut lines = Vec::new();
    if let Some(p) = &options.partition {
        lines.push(format!("--partition={p}"));
    }
    if let Some(t) = &options.time {
        lines.push(format!("--time={t}"));
    }
    if let Some(c) = options.cpus_per_task {
        lines.push(format!("--cpus-per-task={c}"));
    }
    if let Some(m) = &options.mem {
        lines.push(format!("--mem={m}"));
    }
    lines.extend(options.extra.iter().cloned());
    lines.iter().map(|l| format!("#SBATCH {l}\n")).collect()
}

/// The sbatch script: a job array of one task per share, each running `reyes` (at `binary`)
/// with the job's command line and its share of the frames.
pub fn script(job: &Job, per_task: usize, binary: &Path, options: &SbatchOptions) -> String {
    let shares = shares(&job.frames, per_task);
    let mut s = String::from("#!/bin/bash\n");
    s += &format!(
        "# Written by `reyes submit` (reyes {}): {} frames of\n#   {}\n\
         # in {} tasks of up to {per_task}. Each task renders its share with --skip-existing:\n\
         # resubmitting renders only what is missing. Assumes a shared filesystem and this\n\
         # reyes binary on every node.\n",
        env!("CARGO_PKG_VERSION"),
        job.frames.len(),
        job.input.display(),
        shares.len(),
    );
    let mut sbatch = |line: String| s += &format!("#SBATCH {line}\n");
    sbatch(format!("--job-name={}", options.job_name));
    sbatch(format!("--array=1-{}", shares.len()));
    sbatch(format!(
        "--output={}",
        options
            .log_dir
            .join(log_pattern(&options.job_name))
            .display()
    ));
    sbatch(format!("--chdir={}", options.workdir.display()));
    s += &resource_lines(options);
    s += "\nset -u\n\n# Each task's share of the frames, by array index.\nshares=(\n";
    for (i, share) in shares.iter().enumerate() {
        s += &format!("    [{}]={}\n", i + 1, frame_list(share));
    }
    s += ")\n\n";
    s += "task=${SLURM_ARRAY_TASK_ID:?run this script with sbatch: it is a job array}\n";
    s += "share=${shares[$task]}\n";
    s += &format!(
        "echo \"{LOG_MARK} task $task frames $share host $(hostname) start $(date +%s.%N)\"\n"
    );
    // bash's `time` prints the render's CPU time to the log (stderr) when it ends.
    s += &format!("TIMEFORMAT=\"{LOG_MARK} task $task cpu %3U %3S\"\n");
    let mut words = vec![
        "time".to_string(),
        shell_quote(&binary.to_string_lossy()),
        job.wrapped.name().into(),
    ];
    words.extend(job.args.iter().map(|a| shell_quote(a)));
    words.push(job.wrapped.share_flag().into());
    words.push("\"$share\"".into());
    if !job.has_threads {
        words.push("--threads".into());
        words.push("\"${SLURM_CPUS_ON_NODE:-1}\"".into());
    }
    s += &words.join(" ");
    s += "\nstatus=$?\n";
    s += &format!("echo \"{LOG_MARK} task $task frames $share end $(date +%s.%N) exit $status\"\n");
    s += "exit $status\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::submit_plan::read_job;
    use std::ffi::OsString;

    #[test]
    fn shares_and_frame_lists() {
        let frames: Vec<i32> = (1..=7).collect();
        assert_eq!(shares(&frames, 3), [vec![1, 2, 3], vec![4, 5, 6], vec![7]]);
        assert_eq!(frame_list(&[1, 2, 3]), "1-3");
        assert_eq!(frame_list(&[1, 3, 5]), "1,3,5");
        assert_eq!(frame_list(&[1, 2, 5, 6, 9]), "1-2,5-6,9");
        assert_eq!(frame_list(&[-2, -1, 0]), "-2-0");
        assert_eq!(shell_quote("/a/b.exr"), "/a/b.exr");
        assert_eq!(shell_quote("/a/b.####.exr"), "'/a/b.####.exr'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
    }

    #[test]
    fn the_script_runs_each_share_through_the_recorded_binary() {
        let command: Vec<OsString> = ["turntable", "t.bpt", "--frames", "5", "-o", "f.####.png"]
            .iter()
            .map(OsString::from)
            .collect();
        let j = read_job(&command, Path::new("/work/shots"), &|_, _| Ok(vec![])).unwrap();
        let options = SbatchOptions {
            job_name: "tt".into(),
            log_dir: "/logs".into(),
            workdir: "/work/shots".into(),
            cpus_per_task: Some(2),
            extra: vec!["--qos=low".into()],
            ..SbatchOptions::default()
        };
        let s = script(&j, 2, Path::new("/opt/reyes"), &options);
        for line in [
            "#SBATCH --array=1-3\n",
            "#SBATCH --output=/logs/tt.%A_%a.log\n",
            "#SBATCH --cpus-per-task=2\n",
            "#SBATCH --qos=low\n",
            "    [1]=1-2\n    [2]=3-4\n    [3]=5\n",
            "time /opt/reyes turntable /work/shots/t.bpt --frames 5 -o '/work/shots/f.####.png' \
             --skip-existing --frame-range \"$share\" --threads \"${SLURM_CPUS_ON_NODE:-1}\"\n",
        ] {
            assert!(s.contains(line), "no {line:?} in\n{s}");
        }
    }
}
