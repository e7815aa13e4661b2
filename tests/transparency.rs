//! Transparency (the A-buffer): half-transparent planes composite to the analytic result in
//! either order; ten 10%-opaque planes make 1 − 0.9¹⁰; points past the opacity threshold are
//! pruned; MASK cut-outs have anti-aliased edges; a moving transparent plane over a still
//! opaque one blurs with its energy kept; opaque scenes keep no lists; the shadow of a cut-out
//! (MASK or BLEND texture alpha) has the cut-out's shape.

mod common;

use std::path::Path;

use common::{camera_at_origin, constant, object, options, rect, render};
use glam::{Mat4, Vec3};
use reyes::film::Image;
use reyes_scene::{
    AlphaMode, ImageSource, Light, Material, MaterialModel, Primitive, Projection,
    SceneDescription, TextureRef, TimeSample, Wrap,
};

const WIDTH: u32 = 80;
const HEIGHT: u32 = 40;
/// Orthographic half-height in metres: 40 pixels over 2 · 2 m, 10 px per metre.
const YMAG: f32 = 2.0;

/// A plane covering the whole frame.
fn full_frame() -> Primitive {
    rect(-5.0, -3.0, 5.0, 3.0)
}

/// A constant material of `color` blended with `opacity`.
fn blended(name: &str, color: Vec3, opacity: f32) -> Material {
    Material {
        opacity: Vec3::splat(opacity),
        alpha_mode: AlphaMode::Blend,
        ..constant(name, color)
    }
}

/// A scene seen by an orthographic camera at the origin looking down −Z, black background, a
/// box filter of one pixel, `samples`² samples per pixel.
fn scene(materials: Vec<Material>, objects: Vec<reyes_scene::Object>) -> SceneDescription {
    SceneDescription {
        options: options(WIDTH, HEIGHT, 4, 1.0),
        camera: camera_at_origin(Projection::Orthographic { ymag: YMAG }, 0.1, 100.0),
        lights: Vec::new(),
        materials,
        objects,
    }
}

fn at_depth(z: f32) -> Mat4 {
    Mat4::from_translation(Vec3::new(0.0, 0.0, -z))
}

fn pixel(image: &Image, x: usize, y: usize) -> [f32; 4] {
    image.rgba[y * image.width + x]
}

fn assert_close(got: [f32; 4], want: [f32; 4], tol: f32, what: &str) {
    for c in 0..4 {
        assert!(
            (got[c] - want[c]).abs() <= tol,
            "{what}: {got:?}, want {want:?}"
        );
    }
}

#[test]
fn two_half_transparent_planes_composite_analytically_in_either_order() {
    // A red plane over the left three quarters at depth 2, a green one over the right three
    // quarters at depth 3, each half opaque, over black.
    let red = object("red", 0, at_depth(2.0), rect(-5.0, -3.0, 2.0, 3.0));
    let green = object("green", 1, at_depth(3.0), rect(-2.0, -3.0, 5.0, 3.0));
    let materials = vec![blended("red", Vec3::X, 0.5), blended("green", Vec3::Y, 0.5)];
    let (forward, stats) = render(
        &scene(materials.clone(), vec![red.clone(), green.clone()]),
        2,
    );
    let (backward, _) = render(&scene(materials, vec![green, red]), 2);
    assert_eq!(
        forward.rgba, backward.rgba,
        "the order of the objects changed the image"
    );
    // Red alone (x < -2 m, pixels 0..20), both (pixels 20..60), green alone (60..80).
    let y = 20;
    assert_close(
        pixel(&forward, 10, y),
        [0.5, 0.0, 0.0, 0.5],
        1e-5,
        "red alone",
    );
    // Front to back: 0.5 · red + 0.5 · (0.5 · green); alpha 1 − 0.5 · 0.5.
    assert_close(
        pixel(&forward, 40, y),
        [0.5, 0.25, 0.0, 0.75],
        1e-5,
        "red over green",
    );
    assert_close(
        pixel(&forward, 70, y),
        [0.0, 0.5, 0.0, 0.5],
        1e-5,
        "green alone",
    );
    assert_eq!(stats.max_visible_points, 2);
    assert!(stats.peak_list_bytes > 0);
}

#[test]
fn ten_planes_ten_percent_opaque_composite_to_one_minus_point_nine_to_the_tenth() {
    let objects = (0..10)
        .map(|k| object("layer", 0, at_depth(2.0 + k as f32), full_frame()))
        .collect();
    let (image, stats) = render(&scene(vec![blended("white", Vec3::ONE, 0.1)], objects), 2);
    let want = 1.0 - 0.9f32.powi(10);
    for p in &image.rgba {
        assert_close(*p, [want, want, want, want], 1e-5, "ten layers");
    }
    // Every sample sees the ten points and nothing behind them.
    assert_eq!(stats.max_visible_points, 10);
    assert!((stats.visible_points_per_sample() - 10.0).abs() < 1e-9);
}

