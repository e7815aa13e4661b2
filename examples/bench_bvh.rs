//! Our shadow BVH against Embree 3's on the same triangles: build time and shadow (occlusion)
//! rays per second on one thread. Run by `tools/bench_bvh.sh` (needs `libembree-dev` and
//! `--features embree`).
//!
//! `bench_bvh SCENE... [--grid N]`: each SCENE (any file `reyes render` reads) is tessellated
//! for shadows as a render at 1920×1080 does (`reyes::raytrace::shadow_triangles`);
//! `--grid N` adds a bumpy height field of 2·N² triangles. Rays start on random triangles
//! (nudged off them) and end at a point light above the scene; both BVHs trace the same rays
//! and must agree on how many are blocked. Embree's build uses all cores (its own threads),
//! ours one.

use std::path::Path;
use std::time::Instant;

use cgmath::{Vector3, Vector4};
use embree::{Device, Geometry, IntersectContext, Scene, TriangleMesh};
use glam::Vec3;
use reyes::grid::Grid;
use reyes::raytrace::{shadow_triangles, Bvh, Ray, Surfaces, Varies};
use reyes::scene::Scene as RenderScene;

/// Shadow rays traced per scene and BVH.
const RAYS: usize = 2_000_000;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut scenes: Vec<(String, Vec<[Vec3; 3]>)> = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--grid" {
            let n: usize = it
                .next()
                .and_then(|n| n.parse().ok())
                .ok_or("--grid needs a whole number")?;
            scenes.push((format!("height field {n}×{n}"), height_field(n)));
        } else {
            scenes.push((name_of(a), scene_triangles(Path::new(a))?));
        }
    }
    if scenes.is_empty() {
        return Err("usage: bench_bvh SCENE... [--grid N]".into());
    }
    println!("| scene | BVH | triangles | build ms | shadow rays M/s (1 thread) | blocked |");
    println!("| --- | --- | ---: | ---: | ---: | ---: |");
    for (name, tris) in &scenes {
        let rays = shadow_rays(tris);
        let t = Instant::now();
        let bvh = Bvh::build(tris.clone(), vec![0; tris.len()]);
        let ours_build = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut blocked_ours = 0usize;
        for (o, d, t_max) in &rays {
            let mut hit = false;
            bvh.for_each_hit(&Ray::new(*o, *d), 0.0, *t_max, |_, _| {
                hit = true;
                false
            });
            blocked_ours += usize::from(hit);
        }
        let ours_trace = t.elapsed().as_secs_f64();
        row(
            name,
            "reyes",
            tris.len(),
            ours_build,
            ours_trace,
            blocked_ours,
        );

        let device = Device::new();
        let t = Instant::now();
        let mut mesh = TriangleMesh::unanimated(&device, tris.len(), 3 * tris.len());
        {
            let mut verts = mesh.vertex_buffer.map();
            for (i, p) in tris.iter().flatten().enumerate() {
                verts[i] = Vector4::new(p.x, p.y, p.z, 0.0);
            }
            let mut index = mesh.index_buffer.map();
            for i in 0..tris.len() {
                let k = 3 * i as u32;
                index[i] = Vector3::new(k, k + 1, k + 2);
            }
        }
        let mut geometry = Geometry::Triangle(mesh);
        geometry.commit();
        let mut scene = Scene::new(&device);
        scene.attach_geometry(geometry);
        let committed = scene.commit();
        let embree_build = t.elapsed().as_secs_f64();
        let mut ctx = IntersectContext::incoherent();
        let t = Instant::now();
        let mut blocked_embree = 0usize;
        for (o, d, t_max) in &rays {
            let mut ray = embree::Ray::segment(
                Vector3::new(o.x, o.y, o.z),
                Vector3::new(d.x, d.y, d.z),
                0.0,
                *t_max,
            );
            committed.occluded(&mut ctx, &mut ray);
            // Embree marks a blocked ray by setting its far end to −∞.
            blocked_embree += usize::from(ray.tfar < 0.0);
        }
        let embree_trace = t.elapsed().as_secs_f64();
        row(
            name,
            "Embree 3",
            tris.len(),
            embree_build,
            embree_trace,
            blocked_embree,
        );
        // Edge-on hits may differ; anything more is a bug in one of them.
        let diff = blocked_ours.abs_diff(blocked_embree);
        if diff * 1000 > rays.len() {
            return Err(format!(
                "{name}: the BVHs disagree on {diff} of {} rays",
                rays.len()
            ));
        }
    }
    Ok(())
}

fn row(name: &str, which: &str, tris: usize, build_s: f64, trace_s: f64, blocked: usize) {
    println!(
        "| {name} | {which} | {tris} | {:.1} | {:.2} | {:.1} % |",
        build_s * 1e3,
        RAYS as f64 / trace_s / 1e6,
        100.0 * blocked as f64 / RAYS as f64
    );
}

fn name_of(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map_or(path.into(), |f| f.to_string_lossy().into_owned())
}

/// The shadow triangles a 1920×1080 render of `path` traces against (no displacement).
fn scene_triangles(path: &Path) -> Result<Vec<[Vec3; 3]>, String> {
    let mut desc = reyes_importers::load_scene(path).map_err(|e| e.to_string())?;
    desc.options.resolution = [1920, 1080];
    let scene = RenderScene::build(&desc).map_err(|e| format!("{}: {e}", path.display()))?;
    let no_displacement = |_: &mut Grid| {};
    let objects = scene.objects.len();
    let surfaces = Surfaces {
        primitives: &scene.primitives,
        transmission: vec![Vec3::ZERO; objects],
        shaders: scene.objects.iter().map(|o| o.surface.clone()).collect(),
        camera: &scene.camera,
        displace: &no_displacement,
    };
    Ok(shadow_triangles(&surfaces, &vec![Varies::default(); objects]).triangles)
}

/// A bumpy n × n height field (2n² triangles) over [-1, 1]², its bumps about a tenth of its size.
fn height_field(n: usize) -> Vec<[Vec3; 3]> {
    let at = |i: usize, j: usize| {
        let (x, z) = (
            2.0 * i as f32 / n as f32 - 1.0,
            2.0 * j as f32 / n as f32 - 1.0,
        );
        Vec3::new(x, 0.1 * (7.0 * x).sin() * (5.0 * z).cos(), z + 4.0)
    };
    let mut tris = Vec::with_capacity(2 * n * n);
    for j in 0..n {
        for i in 0..n {
            tris.push([at(i, j), at(i + 1, j), at(i, j + 1)]);
            tris.push([at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    tris
}

/// [`RAYS`] shadow rays (origin, unit direction, length) from random points of random
/// triangles to a light above the scene's bound, from a fixed seed.
fn shadow_rays(tris: &[[Vec3; 3]]) -> Vec<(Vec3, Vec3, f32)> {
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
    (0..RAYS)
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
