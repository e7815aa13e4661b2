//! Helpers shared by the integration tests: scene descriptions built in Rust, renders, and
//! image checks. Each test file uses only some of them.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use reyes::film::Image;
use reyes::hiding::Aovs;
use reyes::stats::Stats;
use reyes_scene::{
    static_samples, Camera, FilterKind, Material, MaterialModel, Object, Options, PixelFilter,
    Primitive, Projection, SceneDescription,
};

/// The workspace root (where `scenes/` lives).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The shared folder (`../shared` beside the checkout, holding `assets/` and `cases/`), or
/// `None` when it is not there: a clone without the shared assets still runs every test that
/// does not need them, and those that do skip (see [`shared`]) instead of panicking.
///
/// `REYES_SHARED_DIR` overrides where it is looked for, so the skips can be seen on a machine
/// that has the folder: `REYES_SHARED_DIR=/nonexistent cargo nextest run`. (Scene and case
/// files that name `../shared` themselves still resolve it from their own folder; the tests
/// that read them skip whenever this returns `None`.)
pub fn shared_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("REYES_SHARED_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("../shared"));
    dir.is_dir().then_some(dir)
}

/// `../shared/SUB` (`sub` is e.g. `"assets"` or `"cases"`), or `None` after one line on stderr
/// saying what is missing, so a test that needs it returns early and passes:
/// `let Some(assets) = common::shared("assets") else { return };`.
pub fn shared(sub: &str) -> Option<PathBuf> {
    let path = shared_dir().map(|d| d.join(sub)).filter(|p| p.exists());
    if path.is_none() {
        eprintln!("skipped: ../shared/{sub} not found (a clone without the shared assets)");
    }
    path
}

/// Runs the `reyes` binary with `args` in the workspace root, as a user runs it.
pub fn reyes(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_reyes"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run the reyes binary")
}

/// A file under `scenes/`.
pub fn scene_path(name: &str) -> PathBuf {
    root().join("scenes").join(name)
}

/// A camera at `eye` looking at `target` with +Y up.
pub fn look_at(projection: Projection, eye: Vec3, target: Vec3, near: f32, far: f32) -> Camera {
    Camera {
        projection,
        near,
        far,
        camera_to_world: static_samples(
            glam::camera::rh::view::look_at_mat4(eye, target, Vec3::Y).inverse(),
        ),
        fstop: None,
        focus_distance: None,
        focal_length_mm: None,
        shutter: [0.0, 0.0],
    }
}

/// An orthographic camera of half-height `ymag` 10 m above the origin looking straight down,
/// image right = +X and up = −Z: the view shadow tests measure the ground in.
pub fn top_down(ymag: f32) -> Camera {
    Camera {
        projection: Projection::Orthographic { ymag },
        near: 0.1,
        far: 100.0,
        camera_to_world: static_samples(
            glam::camera::rh::view::look_at_mat4(10.0 * Vec3::Y, Vec3::ZERO, Vec3::NEG_Z).inverse(),
        ),
        fstop: None,
        focus_distance: None,
        focal_length_mm: None,
        shutter: [0.0, 0.0],
    }
}

/// A camera at the origin looking down −Z with +Y up.
pub fn camera_at_origin(projection: Projection, near: f32, far: f32) -> Camera {
    Camera {
        projection,
        near,
        far,
        camera_to_world: static_samples(Mat4::IDENTITY),
        fstop: None,
        focus_distance: None,
        focal_length_mm: None,
        shutter: [0.0, 0.0],
    }
}

/// A constant (unlit) material.
pub fn constant(name: &str, color: Vec3) -> Material {
    Material::new(name, MaterialModel::Constant { color })
}

/// An object with material index `material` and transform `object_to_world`.
pub fn object(name: &str, material: usize, object_to_world: Mat4, primitive: Primitive) -> Object {
    Object {
        name: name.to_string(),
        material: Some(material),
        object_to_world: static_samples(object_to_world),
        deformation: Vec::new(),
        primitive,
    }
}

