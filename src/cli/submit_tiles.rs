//! `reyes submit --tiles CxR render FILE ...`: one large frame rendered on the farm as a job
//! array of crop-window tasks (`--crop`, each a tile of the frame, bit for bit its pixels)
//! and a merge job that runs once they have all succeeded (`--dependency=afterok`), writing the
//! frame with `reyes merge`. Each task keeps `--skip-existing`, so resubmitting renders only
//! the missing tiles.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use clap::{CommandFactory, Parser};
use reyes_importers::sequence::{FrameTime, Sequence};

use super::frames::OutputPattern;
use super::submit_plan::{absolute, clap_message, rewrite, Job, Wrapped, WrappedRender};
use super::submit_script::{resource_lines, shell_quote, SbatchOptions};
use super::Failure;

/// Parses `--tiles CxR`: columns and rows, each 1 to 64.
pub fn parse_tiles(s: &str) -> Result<[u32; 2], String> {
    let (c, r) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}': give COLUMNSxROWS, as 2x2"))?;
    let n = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|n| (1..=64).contains(n))
            .ok_or_else(|| format!("'{s}': columns and rows are 1 to 64"))
    };
    Ok([n(c)?, n(r)?])
}

/// A frame cut into tiles: the rewritten command (no outputs), its windows and files.
pub struct TiledJob {
    /// The job as the shared `#SBATCH` options read it (its "frames" are the tasks).
    pub job: Job,
    /// Each task's crop window, `[x0, y0, x1, y1]`.
    pub windows: Vec<[u32; 4]>,
    /// Each task's tile file (EXR, beside the first output).
    pub tiles: Vec<PathBuf>,
    /// The frame's outputs, absolute.
    pub outputs: Vec<PathBuf>,
}

/// The windows of a `width` × `height` frame cut into `columns` × `rows` tiles, row by row;
/// neighbours meet exactly.
pub fn windows([width, height]: [u32; 2], [columns, rows]: [u32; 2]) -> Vec<[u32; 4]> {
    let cut = |n: u32, k: u32, of: u32| (u64::from(n) * u64::from(k) / u64::from(of)) as u32;
    let mut out = Vec::new();
    for r in 0..rows {
        for c in 0..columns {
            out.push([
                cut(width, c, columns),
                cut(height, r, rows),
                cut(width, c + 1, columns),
                cut(height, r + 1, rows),
            ]);
        }
    }
    out
}

/// Reads the wrapped `render` command for tiling: one frame (no `--frames`, no `--crop`, no
/// `--case`), outputs given; the frame's size from `--res` or the file.
pub fn read_tiled(command: &[OsString], cwd: &Path, tiles: [u32; 2]) -> Result<TiledJob, Failure> {
    let words = command
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect::<Vec<_>>();
    let Some((name, rest)) = words.split_first().filter(|(n, _)| n.as_str() == "render") else {
        return Err(Failure::Usage(
            "reyes submit --tiles: wrap one render command (render FILE -o FRAME.exr)".into(),
        ));
    };
    let args = WrappedRender::try_parse_from(rest)
        .map_err(|e| Failure::Usage(format!("the wrapped {name} command: {}", clap_message(&e))))?
        .args;
    if args.case.is_some() || args.frames.is_some() || args.image.crop.is_some() {
        return Err(Failure::Usage(
            "reyes submit --tiles: the wrapped render is one frame of a scene: no --case, \
             --frames or --crop"
                .into(),
        ));
    }
    if args.output.is_empty() {
        return Err(Failure::Usage(
            "reyes submit --tiles: give the frame's outputs with -o FRAME.exr".into(),
        ));
    }
    let input = absolute(args.input(), cwd)?;
    let resolution = match args.image.res {
        Some(r) => r,
        None => {
            let options = args.asset.load_options().map_err(Failure::Usage)?;
            let (sequence, _) = Sequence::open(&input, &options).map_err(|e| e.to_string())?;
            let (scene, _) = sequence
                .scene_at(&FrameTime::of(&options))
                .map_err(|e| e.to_string())?;
            scene.options.resolution
        }
    };
    let [columns, rows] = tiles;
    if columns > resolution[0] || rows > resolution[1] {
        return Err(Failure::Usage(format!(
            "--tiles {columns}x{rows}: more tiles than the {}×{} frame has pixels",
            resolution[0], resolution[1]
        )));
    }
    let outputs = args
        .output
        .iter()
        .map(|o| absolute(o, cwd))
        .collect::<Result<Vec<_>, _>>()?;
    let first = &outputs[0];
    let stem = first
        .file_stem()
        .map_or_else(|| "frame".into(), |s| s.to_string_lossy().into_owned());
    let tile_pattern = first.with_file_name(format!("{stem}.tile-####.exr"));
    let windows = windows(resolution, tiles);
    let pattern = OutputPattern::new(&tile_pattern).map_err(Failure::Usage)?;
    let tasks: Vec<i32> = (1..=windows.len() as i32).collect();
    let tiles = tasks.iter().map(|&k| pattern.path_for(k)).collect();
    let rewritten = rewrite(&WrappedRender::command(), rest, cwd, "output")?;
    Ok(TiledJob {
        job: Job {
            wrapped: Wrapped::Render,
            input,
            frames: tasks,
            outputs: vec![pattern],
            args: rewritten.args,
            has_threads: rewritten.has_threads,
        },
        windows,
        tiles,
        outputs,
    })
}

