//! The `reyes` command line: render a scene, or describe what a file holds.
//!
//! This file holds the clap definition of the commands and the exit codes; what each command
//! does is under `src/cli/`.

#![warn(missing_docs)]

mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use cli::args::{AssetArgs, RenderArgs};

/// A Reyes (micropolygon) renderer.
#[derive(Parser)]
#[command(
    name = "reyes",
    version,
    about,
    long_about = None,
    after_help = "Render options (see `reyes render --help`):\n  \
        reyes render SCENE [-o OUT.exr|OUT.png]... [--res WxH] [--pixel-samples N|NxM]\n               \
        [--shading-rate R] [--filter NAME[:WIDTH]] [--bucket-size N] [--max-grid-size N]\n               \
        [--threads N] [--half] [--quiet]\n\n\
        Exit status: 0 on success; 1 when a read, render or write failed (a missing or malformed\n\
        input file, an output that cannot be written); 2 for a usage error (an unknown flag, or\n\
        a flag value refused before rendering, such as --res 0x10)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands; each variant's doc comment is its line in `reyes --help`.
#[derive(Subcommand)]
enum Command {
    /// Render a scene or asset file: native .json, .gltf/.glb, .obj, .usd/.usda/.usdc/.usdz, or a .bpt / Newell teaset patch file.
    Render(Box<RenderArgs>),
    /// Render a turntable of an asset: the camera circles it (or it turns) over a full turn,
    /// as a numbered sequence, optionally with a video and a contact sheet.
    Turntable(Box<cli::turntable::TurntableArgs>),
    /// Render a sequence on a Slurm cluster: wraps a render or turntable command line
    /// (`reyes submit [OPTIONS] render FILE --frames 1-240 -o out.####.exr`) and submits its
    /// frames as a job array with sbatch.
    Submit(Box<cli::submit::SubmitArgs>),
    /// Assemble the tiles of one frame (EXRs rendered with --crop) into the frame: every
    /// pixel must be covered by exactly one tile, with matching headers.
    Merge {
        /// The tiles (.exr).
        #[arg(required = true)]
        tiles: Vec<PathBuf>,
        /// The frame to write (.exr and/or .png; repeat for several).
        #[arg(short, long = "output", value_name = "FILE", required = true)]
        output: Vec<PathBuf>,
        /// How the frame's EXR is compressed (`zip`, `zips` or `none`, as `render` takes it);
        /// by default as the first tile was.
        #[arg(long, value_name = "NAME", value_parser = cli::args::parse_exr_compression)]
        exr_compression: Option<reyes_scene::ExrCompression>,
    },
    /// Convert a USD stage to a native scene (JSON plus a .bin buffer beside it) for inspection
    /// and editing.
    Convert {
        /// The USD file (.usd, .usda, .usdc, .usdz).
        file: PathBuf,
        /// The native scene to write (.json); its buffer is written beside it as STEM.bin.
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
        /// The USD time code to convert (default: the stage's startTimeCode).
        #[arg(long, value_name = "F", allow_negative_numbers = true,
              value_parser = cli::args::parse_finite_f64)]
        frame: Option<f64>,
        /// Which camera to use: its prim path or name, or an index in traversal order (default:
        /// the first).
        #[arg(long, value_name = "PATH|INDEX")]
        camera: Option<String>,
        /// Shutter open and close in time codes relative to the frame (default: the camera's).
        #[arg(long, num_args = 2, value_names = ["OPEN", "CLOSE"], allow_negative_numbers = true)]
        shutter: Option<Vec<f64>>,
    },
    /// Print what a scene file holds: camera, lights, materials, objects, options, primitives
    /// (as text, or with --json as one JSON object).
    Info {
        /// The scene file.
        file: PathBuf,
        #[command(flatten)]
        asset: AssetArgs,
        /// Write the summary as one JSON object (units in the field names) instead of text,
        /// for scripts.
        #[arg(long)]
        json: bool,
    },
}

/// Runs the command; an error is printed as `error: MESSAGE` and exits with status 1 when a
/// read, render or write failed and 2 for a usage error (as clap's own usage errors do), so
/// scripts can tell a mistyped command from a failed render.
fn main() -> ExitCode {
    if let Err(message) = cpu_supports_build() {
        eprintln!("error: {message}");
        return ExitCode::from(1);
    }
    run()
}

/// The command itself, kept out of `main` so that as little compiled code as possible (whose
/// instructions the build's target features allow) runs before the CPU check; this lowers
/// the risk of an illegal instruction before the check but cannot rule it out.
#[inline(never)]
fn run() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => cli::render::run_render(*args),
        Command::Turntable(args) => cli::turntable::run_turntable(*args),
        Command::Submit(args) => cli::submit::run_submit(*args),
        Command::Merge {
            tiles,
            output,
            exr_compression,
        } => cli::merge::run_merge(&tiles, &output, exr_compression),
        Command::Info { file, asset, json } => cli::info::run_info(&file, &asset, json),
        Command::Convert {
            file,
            output,
            frame,
            camera,
            shutter,
        } => cli::convert::run_convert(&file, &output, frame, camera, shutter)
            .map_err(cli::Failure::from),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("error: {}", failure.message());
            failure.exit_code()
        }
    }
}

/// Whether this CPU has what the binary was built for: on x86-64 that is x86-64-v3
/// (`.cargo/config.toml`), and an older CPU would otherwise stop at the first AVX2 instruction
/// with a bare "illegal instruction" (checked before any vector code runs).
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
fn cpu_supports_build() -> Result<(), String> {
    use std::arch::x86_64::{__cpuid, __cpuid_count, _xgetbv};
    let bit = |word: u32, b: u32| word >> b & 1 == 1;
    let leaves = __cpuid(0).eax;
    let extended_leaves = __cpuid(0x8000_0000).eax;
    let basic = __cpuid_count(1, 0).ecx;
    let structured = if leaves >= 7 {
        __cpuid_count(7, 0).ebx
    } else {
        0
    };
    let extended = if extended_leaves >= 0x8000_0001 {
        __cpuid(0x8000_0001).ecx
    } else {
        0
    };
    // x86-64-v3: FMA, MOVBE, AVX and F16C (leaf 1), BMI1, AVX2 and BMI2 (leaf 7), LZCNT
    // (0x80000001); and the system must save the AVX registers (OSXSAVE, then XCR0's SSE and
    // AVX state bits), or a CPU that has AVX still faults on it.
    let cpu = [12, 22, 28, 29].iter().all(|&b| bit(basic, b))
        && [3, 5, 8].iter().all(|&b| bit(structured, b))
        && bit(extended, 5);
    // SAFETY: XGETBV exists when OSXSAVE is set, which `&&` checks first; reading XCR0 has
    // no other requirement.
    let saved = bit(basic, 27) && unsafe { _xgetbv(0) } & 6 == 6;
    if cpu && saved {
        return Ok(());
    }
    Err(
        "this build of reyes needs an x86-64-v3 CPU (AVX2, FMA, BMI1/2, F16C, LZCNT, MOVBE, with \
         AVX enabled by the system: Intel Haswell, AMD Excavator or later) and this one lacks \
         them; build it for this machine with RUSTFLAGS=\"-C target-cpu=native\" cargo build \
         --release"
            .into(),
    )
}

/// Builds for other targets need no check.
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
fn cpu_supports_build() -> Result<(), String> {
    Ok(())
}