/// Options for a test render: `width`×`height`, `samples`×`samples` pixel samples, a box
/// filter of width 1, black background.
pub fn options(width: u32, height: u32, samples: u32, shading_rate: f32) -> Options {
    Options {
        resolution: [width, height],
        pixel_samples: [samples, samples],
        shading_rate,
        pixel_filter: PixelFilter {
            kind: FilterKind::Box,
            width: [1.0, 1.0],
        },
        background: [0.0; 3],
        ..Options::default()
    }
}

/// A scene of one constant-white material (index 0) and the given objects.
pub fn white_scene(options: Options, camera: Camera, objects: Vec<Object>) -> SceneDescription {
    SceneDescription {
        options,
        camera,
        lights: Vec::new(),
        materials: vec![constant("white", Vec3::ONE)],
        objects,
    }
}

/// Renders `desc` with no AOVs on `threads` threads.
pub fn render(desc: &SceneDescription, threads: usize) -> (Image, Stats) {
    reyes::render::render(desc, Aovs { normal: false }, Some(threads), &|_, _| {})
        .unwrap_or_else(|e| panic!("render failed: {e}"))
}

/// Sum of the alpha channel.
pub fn alpha_sum(frame: &Image) -> f64 {
    frame.rgba.iter().map(|p| p[3] as f64).sum()
}

/// Alpha of pixel (`x`, `y`).
pub fn alpha(image: &Image, x: usize, y: usize) -> f32 {
    image.rgba[y * image.width + x][3]
}

/// The first and last columns of row `y` whose alpha exceeds `threshold`: a streak's ends.
pub fn extent(image: &Image, y: usize, threshold: f32) -> Option<(usize, usize)> {
    let covered: Vec<usize> = (0..image.width)
        .filter(|&x| alpha(image, x, y) > threshold)
        .collect();
    Some((*covered.first()?, *covered.last()?))
}

/// Loads a scene file, panicking with the importer's message on failure.
pub fn load(path: &Path) -> SceneDescription {
    reyes_importers::load_scene(path).unwrap_or_else(|e| panic!("{e}"))
}

/// An axis-aligned rectangle from (`x0`, `y0`) to (`x1`, `y1`) at z = 0, facing +Z, as one
/// polygon with st running (0, 0) top-left to (1, 1) bottom-right (glTF's convention).
pub fn rect(x0: f32, y0: f32, x1: f32, y1: f32) -> Primitive {
    Primitive::PolygonMesh {
        points: vec![
            Vec3::new(x0, y0, 0.0),
            Vec3::new(x1, y0, 0.0),
            Vec3::new(x1, y1, 0.0),
            Vec3::new(x0, y1, 0.0),
        ],
        face_vertex_counts: vec![4],
        face_vertex_indices: vec![0, 1, 2, 3],
        normals: None,
        st: Some(vec![[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]]),
        st_indices: None,
        st1: None,
        colors: None,
    }
}

/// A UV sphere of `radius` about the origin with smooth normals: `rings` × `segments` faces.
pub fn uv_sphere(radius: f32, rings: u32, segments: u32) -> Primitive {
    let mut points = Vec::new();
    for j in 0..=rings {
        let theta = std::f32::consts::PI * j as f32 / rings as f32;
        for i in 0..segments {
            let phi = 2.0 * std::f32::consts::PI * i as f32 / segments as f32;
            points.push(
                Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                ) * radius,
            );
        }
    }
    let mut counts = Vec::new();
    let mut indices = Vec::new();
    for j in 0..rings {
        for i in 0..segments {
            let a = j * segments + i;
            let b = j * segments + (i + 1) % segments;
            counts.push(4);
            indices.extend([a, a + segments, b + segments, b]);
        }
    }
    let normals = points.iter().map(|p| p.normalize()).collect();
    Primitive::PolygonMesh {
        points,
        face_vertex_counts: counts,
        face_vertex_indices: indices,
        normals: Some(normals),
        st: None,
        st_indices: None,
        st1: None,
        colors: None,
    }
}
