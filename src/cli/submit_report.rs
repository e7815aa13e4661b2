//! What `reyes submit --wait` says once a job array has finished: each task's state (from
//! `sacct` where the cluster keeps accounting, else from the lines the task's script wrote to
//! its log), its share's frames with their render times (the frame lines `reyes` prints), and
//! which frames are done (every output on disk) or missing.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use super::submit_plan::Job;
use super::submit_script::{frame_list, LOG_MARK};

/// One task of the array as it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskResult {
    /// The array index (1-based).
    pub task: usize,
    /// The frames it was given.
    pub share: Vec<i32>,
    /// The node it ran on, when its log says.
    pub host: Option<String>,
    /// Seconds from its start to its end, when its log says both.
    pub seconds: Option<f64>,
    /// CPU seconds (user and system) of its render, when its log says.
    pub cpu_seconds: Option<f64>,
    /// Whether it succeeded.
    pub ok: bool,
    /// How it ended: Slurm's state (`COMPLETED`, `FAILED`, `CANCELLED`, `TIMEOUT`, ...) with
    /// the exit status, or what its log shows.
    pub state: String,
    /// The frames it rendered, with their render times in seconds.
    pub rendered: BTreeMap<i32, f64>,
    /// The frames it skipped, their outputs there already.
    pub skipped: Vec<i32>,
    /// The last `error:` line of its log.
    pub error: Option<String>,
    /// Its log.
    pub log: PathBuf,
}

/// Reads a task's log (`text`, possibly empty when the task never started).
pub fn read_task_log(task: usize, share: &[i32], log: &Path, text: &str) -> TaskResult {
    let mut result = TaskResult {
        task,
        share: share.to_vec(),
        host: None,
        seconds: None,
        cpu_seconds: None,
        ok: false,
        state: if text.is_empty() {
            "no log: the task did not start, or its log is not on this filesystem".into()
        } else {
            "no end line in its log: killed, cancelled or out of time".into()
        },
        rendered: BTreeMap::new(),
        skipped: Vec::new(),
        error: None,
        log: log.to_path_buf(),
    };
    let mut start = None;
    for line in text.lines() {
        if let Some(mark) = line.strip_prefix(LOG_MARK) {
            let words: Vec<&str> = mark.split_whitespace().collect();
            let after = |key: &str| {
                words
                    .iter()
                    .position(|w| *w == key)
                    .and_then(|i| words.get(i + 1))
                    .copied()
            };
            if let Some(host) = after("host") {
                result.host = Some(host.to_string());
            }
            if let Some(i) = words.iter().position(|w| *w == "cpu") {
                let seconds = |k: usize| words.get(k).and_then(|w| w.parse::<f64>().ok());
                if let (Some(user), Some(system)) = (seconds(i + 1), seconds(i + 2)) {
                    result.cpu_seconds = Some(user + system);
                }
            }
            if let Some(t) = after("start").and_then(|t| t.parse::<f64>().ok()) {
                start = Some(t);
            }
            if let (Some(end), Some(code)) = (
                after("end").and_then(|t| t.parse::<f64>().ok()),
                after("exit").and_then(|c| c.parse::<i32>().ok()),
            ) {
                result.seconds = start.map(|s| end - s);
                result.ok = code == 0;
                result.state = if code == 0 {
                    "COMPLETED".into()
                } else {
                    format!("FAILED (exit {code})")
                };
            }
        } else if let Some(message) = line.strip_prefix("error: ") {
            result.error = Some(message.to_string());
        } else if let Some((frame, rest)) = frame_line(line) {
            if rest.starts_with("skipped") {
                result.skipped.push(frame);
            } else if let Some(seconds) = rest.split(" s,").next().and_then(|s| s.parse().ok()) {
                result.rendered.insert(frame, seconds);
            }
        }
    }
    result
}

/// `frame 7: REST` as a sequence prints a frame's line: the frame and the rest.
fn frame_line(line: &str) -> Option<(i32, &str)> {
    let (frame, rest) = line.strip_prefix("frame ")?.split_once(": ")?;
    Some((frame.parse().ok()?, rest))
}

/// Each task's state as `sacct` reports it, or `None` when the cluster keeps no accounting
/// (`sacct` missing or failing, as on the local one-node Slurm).
pub fn sacct_states(job_id: &str) -> Option<BTreeMap<usize, (bool, String)>> {
    let out = Command::new("sacct")
        .args(["-j", job_id, "-X", "-n", "-P", "-o", "JobID,State,ExitCode"])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let states = parse_sacct(job_id, &String::from_utf8_lossy(&out.stdout));
    (!states.is_empty()).then_some(states)
}

