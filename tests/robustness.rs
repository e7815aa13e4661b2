//! Awkward geometry renders to an image, without panics or hangs: a camera inside the surface
//! (eye splits), geometry behind the camera, absurd coordinates, degenerate patches, one
//! micropolygon per grid.

mod common;

use common::{alpha_sum, camera_at_origin, object, options, render, white_scene};
use glam::{Mat4, Vec3};
use reyes_scene::{Basis, Primitive, Projection};

fn perspective() -> Projection {
    Projection::Perspective { yfov_deg: 60.0 }
}

fn quad(points: [Vec3; 4]) -> Primitive {
    Primitive::BilinearPatches {
        points: points.to_vec(),
    }
}

/// A floor through the eye: half of it is behind the camera, and the patches crossing the eye
/// plane must be eye-split a bounded number of times, then culled.
#[test]
fn a_floor_through_the_camera_renders_the_half_in_front() {
    let floor = quad([
        Vec3::new(-50.0, -1.0, 50.0),
        Vec3::new(50.0, -1.0, 50.0),
        Vec3::new(-50.0, -1.0, -50.0),
        Vec3::new(50.0, -1.0, -50.0),
    ]);
    let desc = white_scene(
        options(96, 64, 2, 1.0),
        camera_at_origin(perspective(), 0.01, 1000.0),
        vec![object("floor", 0, Mat4::IDENTITY, floor)],
    );
    let (frame, stats) = render(&desc, 2);
    println!("{stats}");
    // The floor fills the lower half of the view (below the horizon) and nothing above it.
    let lower: f64 = frame.rgba[frame.width * 40..]
        .iter()
        .map(|p| p[3] as f64)
        .sum();
    let upper: f64 = frame.rgba[..frame.width * 30]
        .iter()
        .map(|p| p[3] as f64)
        .sum();
    assert!(
        lower > 0.99 * (frame.width * 24) as f64,
        "lower half covered: {lower}"
    );
    assert_eq!(upper, 0.0);
    assert!(stats.eye_splits > 0, "the floor crosses the eye plane");
}

/// A surface wrapped all round the camera: every patch crosses the eye plane or is behind it.
#[test]
fn a_box_around_the_camera_renders_its_front_wall() {
    let s = 5.0;
    let c = |x: f32, y: f32, z: f32| Vec3::new(x * s, y * s, z * s);
    let walls = [
        [
            c(-1., -1., -1.),
            c(1., -1., -1.),
            c(-1., 1., -1.),
            c(1., 1., -1.),
        ],
        [
            c(-1., -1., 1.),
            c(1., -1., 1.),
            c(-1., 1., 1.),
            c(1., 1., 1.),
        ],
        [
            c(-1., -1., -1.),
            c(-1., -1., 1.),
            c(-1., 1., -1.),
            c(-1., 1., 1.),
        ],
        [
            c(1., -1., -1.),
            c(1., -1., 1.),
            c(1., 1., -1.),
            c(1., 1., 1.),
        ],
        [
            c(-1., -1., -1.),
            c(1., -1., -1.),
            c(-1., -1., 1.),
            c(1., -1., 1.),
        ],
        [
            c(-1., 1., -1.),
            c(1., 1., -1.),
            c(-1., 1., 1.),
            c(1., 1., 1.),
        ],
    ];
    let objects = walls
        .iter()
        .enumerate()
        .map(|(i, w)| object(&format!("wall{i}"), 0, Mat4::IDENTITY, quad(*w)))
        .collect();
    let desc = white_scene(
        options(64, 48, 2, 1.0),
        camera_at_origin(perspective(), 0.01, 100.0),
        objects,
    );
    let (frame, _) = render(&desc, 2);
    // Inside a closed box every pixel sees a wall.
    assert!(
        frame.rgba.iter().all(|p| p[3] > 0.999),
        "holes inside the box"
    );
}

#[test]
fn absurd_coordinates_and_degenerate_patches_do_not_break_the_render() {
    let huge = quad([
        Vec3::new(-1e30, -1e30, -5.0),
        Vec3::new(1e30, -1e30, -5.0),
        Vec3::new(-1e30, 1e30, -5.0),
        Vec3::new(1e30, 1e30, -5.0),
    ]);
    // Every control point the same: a patch of no size.
    let point = Primitive::BicubicPatches {
        u_basis: Basis::Bezier,
        v_basis: Basis::Bezier,
        points: vec![Vec3::new(0.0, 0.0, -3.0); 16],
    };
    // A patch with a whole edge collapsed, like the teapot's lid and bottom.
    let mut cone = Vec::new();
    for j in 0..4 {
        for i in 0..4 {
            let r = j as f32 / 3.0;
            let a = i as f32 / 3.0 * std::f32::consts::FRAC_PI_2;
            cone.push(Vec3::new(r * a.cos(), r * a.sin(), -3.0 + 0.5 * r));
        }
    }
    let cone = Primitive::BicubicPatches {
        u_basis: Basis::Bezier,
        v_basis: Basis::Bezier,
        points: cone,
    };
    let mut desc = white_scene(
        options(64, 48, 2, 1.0),
        camera_at_origin(perspective(), 0.01, 100.0),
        vec![
            object("huge", 0, Mat4::IDENTITY, huge),
            object("point", 0, Mat4::IDENTITY, point),
            object("cone", 0, Mat4::IDENTITY, cone),
        ],
    );
    let (frame, _) = render(&desc, 2);
    assert!(frame.rgba.iter().flatten().all(|v| v.is_finite()));
    // With one micropolygon per grid the same scene still renders (and as much of it).
    desc.options.max_grid_size = 1;
    desc.objects.remove(0);
    let (small_grids, stats) = render(&desc, 2);
    assert_eq!(
        stats.micropolygons + stats.micropolygons_unshaded,
        stats.grids
    );
    desc.options.max_grid_size = 256;
    let (normal, _) = render(&desc, 2);
    let (a, b) = (alpha_sum(&small_grids), alpha_sum(&normal));
    assert!(a > 100.0 && (a - b).abs() < 0.01 * b, "coverage {a} vs {b}");
}
