//! Deep EXR output (`*.deep.exr`): flattened by OpenEXR's own `CompositeDeepScanLine`, the deep
//! file is the flat EXR (within 1e-3) under a box 1-pixel filter and under the default gaussian;
//! a pixel's samples are sorted, one per surface (a surface's samples merged), `Z` to `ZBack`
//! its depth range; a crop window's deep file keeps the frame's windows; the command line writes
//! one beside a flat EXR.

mod common;

use std::path::Path;

use common::{camera_at_origin, constant, object, options, rect, uv_sphere};
use glam::{Mat4, Vec3};
use reyes::film::Image;
use reyes::hiding::Aovs;
use reyes_deep_exr::{read, read_flattened, DeepImage};
use reyes_scene::{
    AlphaMode, FilterKind, Material, Output, PixelFilter, Projection, SceneDescription,
};

/// Most samples (or pixels) a test file may hold.
const MAX_SAMPLES: u64 = 10_000_000;

fn blended(name: &str, color: Vec3, opacity: f32) -> Material {
    Material {
        opacity: Vec3::splat(opacity),
        alpha_mode: AlphaMode::Blend,
        ..constant(name, color)
    }
}

fn at(x: f32, y: f32, z: f32) -> Mat4 {
    Mat4::from_translation(Vec3::new(x, y, -z))
}

/// A perspective view of an opaque sphere half behind a tilted half-transparent plane, a
/// second transparent plane over part of both, and an opaque wall behind the left half: edges
/// of every kind cross pixels, and surfaces slant in depth.
fn scene(filter: PixelFilter, outputs: Vec<Output>) -> SceneDescription {
    let mut o = options(64, 48, 4, 1.0);
    o.pixel_filter = filter;
    o.outputs = outputs;
    let tilted = at(-0.3, 0.0, 4.0) * Mat4::from_rotation_y(0.6);
    SceneDescription {
        options: o,
        camera: camera_at_origin(Projection::Perspective { yfov_deg: 40.0 }, 0.1, 100.0),
        lights: Vec::new(),
        materials: vec![
            constant("white", Vec3::new(0.9, 0.8, 0.7)),
            blended("red", Vec3::new(1.0, 0.1, 0.1), 0.4),
            blended("blue", Vec3::new(0.1, 0.2, 1.0), 0.7),
        ],
        objects: vec![
            object("sphere", 0, at(0.4, 0.1, 5.0), uv_sphere(0.8, 16, 32)),
            object("tilted", 1, tilted, rect(-1.0, -0.8, 1.0, 0.8)),
            object("over", 2, at(0.5, -0.6, 3.0), rect(-0.6, -0.5, 0.6, 0.5)),
            object("wall", 0, at(-1.5, 0.0, 8.0), rect(-1.5, -3.0, 1.5, 3.0)),
        ],
    }
}

fn output(path: &Path, aovs: &[&str]) -> Output {
    Output {
        path: path.to_path_buf(),
        aovs: aovs.iter().map(|a| a.to_string()).collect(),
        half_float: false,
        compression: Default::default(),
    }
}

/// Renders `filter`'s frame to a flat and a deep EXR in `dir`; returns the frame and both read
/// back (the deep file as its samples and flattened).
fn render_both(filter: PixelFilter, dir: &Path) -> (Image, DeepImage, DeepImage) {
    let (flat, deep) = (dir.join("flat.exr"), dir.join("out.deep.exr"));
    let desc = scene(filter, vec![output(&flat, &["Z"]), output(&deep, &[])]);
    let (frame, _) = reyes::render::render(&desc, Aovs { normal: false }, Some(2), &|_, _| {})
        .unwrap_or_else(|e| panic!("render failed: {e}"));
    reyes::render::write_outputs(&frame, &desc.options.outputs, desc.options.background)
        .unwrap_or_else(|e| panic!("{e}"));
    let samples = read(&deep, MAX_SAMPLES).unwrap_or_else(|e| panic!("{e}"));
    let flattened = read_flattened(&deep, MAX_SAMPLES).unwrap_or_else(|e| panic!("{e}"));
    (frame, samples, flattened)
}

/// The largest difference between the flattened deep file and the flat frame, over every pixel
/// and channel.
fn flatten_error(frame: &Image, flattened: &DeepImage) -> f32 {
    assert_eq!(flattened.samples.len(), frame.rgba.len());
    frame
        .rgba
        .iter()
        .zip(&flattened.samples)
        .flat_map(|(f, d)| (0..4).map(move |c| (f[c] - d.rgba[c]).abs()))
        .fold(0.0, f32::max)
}