/// `sacct -X -n -P -o JobID,State,ExitCode` lines (`12_3|FAILED|1:0`) as task → (succeeded,
/// state); array ranges still pending (`12_[4-6]`) are left out.
pub fn parse_sacct(job_id: &str, text: &str) -> BTreeMap<usize, (bool, String)> {
    let mut states = BTreeMap::new();
    for line in text.lines() {
        let fields: Vec<&str> = line.trim().split('|').collect();
        let [id, state, exit, ..] = fields[..] else {
            continue;
        };
        let Some(task) = id
            .strip_prefix(job_id)
            .and_then(|t| t.strip_prefix('_'))
            .and_then(|t| t.parse::<usize>().ok())
        else {
            continue;
        };
        let ok = state == "COMPLETED";
        let text = if ok {
            state.to_string()
        } else {
            format!("{state} (exit {exit})")
        };
        states.insert(task, (ok, text));
    }
    states
}

/// Whether every output of `frame` is on disk (a file: a folder in its place is not a frame).
pub fn frame_done(job: &Job, frame: i32) -> bool {
    job.outputs.iter().all(|o| o.path_for(frame).is_file())
}

/// The summary printed after the array: a line per task (state, node, time, its frames'
/// times), the failures with their logs' last error, and the frames done and missing.
pub fn summary(job_id: &str, job: &Job, tasks: &[TaskResult]) -> String {
    let done: Vec<i32> = job
        .frames
        .iter()
        .copied()
        .filter(|&f| frame_done(job, f))
        .collect();
    let missing: Vec<i32> = job
        .frames
        .iter()
        .copied()
        .filter(|f| !done.contains(f))
        .collect();
    let failed = tasks.iter().filter(|t| !t.ok).count();
    let mut s = format!(
        "job {job_id}: {} tasks ({} succeeded, {failed} failed); {} frames: {} done, {} missing\n",
        tasks.len(),
        tasks.len() - failed,
        job.frames.len(),
        done.len(),
        missing.len()
    );
    for t in tasks {
        let _ = write!(
            s,
            "  task {} (frames {}): {}",
            t.task,
            frame_list(&t.share),
            t.state
        );
        if let Some(host) = &t.host {
            let _ = write!(s, " on {host}");
        }
        if let Some(seconds) = t.seconds {
            let _ = write!(s, " in {seconds:.2} s");
        }
        if let Some(cpu) = t.cpu_seconds {
            let _ = write!(s, " (CPU {cpu:.2} s)");
        }
        let frames: Vec<String> = t
            .rendered
            .iter()
            .map(|(f, secs)| format!("frame {f} {secs:.3} s"))
            .chain(
                t.skipped
                    .iter()
                    .map(|f| format!("frame {f} skipped (there already)")),
            )
            .collect();
        if !frames.is_empty() {
            let _ = write!(s, "; {}", frames.join(", "));
        }
        s.push('\n');
        if !t.ok {
            if let Some(error) = &t.error {
                let _ = writeln!(s, "    error: {error}");
            }
            let _ = writeln!(s, "    log: {}", t.log.display());
        }
    }
    if !missing.is_empty() {
        let _ = writeln!(s, "missing frames: {}", frame_list(&missing));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_gives_the_tasks_state_and_frame_times() {
        let log = "reyes-submit: task 2 frames 3-4 host node7 start 100.5\n\
                   frame 3: 1.25 s, 1000 micropolygons, peak memory 30 MiB → /o/f.0003.png\n\
                   frame 4: skipped, its outputs exist\n\
                   reyes-submit: task 2 cpu 1.200 0.050\n\
                   reyes-submit: task 2 frames 3-4 end 103.0 exit 0\n";
        let t = read_task_log(2, &[3, 4], Path::new("/l"), log);
        assert!(t.ok);
        assert_eq!(t.state, "COMPLETED");
        assert_eq!(t.host.as_deref(), Some("node7"));
        assert_eq!(t.seconds, Some(2.5));
        assert_eq!(t.cpu_seconds, Some(1.25));
        assert_eq!(t.rendered.get(&3), Some(&1.25));
        assert_eq!(t.skipped, [4]);

        let failed =
            "reyes-submit: task 1 frames 1 host n start 1\nerror: /o/f.0001.exr: Is a directory\n\
                      reyes-submit: task 1 frames 1 end 2 exit 1\n";
        let t = read_task_log(1, &[1], Path::new("/l"), failed);
        assert!(!t.ok);
        assert_eq!(t.state, "FAILED (exit 1)");
        assert_eq!(t.error.as_deref(), Some("/o/f.0001.exr: Is a directory"));

        let killed = read_task_log(
            1,
            &[1],
            Path::new("/l"),
            "reyes-submit: task 1 frames 1 host n start 1\n",
        );
        assert!(!killed.ok);
        assert!(killed.state.contains("killed"));
        assert!(!read_task_log(1, &[1], Path::new("/l"), "").ok);
    }

    #[test]
    fn sacct_lines_give_each_tasks_state() {
        let text =
            "12_1|COMPLETED|0:0\n12_2|FAILED|1:0\n12_3|CANCELLED by 0|0:15\n12_[4-6]|PENDING|0:0\n";
        let states = parse_sacct("12", text);
        assert_eq!(states.len(), 3);
        assert_eq!(states[&1], (true, "COMPLETED".to_string()));
        assert_eq!(states[&2], (false, "FAILED (exit 1:0)".to_string()));
        assert!(!states[&3].0);
        assert!(parse_sacct("13", text).is_empty());
    }
}