#[test]
fn points_past_the_opacity_threshold_are_pruned_and_the_sample_is_opaque() {
    // Twenty half-opaque white planes over a red opaque one: after eight, 0.5⁸ < 1 − 0.996, so
    // the eighth ends every list; the red plane and the planes behind are never seen.
    let mut objects: Vec<_> = (0..20)
        .map(|k| object("layer", 0, at_depth(2.0 + 0.1 * k as f32), full_frame()))
        .collect();
    objects.push(object("red", 1, at_depth(10.0), full_frame()));
    let materials = vec![blended("white", Vec3::ONE, 0.5), constant("red", Vec3::X)];
    let (image, stats) = render(&scene(materials, objects), 2);
    for p in &image.rgba {
        assert_close(*p, [1.0, 1.0, 1.0, 1.0], 1e-5, "pruned at the threshold");
    }
    assert_eq!(stats.max_visible_points, 8);
    // The depth is the nearest plane's.
    assert!(image.depth.iter().all(|&z| (z - 2.0).abs() < 1e-4));
}

#[test]
fn the_opacity_threshold_option_ends_lists_where_it_says() {
    // Ten 10 %-opaque layers under a threshold of 0.5: after seven, 1 − 0.9⁷ ≈ 0.52 ≥ 0.5, so
    // the seventh ends every list and stands for all behind it: white, fully covered.
    let objects: Vec<_> = (0..10)
        .map(|k| object("layer", 0, at_depth(2.0 + k as f32), full_frame()))
        .collect();
    let mut desc = scene(vec![blended("white", Vec3::ONE, 0.1)], objects);
    desc.options.opacity_threshold = 0.5;
    let (image, stats) = render(&desc, 2);
    for p in &image.rgba {
        assert_close(*p, [1.0; 4], 1e-5, "ended at the seventh layer");
    }
    assert_eq!(stats.max_visible_points, 7);
    // At 1, only full opacity ends a list: all ten layers composite as without a threshold.
    desc.options.opacity_threshold = 1.0;
    let (image, stats) = render(&desc, 2);
    let want = 1.0 - 0.9f32.powi(10);
    assert_close(pixel(&image, 40, 20), [want; 4], 1e-5, "threshold 1");
    assert_eq!(stats.max_visible_points, 10);
    // The command line sets it, and refuses values outside (0, 1].
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.png");
    let teapot = common::scene_path("teapot.json");
    let run = |t: &str| {
        common::reyes(&[
            "render",
            teapot.to_str().unwrap(),
            "--res",
            "16x16",
            "-q",
            "--opacity-threshold",
            t,
            "-o",
            out.to_str().unwrap(),
        ])
    };
    assert!(run("0.9").status.success());
    for bad in ["0", "1.5", "-0.5"] {
        let o = run(bad);
        assert_eq!(o.status.code(), Some(2), "--opacity-threshold {bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--opacity-threshold"), "{err}");
    }
}

#[test]
fn opaque_scenes_keep_no_lists_and_see_one_point_per_covered_sample() {
    let objects = vec![object(
        "white",
        0,
        at_depth(2.0),
        rect(-5.0, -3.0, 0.0, 3.0),
    )];
    let (image, stats) = render(&scene(vec![constant("white", Vec3::ONE)], objects), 2);
    assert_eq!(stats.peak_list_bytes, 0);
    assert_eq!(stats.max_visible_points, 1);
    assert_close(pixel(&image, 10, 20), [1.0, 1.0, 1.0, 1.0], 0.0, "covered");
    assert_close(
        pixel(&image, 60, 20),
        [0.0, 0.0, 0.0, 0.0],
        0.0,
        "uncovered",
    );
}

/// Writes a 64 × 64 white PNG whose left half is opaque and right half clear.
fn half_cut_out(path: &Path) {
    let mut bytes = Vec::with_capacity(64 * 64 * 4);
    for _ in 0..64 {
        for x in 0..64 {
            bytes.extend([255, 255, 255, if x < 32 { 255 } else { 0 }]);
        }
    }
    image::save_buffer(path, &bytes, 64, 64, image::ColorType::Rgba8).expect("write PNG");
}

/// A constant white material cut by [`half_cut_out`] (written into `dir`) under `mode`.
fn cut_out(dir: &Path, mode: AlphaMode) -> Material {
    let png = dir.join("cut.png");
    half_cut_out(&png);
    let mut texture = TextureRef::new(ImageSource::File(png));
    texture.wrap = [Wrap::Clamp; 2];
    let mut mask = constant("mask", Vec3::ONE);
    mask.alpha_mode = mode;
    mask.alpha_cutoff = 0.5;
    mask.textures.base_color = Some(texture);
    mask
}

