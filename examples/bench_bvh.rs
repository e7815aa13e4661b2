//! The shadow rays' Embree scene (`reyes::raytrace::Occluders`, as a render builds it): build
//! time and shadow rays per second on one thread, through opaque surfaces and through the same
//! surfaces at half opacity (every hit then goes through the occlusion filter). Run by
//! `tools/bench_bvh.sh`.
//!
//! `bench_bvh SCENE... [--case CASE]... [--grid N] [--rays N]`: each SCENE (any file
//! `reyes render` reads) or reference CASE (as `reyes render --case` reads it: its scene with its
//! subdivision and camera) is tessellated for shadows as a render at 1920×1080 does; `--grid N`
//! adds a bumpy height field of 2·N² triangles (written as an OBJ and read like any other);
//! `--rays N` sets the rays per scene and variant (default 2 M; fewer under `valgrind`). Rays
//! start on random shadow triangles (nudged off them) and end at a point light above the scene;
//! both variants trace the same rays. The tessellation and Embree's build run on one thread; MiB
//! is what the scene holds (`Occluders::bytes`: Embree's hierarchy, the triangle meshes it reads
//! and the see-through triangles' opacity data).

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use glam::Vec3;
use reyes::grid::Grid;
use reyes::raytrace::{shadow_triangles, Occluders, Surfaces, Varies};
use reyes::scene::Scene as RenderScene;
use reyes::shading::Visibility;

/// Shadow rays traced per scene and variant unless `--rays` says.
const RAYS: usize = 2_000_000;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // (name, path, whether it is a reference case)
    let mut files: Vec<(String, std::path::PathBuf, bool)> = Vec::new();
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let mut it = args.iter();
    let mut ray_count = RAYS;
    while let Some(a) = it.next() {
        if a == "--rays" {
            ray_count = it
                .next()
                .and_then(|n| n.parse().ok())
                .filter(|&n: &usize| n > 0)
                .ok_or("--rays needs a whole number above 0")?;
        } else if a == "--grid" {
            let n: usize = it
                .next()
                .and_then(|n| n.parse().ok())
                .ok_or("--grid needs a whole number")?;
            let path = dir.path().join(format!("height-field-{n}.obj"));
            write_height_field(&path, n).map_err(|e| format!("{}: {e}", path.display()))?;
            files.push((format!("height field {n}×{n}"), path, false));
        } else if a == "--case" {
            let case = it.next().ok_or("--case needs a case file")?;
            files.push((name_of(case), case.into(), true));
        } else {
            files.push((name_of(a), a.into(), false));
        }
    }
    if files.is_empty() {
        return Err("usage: bench_bvh SCENE... [--case CASE]... [--grid N] [--rays N]".into());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| e.to_string())?;
    println!(
        "| scene | surfaces | triangles | build ms | MiB | shadow rays M/s (1 thread) | blocked | mean transmission |"
    );
    println!("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |");
    for (name, path, is_case) in &files {
        let mut desc = if *is_case {
            let case = reyes_importers::case::read_case(path).map_err(|e| e.to_string())?;
            reyes_importers::case::case_scene(&case)
                .map_err(|e| e.to_string())?
                .0
        } else {
            reyes_importers::load_scene(path).map_err(|e| e.to_string())?
        };
        desc.options.resolution = [1920, 1080];
        let scene = RenderScene::build(&desc).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut rays = Vec::new();
        for (label, opacity) in [("opaque", 1.0), ("half opacity", 0.5)] {
            let no_displacement = |_: &mut Grid| {};
            let objects = scene.objects.len();
            let surfaces = Surfaces {
                primitives: &scene.primitives,
                transmission: vec![Vec3::splat(1.0 - opacity); objects],
                shaders: scene.objects.iter().map(|o| o.surface.clone()).collect(),
                camera: &scene.camera,
                displace: &no_displacement,
            };
            if rays.is_empty() {
                let mesh = shadow_triangles(&surfaces, &vec![Varies::default(); objects], 1);
                rays = shadow_rays(&mesh.triangles().collect::<Vec<_>>(), ray_count);
            }
            let t = Instant::now();
            let occluders = Occluders::build(&surfaces, 1).map_err(|e| e.to_string())?;
            let build = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let (blocked, through) = pool.install(|| {
                rays.iter().fold((0usize, 0.0f64), |(b, s), (o, d, t_max)| {
                    let through = occluders.transmission(*o, *d, *t_max).x;
                    (b + usize::from(through == 0.0), s + through as f64)
                })
            });
            let trace = t.elapsed().as_secs_f64();
            println!(
                "| {name} | {label} | {} | {:.1} | {:.1} | {:.2} | {:.1} % | {:.3} |",
                occluders.triangles(),
                build * 1e3,
                occluders.bytes() as f64 / (1 << 20) as f64,
                rays.len() as f64 / trace / 1e6,
                100.0 * blocked as f64 / rays.len() as f64,
                through / rays.len() as f64
            );
        }
    }
    Ok(())
}

fn name_of(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map_or(path.into(), |f| f.to_string_lossy().into_owned())
}

/// Writes a bumpy n × n height field of 2n² triangles over [-1, 1]², its bumps about a tenth
/// of its size, as an OBJ.
fn write_height_field(path: &Path, n: usize) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (
                2.0 * i as f32 / n as f32 - 1.0,
                2.0 * j as f32 / n as f32 - 1.0,
            );
            writeln!(out, "v {x} {} {z}", 0.1 * (7.0 * x).sin() * (5.0 * z).cos())?;
        }
    }
    let k = |i: usize, j: usize| j * (n + 1) + i + 1;
    for j in 0..n {
        for i in 0..n {
            writeln!(out, "f {} {} {}", k(i, j), k(i + 1, j), k(i, j + 1))?;
            writeln!(out, "f {} {} {}", k(i + 1, j), k(i + 1, j + 1), k(i, j + 1))?;
        }
    }
    out.flush()
}

/// `count` shadow rays (origin, unit direction, length) from random points of random
/// triangles to a light above the scene's bound, from a fixed seed.
fn shadow_rays(tris: &[[Vec3; 3]], count: usize) -> Vec<(Vec3, Vec3, f32)> {
    let (lo, hi) = tris.iter().flatten().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let size = (hi - lo).length();
    // Camera space is y down: the light is low above (−y), to the side and towards the eye,
    // so that bumps and walls shadow some of the rays.
    let light = (lo + hi) * 0.5 + Vec3::new(0.8, -0.3, -0.5) * size;
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut random = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..count)
        .map(|_| {
            let [a, b, c] = tris[((random() * tris.len() as f32) as usize).min(tris.len() - 1)];
            let (mut u, mut v) = (random(), random());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            let p = a + (b - a) * u + (c - a) * v;
            let n = (b - a).cross(c - a).normalize_or_zero();
            let to_light = light - p;
            let side = if n.dot(to_light) < 0.0 { -n } else { n };
            let o = p + side * (1e-4 * size);
            let d = light - o;
            let len = d.length();
            (o, d / len, len)
        })
        .collect()
}
