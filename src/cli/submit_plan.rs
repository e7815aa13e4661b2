//! What `reyes submit` sends to Slurm, worked out without Slurm: the wrapped `render` or
//! `turntable` command line checked by its own clap definition, with its frames and outputs.
//!
//! The wrapped command is rewritten token by token (clap's own definition says which flags take
//! values), so what the user typed is kept: the scene and every output get absolute paths (the
//! tasks run on other machines, from Slurm's working folder), the frame flag (`render --frames`,
//! `turntable --frame-range`) is replaced by each task's share, and `--skip-existing` is added
//! so a resubmitted array renders only what is missing. `submit_script` writes the script.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use clap::{Arg, CommandFactory, Parser};

use super::args::RenderArgs;
use super::frames::{FrameSpec, OutputPattern};
use super::turntable::TurntableArgs;
use super::Failure;
use reyes_importers::LoadOptions;

/// `reyes render ARGS` as `reyes submit` reads the wrapped command.
#[derive(Parser)]
#[command(name = "render", no_binary_name = true)]
pub(super) struct WrappedRender {
    #[command(flatten)]
    pub(super) args: RenderArgs,
}

/// `reyes turntable ARGS` as `reyes submit` reads the wrapped command.
#[derive(Parser)]
#[command(name = "turntable", no_binary_name = true)]
struct WrappedTurntable {
    #[command(flatten)]
    args: TurntableArgs,
}

/// The flags of the wrapped commands whose values are files (the positional scene or asset is
/// one too): made absolute in the script.
const PATH_FLAGS: [&str; 4] = ["output", "stats_json", "video", "contact_sheet"];

/// Which command a farm task runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrapped {
    /// `reyes render FILE --frames RANGE`: a task gets `--frames SHARE`.
    Render,
    /// `reyes turntable ASSET --frames N`: a task gets `--frame-range SHARE`.
    Turntable,
}

impl Wrapped {
    /// The subcommand's name.
    pub fn name(self) -> &'static str {
        match self {
            Wrapped::Render => "render",
            Wrapped::Turntable => "turntable",
        }
    }

    /// The flag a task's share of the frames is given with.
    pub fn share_flag(self) -> &'static str {
        match self {
            Wrapped::Render => "--frames",
            Wrapped::Turntable => "--frame-range",
        }
    }

    /// The clap id of the flag the wrapped command's frames come from, dropped from the
    /// command line (each task gets its share instead).
    fn frames_id(self) -> &'static str {
        match self {
            Wrapped::Render => "frames",
            Wrapped::Turntable => "frame_range",
        }
    }
}

/// The wrapped command, checked and rewritten for the farm.
#[derive(Debug, Clone)]
pub struct Job {
    /// Which command.
    pub wrapped: Wrapped,
    /// The scene or asset, absolute.
    pub input: PathBuf,
    /// Every frame the command renders, in order.
    pub frames: Vec<i32>,
    /// The output patterns, absolute (each with a frame number).
    pub outputs: Vec<OutputPattern>,
    /// The command's arguments after the subcommand, rewritten (absolute paths, no frame flag,
    /// `--skip-existing`); a task appends its share.
    pub args: Vec<String>,
    /// Whether the command chose its thread count (else a task uses the CPUs Slurm gave it).
    pub has_threads: bool,
}

/// Frames known only once the file is read (`render --frames all`): the caller opens the file.
pub type ResolveAll<'a> = &'a dyn Fn(&Path, &LoadOptions) -> Result<Vec<i32>, Failure>;

