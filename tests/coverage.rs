//! Coverage: an axis-aligned rectangle facing the camera covers exactly its analytic raster
//! area, whatever primitive type describes it and whichever projection shows it.
//!
//! The rectangle is placed so that its raster image is a known rectangle with non-integer
//! corners (60.3 × 41.7 pixels starting at (70.37, 51.61)); with a box filter of width 1 a
//! pixel's alpha is the fraction of its 4×4 samples that hit, so the alpha summed over the image
//! estimates the area, with an error of about a pixel (jittered strata along the edges).

mod common;

use common::{camera_at_origin, constant, object, options, render};
use glam::{Mat4, Vec3};
use reyes::film::Image;
use reyes_scene::{Basis, Primitive, Projection, SceneDescription};

const WIDTH: u32 = 200;
const HEIGHT: u32 = 150;
/// The raster rectangle: x0, y0, width, height in pixels.
const RECT: [f32; 4] = [70.37, 51.61, 60.3, 41.7];
const COLOR: Vec3 = Vec3::new(0.25, 0.5, 0.75);

#[derive(Debug, Clone, Copy)]
enum Shape {
    Bilinear,
    Bicubic,
    PolygonQuad,
}

#[derive(Debug, Clone, Copy)]
enum View {
    /// Orthographic with `ymag` = 37.5: 2 pixels per metre at 150 pixels high.
    Orthographic,
    /// Perspective, 40° vertical field, the rectangle 7 m away.
    Perspective,
}

/// World point on the plane of the rectangle that projects to raster (`rx`, `ry`).
fn unproject(view: View, rx: f32, ry: f32) -> Vec3 {
    let (cx, cy) = (0.5 * WIDTH as f32, 0.5 * HEIGHT as f32);
    match view {
        View::Orthographic => {
            let px_per_unit = 0.5 * HEIGHT as f32 / 37.5;
            Vec3::new((rx - cx) / px_per_unit, (cy - ry) / px_per_unit, -5.0)
        }
        View::Perspective => {
            let d = 7.0f64;
            let focal = 0.5 * HEIGHT as f64 / (20.0f64.to_radians()).tan();
            Vec3::new(
                ((rx - cx) as f64 * d / focal) as f32,
                ((cy - ry) as f64 * d / focal) as f32,
                -d as f32,
            )
        }
    }
}

fn scene(shape: Shape, view: View) -> SceneDescription {
    let [x0, y0, w, h] = RECT;
    // (u, v) in [0, 1]² → world point; u along +x raster, v along −y raster (world +Y).
    let at = |u: f32, v: f32| unproject(view, x0 + u * w, y0 + h - v * h);
    let primitive = match shape {
        Shape::Bilinear => Primitive::BilinearPatches {
            points: vec![at(0.0, 0.0), at(1.0, 0.0), at(0.0, 1.0), at(1.0, 1.0)],
        },
        Shape::Bicubic => Primitive::BicubicPatches {
            u_basis: Basis::Bezier,
            v_basis: Basis::Bezier,
            // A planar Bezier patch: control points evenly spaced over the rectangle, so the
            // surface is the rectangle itself.
            points: (0..16)
                .map(|k| at((k % 4) as f32 / 3.0, (k / 4) as f32 / 3.0))
                .collect(),
        },
        Shape::PolygonQuad => Primitive::PolygonMesh {
            // Counter-clockwise seen from the camera.
            points: vec![at(0.0, 0.0), at(1.0, 0.0), at(1.0, 1.0), at(0.0, 1.0)],
            face_vertex_counts: vec![4],
            face_vertex_indices: vec![0, 1, 2, 3],
            normals: None,
            st: None,
            st_indices: None,
            st1: None,
            colors: None,
        },
    };
    let projection = match view {
        View::Orthographic => Projection::Orthographic { ymag: 37.5 },
        View::Perspective => Projection::Perspective { yfov_deg: 40.0 },
    };
    SceneDescription {
        options: options(WIDTH, HEIGHT, 4, 1.0),
        camera: camera_at_origin(projection, 0.1, 100.0),
        lights: Vec::new(),
        materials: vec![constant("flat", COLOR)],
        objects: vec![object("rectangle", 0, Mat4::IDENTITY, primitive)],
    }
}

