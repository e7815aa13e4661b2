//! Import benchmark: loads each file given on the command line several times and prints the
//! best and median load time, what was read (objects, faces, points) and the process's peak
//! resident memory. Run through `tools/bench_import.sh`.
//!
//! Usage: `import_bench [--runs N] FILE...`

use std::time::{Duration, Instant};

use reyes_importers::load_scene;
use reyes_importers::scene::Primitive;

fn main() -> Result<(), String> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut runs = 5usize;
    if args.first().map(String::as_str) == Some("--runs") {
        runs = args
            .get(1)
            .and_then(|n| n.parse().ok())
            .filter(|n| *n > 0)
            .ok_or("--runs needs a positive count")?;
        args.drain(..2);
    }
    if args.is_empty() {
        return Err("usage: import_bench [--runs N] FILE...".into());
    }
    println!(
        "{:<40} {:>9} {:>9} {:>8} {:>9} {:>9}",
        "file", "best ms", "median ms", "objects", "faces", "points"
    );
    for file in &args {
        let mut times: Vec<Duration> = Vec::with_capacity(runs);
        let mut counts = (0, 0, 0);
        for _ in 0..runs {
            let start = Instant::now();
            let scene = load_scene(std::path::Path::new(file)).map_err(|e| e.to_string())?;
            times.push(start.elapsed());
            counts = scene.objects.iter().fold((0, 0, 0), |(o, f, p), object| {
                let (faces, points) = match &object.primitive {
                    Primitive::PolygonMesh {
                        points,
                        face_vertex_counts,
                        ..
                    } => (face_vertex_counts.len(), points.len()),
                    Primitive::BicubicPatches { points, .. } => (points.len() / 16, points.len()),
                    Primitive::BilinearPatches { points } => (points.len() / 4, points.len()),
                    Primitive::BicubicPatchMesh { points, .. } => (0, points.len()),
                    Primitive::SubdivisionMesh(m) => (m.face_vertex_counts.len(), m.points.len()),
                };
                (o + 1, f + faces, p + points)
            });
        }
        times.sort();
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        let name = std::path::Path::new(file)
            .file_name()
            .map_or(file.clone(), |n| n.to_string_lossy().into_owned());
        println!(
            "{:<40} {:>9.2} {:>9.2} {:>8} {:>9} {:>9}",
            name,
            ms(times[0]),
            ms(times[times.len() / 2]),
            counts.0,
            counts.1,
            counts.2
        );
    }
    if let Some(peak) = peak_rss_kib() {
        println!("peak resident memory: {:.1} MiB", peak as f64 / 1024.0);
    }
    Ok(())
}

/// The process's peak resident set (`VmHWM` of /proc/self/status), in KiB, where Linux gives it.
fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