/// Reads the wrapped command line (`render ...` or `turntable ...`), relative paths taken
/// from `cwd`. `resolve_all` gives a file's own frame range for `render --frames all`.
pub fn read_job(command: &[OsString], cwd: &Path, resolve_all: ResolveAll) -> Result<Job, Failure> {
    let strings = command
        .iter()
        .map(|a| {
            a.to_str()
                .map(str::to_owned)
                .ok_or_else(|| Failure::Usage(format!("{}: not UTF-8", a.to_string_lossy())))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let (name, rest) = strings.split_first().ok_or_else(|| {
        Failure::Usage("reyes submit: give the command to run, render or turntable".into())
    })?;
    let clap_error = |e: clap::Error| {
        Failure::Usage(format!("the wrapped {name} command: {}", clap_message(&e)))
    };
    match name.as_str() {
        "render" => {
            let args = WrappedRender::try_parse_from(rest)
                .map_err(clap_error)?
                .args;
            let cmd = WrappedRender::command();
            if args.case.is_some() {
                return Err(Failure::Usage(
                    "reyes submit render: --case renders one frame; a farm array needs --frames"
                        .into(),
                ));
            }
            let input = absolute(args.input(), cwd)?;
            let frames = match &args.frames {
                None => {
                    return Err(Failure::Usage(
                        "reyes submit render: give the frames with --frames RANGE, or split \
                         one frame into tiles with reyes submit --tiles CxR"
                            .into(),
                    ))
                }
                Some(FrameSpec::List(list)) => list.clone(),
                Some(FrameSpec::All) => {
                    let options = args.asset.load_options().map_err(Failure::Usage)?;
                    resolve_all(&input, &options)?
                }
            };
            let wanted = Wanted {
                input,
                frames,
                outputs: &args.output,
                stats_json: args.image.stats_json.as_deref(),
                movie: &args.movie,
            };
            build(Wrapped::Render, &cmd, rest, cwd, wanted)
        }
        "turntable" => {
            let args = WrappedTurntable::try_parse_from(rest)
                .map_err(clap_error)?
                .args;
            let cmd = WrappedTurntable::command();
            let input = absolute(&args.file, cwd)?;
            let frames = match &args.frame_range {
                None | Some(FrameSpec::All) => (1..=args.frames as i32).collect(),
                Some(FrameSpec::List(list)) => list.clone(),
            };
            if let Some(bad) = frames.iter().find(|&&f| f < 1 || f > args.frames as i32) {
                return Err(Failure::Usage(format!(
                    "--frame-range: frame {bad} is not in the turn's frames 1-{}",
                    args.frames
                )));
            }
            let mut outputs = args.output.clone();
            let mut rest = rest.to_vec();
            if outputs.is_empty() {
                // The turntable's own default, made explicit so it lands beside the submit.
                let stem = args
                    .file
                    .file_stem()
                    .map_or_else(|| "turntable".into(), |s| s.to_string_lossy().into_owned());
                let default = PathBuf::from(format!("{stem}.####.png"));
                rest.extend(["-o".to_string(), default.to_string_lossy().into_owned()]);
                outputs.push(default);
            }
            let wanted = Wanted {
                input,
                frames,
                outputs: &outputs,
                stats_json: args.image.stats_json.as_deref(),
                movie: &args.movie,
            };
            build(Wrapped::Turntable, &cmd, &rest, cwd, wanted)
        }
        other => Err(Failure::Usage(format!(
            "reyes submit: '{other}' cannot be submitted: wrap a render or a turntable command \
             (reyes submit [OPTIONS] render FILE --frames 1-240 -o out.####.exr)"
        ))),
    }
}

/// clap's message without its `error: ` prefix and usage lines.
pub(super) fn clap_message(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let first = text.lines().next().unwrap_or_default();
    first.strip_prefix("error: ").unwrap_or(first).to_string()
}

/// `path` made absolute against `cwd` (not resolved through links: the farm sees the same
/// shared folders under the same names).
pub(super) fn absolute(path: &Path, cwd: &Path) -> Result<PathBuf, Failure> {
    std::path::absolute(cwd.join(path))
        .map_err(|e| Failure::Usage(format!("{}: {e}", path.display())))
}

/// What the parsed wrapped command asks for, as `build` checks it.
struct Wanted<'a> {
    /// The scene or asset, absolute.
    input: PathBuf,
    /// Every frame, in order.
    frames: Vec<i32>,
    /// The outputs as given.
    outputs: &'a [PathBuf],
    /// `--stats-json`, as given.
    stats_json: Option<&'a Path>,
    /// `--video` and `--contact-sheet`.
    movie: &'a super::video::MovieArgs,
}

/// Checks what a farm cannot do and rewrites the command line (`tokens`, read as `cmd`
/// defines them).
fn build(
    wrapped: Wrapped,
    cmd: &clap::Command,
    tokens: &[String],
    cwd: &Path,
    wanted: Wanted,
) -> Result<Job, Failure> {
    let Wanted {
        input,
        frames,
        outputs,
        stats_json,
        movie,
    } = wanted;
    if movie.video.is_some() || movie.contact_sheet.is_some() {
        return Err(Failure::Usage(format!(
            "reyes submit {}: --video and --contact-sheet need every frame in one process; make \
             them after the array with the same command without submit",
            wrapped.name()
        )));
    }
    if outputs.is_empty() {
        return Err(Failure::Usage(
            "reyes submit render: give the outputs with -o OUT.####.exr (the tasks write where \
             the command says)"
                .into(),
        ));
    }
    let mut patterns = Vec::new();
    for out in outputs {
        let pattern = OutputPattern::new(&absolute(out, cwd)?).map_err(Failure::Usage)?;
        if !pattern.is_numbered() {
            return Err(Failure::Usage(format!(
                "{}: a farm's tasks write many frames: put the frame number in the name \
                 (out.####.exr or out.%04d.exr)",
                out.display()
            )));
        }
        patterns.push(pattern);
    }
    if let Some(stats) = stats_json {
        let numbered = OutputPattern::new(stats).is_ok_and(|p| p.is_numbered());
        if !numbered {
            return Err(Failure::Usage(format!(
                "--stats-json {}: every task would write this one file: number it \
                 (stats.####.json)",
                stats.display()
            )));
        }
    }
    if frames.is_empty() {
        return Err(Failure::Usage("reyes submit: no frames to render".into()));
    }
    let rewritten = rewrite(cmd, tokens, cwd, wrapped.frames_id())?;
    Ok(Job {
        wrapped,
        input,
        frames,
        outputs: patterns,
        args: rewritten.args,
        has_threads: rewritten.has_threads,
    })
}

/// The command line after the rewrite, and what it said.
pub(super) struct Rewritten {
    /// The arguments.
    pub(super) args: Vec<String>,
    /// Whether they choose the thread count.
    pub(super) has_threads: bool,
}

/// Rewrites the tokens of a command clap has accepted: absolute paths for the positional file
/// and [`PATH_FLAGS`], the flag `drop_id` left out, `--skip-existing` added.
pub(super) fn rewrite(
    cmd: &clap::Command,
    tokens: &[String],
    cwd: &Path,
    drop_id: &str,
) -> Result<Rewritten, Failure> {
    let mut cmd = cmd.clone();
    cmd.build();
    let path_value = |v: &str| -> Result<String, Failure> {
        Ok(absolute(Path::new(v), cwd)?.to_string_lossy().into_owned())
    };
    let mut out = Vec::new();
    let mut has_threads = false;
    let mut has_skip = false;
    let mut i = 0;
    while i < tokens.len() {
        let token = &tokens[i];
        i += 1;
        let (arg, inline, spelled) = if let Some(long) = token.strip_prefix("--") {
            if long.is_empty() {
                // `--`: the rest are positional (the scene).
                for t in &tokens[i..] {
                    out.push(path_value(t)?);
                }
                break;
            }
            let (name, inline) = match long.split_once('=') {
                Some((n, v)) => (n, Some(v.to_string())),
                None => (long, None),
            };
            let arg = cmd.get_arguments().find(|a| a.get_long() == Some(name));
            (arg, inline, format!("--{name}"))
        } else if token.len() > 1 && token.starts_with('-') && !looks_numeric(token) {
            // Short flags: clap's are single letters (-o FILE, -oFILE, -q).
            let letter = token.chars().nth(1).expect("two characters");
            let arg = cmd.get_arguments().find(|a| a.get_short() == Some(letter));
            let rest = &token[1 + letter.len_utf8()..];
            let inline = (!rest.is_empty()).then(|| rest.to_string());
            (arg, inline, format!("-{letter}"))
        } else {
            out.push(path_value(token)?);
            continue;
        };
        let Some(arg) = arg else {
            // clap accepted the line, so this does not happen; keep the token as it was.
            out.push(token.clone());
            continue;
        };
        let mut values: Vec<String> = inline.into_iter().collect();
        if values.is_empty() {
            let (min, max) = value_counts(arg);
            while values.len() < max && i < tokens.len() {
                let next = &tokens[i];
                if values.len() >= min && next.starts_with('-') && !looks_numeric(next) {
                    break;
                }
                values.push(next.clone());
                i += 1;
            }
        }
        let id = arg.get_id().as_str();
        has_threads |= id == "threads";
        has_skip |= id == "skip_existing";
        if id == drop_id {
            continue;
        }
        out.push(spelled);
        for v in values {
            out.push(if PATH_FLAGS.contains(&id) {
                path_value(&v)?
            } else {
                v
            });
        }
    }
    if !has_skip {
        out.push("--skip-existing".into());
    }
    Ok(Rewritten {
        args: out,
        has_threads,
    })
}

/// How many values a flag takes, at least and at most (0 for a switch).
fn value_counts(arg: &Arg) -> (usize, usize) {
    if !arg.get_action().takes_values() {
        return (0, 0);
    }
    arg.get_num_args()
        .map_or((1, 1), |r| (r.min_values(), r.max_values()))
}

/// `-0.25` and the like: a value, not a flag.
fn looks_numeric(token: &str) -> bool {
    token.parse::<f64>().is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(line: &[&str]) -> Result<Job, Failure> {
        let command: Vec<OsString> = line.iter().map(OsString::from).collect();
        read_job(&command, Path::new("/work/shots"), &|_, _| {
            Ok(vec![1, 2, 3])
        })
    }

    #[test]
    fn the_wrapped_line_gets_absolute_paths_and_loses_its_frames() {
        let j = job(&[
            "render",
            "scene.json",
            "--frames",
            "1-4",
            "-o",
            "out/f.####.exr",
            "--shutter",
            "-0.25",
            "0.25",
            "--stats-json=s.####.json",
            "-q",
        ])
        .unwrap();
        assert_eq!(j.frames, [1, 2, 3, 4]);
        assert_eq!(j.input, Path::new("/work/shots/scene.json"));
        assert_eq!(
            j.args,
            [
                "/work/shots/scene.json",
                "-o",
                "/work/shots/out/f.####.exr",
                "--shutter",
                "-0.25",
                "0.25",
                "--stats-json",
                "/work/shots/s.####.json",
                "-q",
                "--skip-existing"
            ]
        );
        assert!(!j.has_threads);
        let t = job(&[
            "turntable",
            "--frames",
            "6",
            "/abs/duck.glb",
            "--threads",
            "2",
        ])
        .unwrap();
        assert_eq!(t.frames, [1, 2, 3, 4, 5, 6]);
        assert_eq!(
            t.args,
            [
                "--frames",
                "6",
                "/abs/duck.glb",
                "--threads",
                "2",
                "-o",
                "/work/shots/duck.####.png",
                "--skip-existing"
            ]
        );
        assert!(t.has_threads);
        let r = job(&[
            "turntable",
            "a.glb",
            "--frames",
            "8",
            "--frame-range",
            "2-4",
        ])
        .unwrap();
        assert_eq!(r.frames, [2, 3, 4]);
        assert!(!r.args.iter().any(|a| a == "--frame-range" || a == "2-4"));
        assert_eq!(
            job(&["render", "a.usda", "--frames", "all", "-o", "a.#.png"])
                .unwrap()
                .frames,
            [1, 2, 3]
        );
    }

    #[test]
    fn what_a_farm_cannot_run_is_refused() {
        let refused = |line: &[&str], says: &str| match job(line) {
            Err(Failure::Usage(m)) => assert!(m.contains(says), "{line:?}: {m}"),
            Err(Failure::Failed(m)) => panic!("{line:?}: not a usage error: {m}"),
            Ok(_) => panic!("{line:?} accepted"),
        };
        refused(&["info", "a.glb"], "wrap a render or a turntable");
        refused(&["render", "a.glb", "-o", "a.####.png"], "--frames");
        refused(
            &["render", "a.glb", "--frames", "1-3", "-o", "a.png"],
            "frame number",
        );
        refused(&["render", "a.glb", "--frames", "1-3"], "-o OUT");
        refused(
            &["turntable", "a.glb", "-o", "t.####.png", "--video", "t.mp4"],
            "--video",
        );
        refused(
            &["turntable", "a.glb", "--frame-range", "49"],
            "not in the turn",
        );
        refused(
            &["turntable", "a.glb", "--bogus"],
            "the wrapped turntable command",
        );
        refused(
            &[
                "render",
                "a.glb",
                "--frames",
                "1-3",
                "-o",
                "a.#.png",
                "--stats-json",
                "s.json",
            ],
            "number it",
        );
    }
}