#[test]
fn mask_edges_are_anti_aliased_by_the_samples() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let mask = cut_out(dir.path(), AlphaMode::Mask);
    // s = 0.5 at x = 0.05 m: the cut-out's edge halves pixel column 40.
    let plane = object("plane", 0, at_depth(2.0), rect(-3.95, -3.0, 4.05, 3.0));
    let (image, _) = render(&scene(vec![mask], vec![plane]), 2);
    for y in [5, 20, 35] {
        assert_eq!(
            pixel(&image, 38, y)[3],
            1.0,
            "inside the cut-out's opaque half"
        );
        assert_eq!(pixel(&image, 42, y)[3], 0.0, "inside its clear half");
        let edge = pixel(&image, 40, y)[3];
        assert!(
            (0.3..=0.7).contains(&edge),
            "the edge pixel's coverage {edge} is not fractional"
        );
    }
}

#[test]
fn a_moving_transparent_plane_blurs_over_a_still_opaque_one_with_its_energy_kept() {
    // A 1 m half-opaque red square moving 4 m to the right over the shutter, in front of an
    // opaque blue plane.
    let mut camera = camera_at_origin(Projection::Orthographic { ymag: YMAG }, 0.1, 100.0);
    camera.shutter = [0.0, 1.0];
    let mut square = object("square", 0, Mat4::IDENTITY, rect(-0.5, -0.5, 0.5, 0.5));
    square.object_to_world = [(0.0, -2.0), (1.0, 2.0)]
        .iter()
        .map(|&(time, x)| TimeSample {
            time,
            value: Mat4::from_translation(Vec3::new(x, 0.0, -2.0)),
        })
        .collect();
    let back = object("blue", 1, at_depth(5.0), full_frame());
    let mut desc = scene(
        vec![blended("red", Vec3::X, 0.5), constant("blue", Vec3::Z)],
        vec![square, back],
    );
    desc.camera = camera;
    desc.options.pixel_samples = [8, 8];
    let (image, _) = render(&desc, 2);
    let red: f64 = image.rgba.iter().map(|p| p[0] as f64).sum();
    let blue_lost: f64 = image.rgba.iter().map(|p| 1.0 - p[2] as f64).sum();
    // The still square would give 0.5 red over its 100 px and hide half the blue there.
    assert!((red - 50.0).abs() < 1.0, "red energy {red}, want 50");
    assert!(
        (blue_lost - 50.0).abs() < 1.0,
        "blue hidden {blue_lost}, want 50"
    );
    assert!(
        image.rgba.iter().all(|p| (p[3] - 1.0).abs() < 1e-6),
        "alpha is 1 over the plane"
    );
    // The streak spans the travel plus the side: columns 15 to 65 on the middle row.
    let covered: Vec<usize> = (0..image.width)
        .filter(|&x| pixel(&image, x, 20)[0] > 0.005)
        .collect();
    assert_eq!(
        (covered[0], covered[covered.len() - 1]),
        (15, 64),
        "streak ends"
    );
}

#[test]
fn the_shadow_of_a_cut_out_has_the_cut_outs_shape() {
    // A plane over x = −6 … 2 m at depth 2, opaque left of x = −2 (its texture's left half),
    // in front of a white matte floor at depth 5; a distant light travelling along (1, 0, −1)
    // moves shadows 3 m to the right on the floor. The opaque half's shadow ends at x = 1 m
    // (pixel 50); a shadow ignoring the cut-out would reach x = 5 m, past the frame.
    let dir = tempfile::tempdir().expect("a temporary folder");
    for mode in [AlphaMode::Mask, AlphaMode::Blend] {
        let plane = object("cut", 0, at_depth(2.0), rect(-6.0, -3.0, 2.0, 3.0));
        let floor = object("floor", 1, at_depth(5.0), full_frame());
        let matte = Material::new("floor", MaterialModel::Matte { color: Vec3::ONE });
        let mut desc = scene(vec![cut_out(dir.path(), mode), matte], vec![plane, floor]);
        desc.lights = vec![Light::Distant {
            direction: Vec3::new(1.0, 0.0, -1.0),
            irradiance: 2.0,
            color: Vec3::ONE,
            shadows: true,
        }];
        let (image, _) = render(&desc, 2);
        let lit = 2.0 * std::f32::consts::FRAC_1_SQRT_2 / std::f32::consts::PI;
        for y in [5, 20, 35] {
            // Floor seen through the clear half (x = −2 … 1 m: pixels 20 to 50) is in shadow,
            // up to the shadow rays' offset off the floor (about a micropolygon, which moves
            // the shadow's end a pixel or two) and the texture's filtered edge.
            for x in [22, 35, 45] {
                assert!(pixel(&image, x, y)[0] < 1e-4, "{mode:?}: ({x}, {y}) is lit");
            }
            for x in [52, 65, 78] {
                let r = pixel(&image, x, y)[0];
                assert!(
                    (r - lit).abs() < 1e-3 * lit,
                    "{mode:?}: ({x}, {y}) is {r}, want {lit}"
                );
            }
            let end = (20..80).find(|&x| pixel(&image, x, y)[0] > 0.5 * lit);
            assert!(
                end.is_some_and(|x| x.abs_diff(50) <= 2),
                "{mode:?}: the shadow ends at {end:?}, want column 50"
            );
        }
    }
}