/// Checks one render of the rectangle: total coverage, and per pixel full or empty coverage.
fn check_coverage(frame: &Image, label: &str) {
    let [x0, y0, w, h] = RECT;
    let (x1, y1) = (x0 + w, y0 + h);
    let area = (w * h) as f64;
    let sum = common::alpha_sum(frame);
    let rel = (sum - area) / area;
    println!("{label}: alpha sum {sum:.3}, analytic area {area:.3}, error {rel:+.5}");
    assert!(
        rel.abs() <= 0.005,
        "{label}: summed alpha {sum:.3} differs from the area {area:.3} by {:.3}% (> 0.5%)",
        rel * 100.0
    );
    let (mut inside, mut wrong) = (0usize, Vec::new());
    for py in 0..frame.height {
        for px in 0..frame.width {
            let a = frame.rgba[py * frame.width + px][3];
            let (fx, fy) = (px as f32, py as f32);
            let fully_in = fx >= x0 && fx + 1.0 <= x1 && fy >= y0 && fy + 1.0 <= y1;
            let fully_out = fx + 1.0 <= x0 || fx >= x1 || fy + 1.0 <= y0 || fy >= y1;
            if fully_in {
                inside += 1;
            }
            if (fully_in && a != 1.0) || (fully_out && a != 0.0) {
                wrong.push((px, py, a));
            }
        }
    }
    assert!(inside > 2000, "{label}: only {inside} pixels fully inside");
    assert!(
        wrong.is_empty(),
        "{label}: {} pixels wholly inside (want alpha 1) or outside (want 0) the rectangle \
         have the wrong alpha; first: {:?}",
        wrong.len(),
        &wrong[..wrong.len().min(8)]
    );
}

/// Whether every fully covered pixel has exactly the constant material's colour.
fn check_color(frame: &Image, label: &str) -> Result<(), String> {
    let mut covered = 0usize;
    let mut wrong = Vec::new();
    for (k, p) in frame.rgba.iter().enumerate() {
        if p[3] == 1.0 {
            covered += 1;
            if [p[0], p[1], p[2]] != COLOR.to_array() {
                wrong.push((k % frame.width, k / frame.width, [p[0], p[1], p[2]]));
            }
        }
    }
    println!(
        "{label}: {} of {covered} fully covered pixels differ from {COLOR}",
        wrong.len()
    );
    assert!(
        covered > 2000,
        "{label}: only {covered} fully covered pixels"
    );
    if wrong.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{label}: {} of {covered} fully covered pixels are not exactly the constant colour \
             {COLOR}; first: {:?}",
            wrong.len(),
            &wrong[..wrong.len().min(4)]
        ))
    }
}

const ALL: [(Shape, View); 6] = [
    (Shape::Bilinear, View::Orthographic),
    (Shape::Bilinear, View::Perspective),
    (Shape::Bicubic, View::Orthographic),
    (Shape::Bicubic, View::Perspective),
    (Shape::PolygonQuad, View::Orthographic),
    (Shape::PolygonQuad, View::Perspective),
];

fn run(shape: Shape, view: View) {
    let (frame, _) = render(&scene(shape, view), 2);
    check_coverage(&frame, &format!("{shape:?} seen {view:?}"));
}

#[test]
fn bilinear_orthographic() {
    run(Shape::Bilinear, View::Orthographic);
}

#[test]
fn bilinear_perspective() {
    run(Shape::Bilinear, View::Perspective);
}

#[test]
fn planar_bicubic_orthographic() {
    run(Shape::Bicubic, View::Orthographic);
}

#[test]
fn planar_bicubic_perspective() {
    run(Shape::Bicubic, View::Perspective);
}

#[test]
fn polygon_quad_orthographic() {
    run(Shape::PolygonQuad, View::Orthographic);
}

#[test]
fn polygon_quad_perspective() {
    run(Shape::PolygonQuad, View::Perspective);
}

/// A shading rate far from 1 changes the dice rate but not the area covered.
#[test]
fn coverage_does_not_depend_on_shading_rate() {
    for rate in [0.25, 4.0, 16.0] {
        let mut desc = scene(Shape::Bicubic, View::Perspective);
        desc.options.shading_rate = rate;
        let (frame, _) = render(&desc, 2);
        check_coverage(
            &frame,
            &format!("Bicubic seen Perspective at shading rate {rate}"),
        );
    }
}

/// A constant material's colour comes through unchanged where a pixel is fully covered
/// (colours chosen so that summing 16 of them and dividing by 16 is exact in f32).
#[test]
fn constant_colour_is_exact_where_covered() {
    let mut failures = Vec::new();
    for (shape, view) in ALL {
        let (frame, _) = render(&scene(shape, view), 2);
        let label = format!("{shape:?} seen {view:?}");
        if let Err(e) = check_color(&frame, &label) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The same with `shading_interpolation: constant` (a micropolygon takes its first vertex's
/// colour): isolates the interpolation of vertex colours from filtering.
#[test]
fn constant_colour_is_exact_with_constant_interpolation() {
    for (shape, view) in ALL {
        let mut desc = scene(shape, view);
        desc.options.shading_interpolation = reyes_scene::ShadingInterpolation::Constant;
        let (frame, _) = render(&desc, 2);
        let label = format!("{shape:?} seen {view:?}, constant interpolation");
        check_color(&frame, &label).unwrap_or_else(|e| panic!("{e}"));
    }
}