/// The `#SBATCH` lines both scripts share, for a job named `name` logging as `log`.
fn sbatch_lines(options: &SbatchOptions, name: &str, log: &str) -> String {
    format!(
        "#SBATCH --job-name={name}\n#SBATCH --output={}\n#SBATCH --chdir={}\n{}",
        options.log_dir.join(log).display(),
        options.workdir.display(),
        resource_lines(options)
    )
}

/// The array script: task k renders tile k (`--crop` its window) to its tile file.
pub fn tiles_script(tiled: &TiledJob, binary: &Path, options: &SbatchOptions) -> String {
    let mut s = format!(
        "#!/bin/bash\n# Written by `reyes submit --tiles`: {} tiles of one frame of\n#   {}\n\
         # each task renders its tile with --skip-existing; the merge job writes the frame.\n",
        tiled.windows.len(),
        tiled.job.input.display()
    );
    s += &sbatch_lines(
        options,
        &options.job_name,
        &format!("{}.%A_%a.log", options.job_name),
    );
    s += &format!(
        "#SBATCH --array=1-{}\n\nset -u\n\ncrops=(\n",
        tiled.windows.len()
    );
    for (k, w) in tiled.windows.iter().enumerate() {
        s += &format!("    [{}]=\"{} {} {} {}\"\n", k + 1, w[0], w[1], w[2], w[3]);
    }
    s += ")\ntiles=(\n";
    for (k, t) in tiled.tiles.iter().enumerate() {
        s += &format!("    [{}]={}\n", k + 1, shell_quote(&t.to_string_lossy()));
    }
    s += ")\n\ntask=${SLURM_ARRAY_TASK_ID:?run this script with sbatch: it is a job array}\n";
    let mut words = vec![shell_quote(&binary.to_string_lossy()), "render".into()];
    words.extend(tiled.job.args.iter().map(|a| shell_quote(a)));
    words.extend(["-o".into(), "\"${tiles[$task]}\"".into()]);
    words.extend(["--crop".into(), "${crops[$task]}".into()]);
    if !tiled.job.has_threads {
        words.extend(["--threads".into(), "\"${SLURM_CPUS_ON_NODE:-1}\"".into()]);
    }
    s += &format!("exec {}\n", words.join(" "));
    s
}

/// The merge script, run once every tile task has succeeded.
pub fn merge_script(tiled: &TiledJob, binary: &Path, options: &SbatchOptions) -> String {
    let name = format!("{}-merge", options.job_name);
    let mut s = String::from(
        "#!/bin/bash\n# Written by `reyes submit --tiles`: the tiles into the frame.\n",
    );
    s += &sbatch_lines(options, &name, &format!("{name}.%j.log"));
    let mut words = vec![shell_quote(&binary.to_string_lossy()), "merge".into()];
    words.extend(
        tiled
            .tiles
            .iter()
            .map(|t| shell_quote(&t.to_string_lossy())),
    );
    for out in &tiled.outputs {
        words.extend(["-o".into(), shell_quote(&out.to_string_lossy())]);
    }
    s += &format!("\nexec {}\n", words.join(" "));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_the_frame_once_and_meet_exactly() {
        assert_eq!(parse_tiles("2x3"), Ok([2, 3]));
        for bad in ["2", "0x2", "2x65", "axb"] {
            assert!(parse_tiles(bad).is_err(), "{bad}");
        }
        let w = windows([65, 48], [2, 3]);
        assert_eq!(w.len(), 6);
        assert_eq!(w[0], [0, 0, 32, 16]);
        assert_eq!(w[1], [32, 0, 65, 16]);
        assert_eq!(w[5], [32, 32, 65, 48]);
        let area: u32 = w.iter().map(|[x0, y0, x1, y1]| (x1 - x0) * (y1 - y0)).sum();
        assert_eq!(area, 65 * 48);
    }
}