#[test]
fn deep_file_flattens_to_the_flat_exr_under_a_box_filter() {
    let dir = tempfile::tempdir().unwrap();
    let box1 = PixelFilter {
        kind: FilterKind::Box,
        width: [1.0, 1.0],
    };
    let (frame, deep, flattened) = render_both(box1, dir.path());
    let error = flatten_error(&frame, &flattened);
    assert!(error <= 1e-3, "flattened deep differs by {error}");
    // The flat EXR on disk is the frame.
    let flat = exr::prelude::read_first_flat_layer_from_file(dir.path().join("flat.exr")).unwrap();
    assert_eq!(flat.layer_data.size.0, 64);

    let offsets = deep.offsets();
    let (mut covered, mut most) = (0, 0);
    for (p, pixel) in offsets.windows(2).enumerate() {
        let samples = &deep.samples[pixel[0]..pixel[1]];
        most = most.max(samples.len());
        covered += usize::from(frame.rgba[p][3] > 0.0);
        assert_eq!(
            samples.is_empty(),
            frame.rgba[p][3] == 0.0,
            "pixel {p}: samples exactly where something is seen"
        );
        for pair in samples.windows(2) {
            assert!(
                pair[0].z_back < pair[1].z,
                "pixel {p}: overlapping {pair:?}"
            );
        }
        for s in samples {
            assert!(s.z <= s.z_back && s.z > 0.0, "pixel {p}: {s:?}");
            assert!((0.0..=1.0 + 1e-5).contains(&s.rgba[3]), "pixel {p}: {s:?}");
        }
    }
    assert!(covered > 1000, "{covered} pixels covered");
    // Where only the wall is seen a pixel has one sample, fully covering; where the tilted
    // plane is in front of it, two: 40 % of the plane, then all of the wall. No pixel has more
    // samples than the surfaces it sees (the planes, the sphere, the wall, and at a silhouette
    // one more): the samples of a surface are merged.
    let pixel = |x: usize, y: usize| &deep.samples[offsets[y * 64 + x]..offsets[y * 64 + x + 1]];
    let wall = pixel(10, 2);
    assert_eq!(wall.len(), 1, "{wall:?}");
    assert_eq!(wall[0].rgba[3], 1.0);
    assert!((wall[0].z - 8.0).abs() < 1e-3);
    let both = pixel(20, 24);
    assert_eq!(both.len(), 2, "{both:?}");
    assert!((both[0].rgba[3] - 0.4).abs() < 1e-5, "{both:?}");
    assert!((both[1].rgba[3] - 1.0).abs() < 1e-5, "{both:?}");
    assert!(both[0].z_back > both[0].z, "a slanted surface spans depth");
    assert!((2..=5).contains(&most), "{most} samples in one pixel");
}

#[test]
fn deep_file_flattens_to_the_flat_exr_under_the_default_gaussian() {
    let dir = tempfile::tempdir().unwrap();
    let (frame, _, flattened) = render_both(PixelFilter::default(), dir.path());
    let error = flatten_error(&frame, &flattened);
    assert!(error <= 1e-3, "flattened deep differs by {error}");
}

#[test]
fn a_cropped_deep_file_keeps_the_frame_as_its_display_window() {
    let dir = tempfile::tempdir().unwrap();
    let deep = dir.path().join("tile.deep.exr");
    let mut desc = scene(PixelFilter::default(), vec![output(&deep, &[])]);
    desc.options.crop_window = Some([10, 5, 40, 30]);
    let (frame, _) =
        reyes::render::render(&desc, Aovs { normal: false }, Some(1), &|_, _| {}).unwrap();
    reyes::render::write_outputs(&frame, &desc.options.outputs, [0.0; 3]).unwrap();
    let back = read_flattened(&deep, MAX_SAMPLES).unwrap();
    assert_eq!(back.window.origin, [10, 5]);
    assert_eq!(back.window.size, [30, 25]);
    assert_eq!(back.window.display, [64, 48]);
    assert!(flatten_error(&frame, &back) <= 1e-3);
}

#[test]
fn the_command_line_writes_a_deep_exr_beside_a_flat_one() {
    let dir = tempfile::tempdir().unwrap();
    let (deep, flat) = (dir.path().join("t.deep.exr"), dir.path().join("t.exr"));
    let scene = common::scene_path("teapot.json");
    let out = common::reyes(&[
        "render",
        scene.to_str().unwrap(),
        "--res",
        "96x64",
        "--filter",
        "box:1",
        "-q",
        "-o",
        deep.to_str().unwrap(),
        "-o",
        flat.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let flattened = read_flattened(&deep, MAX_SAMPLES).unwrap();
    let flat = exr::prelude::read_first_flat_layer_from_file(&flat).unwrap();
    let channel = |name: &str| {
        let c = flat
            .layer_data
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .unwrap();
        c.sample_data.values_as_f32().collect::<Vec<f32>>()
    };
    let (r, a) = (channel("R"), channel("A"));
    let mut error = 0.0f32;
    for (k, s) in flattened.samples.iter().enumerate() {
        error = error
            .max((s.rgba[0] - r[k]).abs())
            .max((s.rgba[3] - a[k]).abs());
    }
    assert!(a.iter().filter(|&&a| a > 0.5).count() > 500);
    assert!(error <= 1e-3, "flattened deep differs by {error}");
    // No temporary file is left beside the outputs.
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 2);
}
