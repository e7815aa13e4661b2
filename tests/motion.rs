//! Motion blur and depth of field: the hider samples every micropolygon at each sample's time
//! and lens position. A moving square leaves a streak of the length it travels with the still
//! square's energy; a spinning one blurs along the arc, not the chord; an out-of-focus square is
//! spread over the circle of confusion the thin-lens formula gives; both together keep the
//! energy; the motion factor dices blurred surfaces coarser without changing the streak.

mod common;

use common::{alpha, camera_at_origin, extent, object, options, render, white_scene};
use glam::{Mat4, Vec3};
use reyes::film::Image;
use reyes_scene::{Primitive, Projection, SceneDescription, TimeSample};

const WIDTH: u32 = 160;
const HEIGHT: u32 = 80;
/// Orthographic half-height in metres: 80 pixels over 2 · 4 m, 10 px per metre.
const YMAG: f32 = 4.0;
const PX_PER_M: f32 = 0.5 * HEIGHT as f32 / YMAG;

/// A square of side `side` metres centred at the origin of its object space, facing +Z.
fn square(side: f32) -> Primitive {
    let h = 0.5 * side;
    Primitive::BilinearPatches {
        points: vec![
            Vec3::new(-h, -h, 0.0),
            Vec3::new(h, -h, 0.0),
            Vec3::new(-h, h, 0.0),
            Vec3::new(h, h, 0.0),
        ],
    }
}

/// A white square of side `side` seen by an orthographic camera looking down −Z, moved by
/// `keys` (time, transform) over a shutter of 0 to 1 s.
fn moving_square(side: f32, keys: &[(f32, Mat4)], samples: u32) -> SceneDescription {
    let mut camera = camera_at_origin(Projection::Orthographic { ymag: YMAG }, 0.1, 100.0);
    camera.shutter = [0.0, 1.0];
    let mut obj = object("square", 0, Mat4::IDENTITY, square(side));
    obj.object_to_world = keys
        .iter()
        .map(|&(time, value)| TimeSample { time, value })
        .collect();
    white_scene(options(WIDTH, HEIGHT, samples, 1.0), camera, vec![obj])
}

fn at(x: f32, y: f32, z: f32) -> Mat4 {
    Mat4::from_translation(Vec3::new(x, y, z))
}

/// Summed alpha of the image: the covered area in pixels.
fn energy(image: &Image) -> f64 {
    common::alpha_sum(image)
}

#[test]
fn a_moving_square_leaves_a_streak_of_its_travel_with_the_still_squares_energy() {
    // A 1 m square (10 px) moving 6 m (60 px) to the right over the shutter.
    let still = moving_square(1.0, &[(0.0, at(-3.0, 0.0, -5.0))], 8);
    let moving = moving_square(
        1.0,
        &[(0.0, at(-3.0, 0.0, -5.0)), (1.0, at(3.0, 0.0, -5.0))],
        8,
    );
    let (still_image, _) = render(&still, 2);
    let (image, stats) = render(&moving, 2);
    assert!(stats.moving_grids > 0, "the grid was not sampled in time");
    // Keys at the shutter's ends and the shading key at its middle; 60 px of travel cut into
    // 32 intervals (about 2 px each, at most 32).
    assert_eq!(stats.motion_keys, 3 * stats.moving_grids);
    assert_eq!(stats.time_intervals, 32 * stats.moving_grids);
    let (e0, e1) = (energy(&still_image), energy(&image));
    assert!(
        (e0 - 100.0).abs() < 1.0,
        "still square covers {e0} px, not 100"
    );
    assert!(
        (e1 - e0).abs() < 0.02 * e0,
        "streak energy {e1} differs from the still square's {e0}"
    );
    // The streak spans from the square's left edge at open to its right edge at close: 70 px,
    // centred on the image; the coverage of a pixel in its middle is the square's width over
    // the travel (10/60 of the shutter). Any coverage counts at the ends: the columns there
    // are covered for 1/120 and 1/40 of the shutter on average, one or two of their 64 samples,
    // so a threshold there would only test where those samples fall; with time stratified,
    // the second column always has the sample of the shutter's first 64th.
    let row = HEIGHT as usize / 2;
    let (x0, x1) = extent(&image, row, 0.0).expect("a streak");
    let (want0, want1) = (80.0 - 35.0, 80.0 + 35.0);
    assert!(
        (x0 as f32 - want0).abs() <= 1.0 && (x1 as f32 + 1.0 - want1).abs() <= 1.0,
        "streak {x0}..={x1}"
    );
    let middle = alpha(&image, 80, row);
    assert!(
        (middle - 10.0 / 60.0).abs() < 0.05,
        "streak middle alpha {middle}"
    );
    // Rows above and below the square are untouched.
    assert_eq!(extent(&image, row - 7, 0.0), None);
}

#[test]
fn the_motion_factor_dices_a_fast_square_coarser_and_keeps_its_streak() {
    // The 10 px square moving 60 px blurs 60 px: at motion factor 1 it is diced at
    // 1 + 60/16 = 4.75 times the shading rate (micropolygon edges of √4.75 ≈ 2.2 px: 4.6
    // per side, rounded up to 5), at 0 at the shading rate itself.
    let keys = [(0.0, at(-3.0, 0.0, -5.0)), (1.0, at(3.0, 0.0, -5.0))];
    let mut fine = moving_square(1.0, &keys, 8);
    fine.options.motion_factor = 0.0;
    let coarse = moving_square(1.0, &keys, 8);
    assert_eq!(coarse.options.motion_factor, 1.0, "the default");
    let (fine_image, fine_stats) = render(&fine, 2);
    let (image, stats) = render(&coarse, 2);
    assert_eq!(
        fine_stats.micropolygons, 100,
        "10 px square at shading rate 1: 10 × 10"
    );
    assert_eq!(stats.micropolygons, 25, "edges of ≈2.2 px: 5 × 5");
    let (e0, e1) = (energy(&fine_image), energy(&image));
    assert!((e1 - e0).abs() < 0.02 * e0, "energy {e1} vs {e0}");
    let row = HEIGHT as usize / 2;
    assert_eq!(extent(&image, row, 0.02), extent(&fine_image, row, 0.02));
    // A still square is diced at the shading rate whatever the factor.
    let (_, still) = render(&moving_square(1.0, &keys[..1], 8), 2);
    assert_eq!(still.micropolygons, 100);
}

#[test]
fn a_spin_blurs_along_the_arc_not_the_chord() {
    // A 0.4 m square 3 m right of the view axis, turned a quarter turn about the view axis:
    // its centre sweeps an arc of radius 3 m (30 px) from the right of the image centre to
    // above it. The turn is keyed every 1/8 of the shutter (as the importers sample rotations),
    // and the hider follows the keys piecewise.
    let arm = at(3.0, 0.0, 0.0);
    let keys: Vec<(f32, Mat4)> = (0..=8)
        .map(|k| {
            let t = k as f32 / 8.0;
            let turn = Mat4::from_rotation_z(t * std::f32::consts::FRAC_PI_2);
            (t, at(0.0, 0.0, -5.0) * turn * arm)
        })
        .collect();
    let (image, _) = render(&moving_square(0.4, &keys, 8), 2);
    let (cx, cy) = (80.0f32, 40.0f32);
    let r = 3.0 * PX_PER_M;
    let h = std::f32::consts::FRAC_1_SQRT_2;
    // On the arc at 45° (raster y grows downwards): covered.
    let arc = alpha(&image, (cx + r * h) as usize, (cy - r * h) as usize);
    assert!(arc > 0.02, "the arc's midpoint is not covered ({arc})");
    // The chord's midpoint, 0.7 of the radius out: empty.
    let chord = alpha(&image, (cx + 0.5 * r) as usize, (cy - 0.5 * r) as usize);
    assert_eq!(chord, 0.0, "the chord's midpoint is covered");
    // Energy: the square's 16 px.
    let e = energy(&image);
    assert!((e - 16.0).abs() < 0.6, "energy {e}");
}

/// A white square of side `side` metres at `distance` ahead of a 40° perspective camera with a
/// lens of f-stop `fstop`, focal length 50 mm, focused at `focus` metres.
fn defocused_square(side: f32, distance: f32, fstop: f32, focus: f32) -> SceneDescription {
    let mut camera = camera_at_origin(Projection::Perspective { yfov_deg: 40.0 }, 0.1, 100.0);
    camera.fstop = Some(fstop);
    camera.focus_distance = Some(focus);
    camera.focal_length_mm = Some(50.0);
    let obj = object("square", 0, at(0.0, 0.0, -distance), square(side));
    white_scene(options(WIDTH, HEIGHT, 8, 1.0), camera, vec![obj])
}

#[test]
fn an_out_of_focus_square_spreads_over_the_thin_lens_circle_of_confusion() {
    let (side, distance) = (0.05, 4.0);
    let sharp = defocused_square(side, distance, 2.0, distance);
    let blurred = defocused_square(side, distance, 2.0, 2.0);
    let (sharp_image, _) = render(&sharp, 2);
    let (image, stats) = render(&blurred, 2);
    assert!(
        stats.moving_grids > 0,
        "the grid was not sampled on the lens"
    );
    // The thin lens: radius = focal_px · (f / 2N) · |1/focus − 1/depth|.
    let focal_px = 0.5 * HEIGHT as f32 / 20.0f32.to_radians().tan();
    let aperture = 0.5 * 0.050 / 2.0;
    let radius = focal_px * aperture * (1.0 / 2.0 - 1.0 / distance);
    let half_side = 0.5 * side * focal_px / distance;
    let (e0, e1) = (energy(&sharp_image), energy(&image));
    assert!(
        (e1 - e0).abs() < 0.03 * e0,
        "defocus energy {e1} against {e0}"
    );
    // Coverage reaches the circle of confusion (plus the square's half-size) and no further.
    let row = HEIGHT as usize / 2;
    let (x0, x1) = extent(&image, row, 0.0).expect("a disc");
    let reach = 0.5 * (x1 + 1 - x0) as f32;
    let want = radius + half_side;
    assert!(
        (reach - want).abs() <= 1.0,
        "disc half-width {reach}, thin lens says {want}"
    );
    // In focus, the square is its own size.
    let (s0, s1) = extent(&sharp_image, row, 0.0).expect("a square");
    assert!(0.5 * (s1 + 1 - s0) as f32 <= half_side + 1.0);
}

#[test]
fn motion_and_defocus_together_keep_the_energy_and_widen_the_streak() {
    let mut desc = moving_square(
        1.0,
        &[(0.0, at(-3.0, 0.0, -5.0)), (1.0, at(3.0, 0.0, -5.0))],
        8,
    );
    let (streak, _) = render(&desc, 2);
    desc.camera.projection = Projection::Perspective { yfov_deg: 40.0 };
    for o in &mut desc.objects {
        for s in &mut o.object_to_world {
            s.value = at(0.0, 0.0, -6.0) * s.value;
        }
    }
    let (sharp, _) = render(&desc, 2);
    // f/1, 50 mm, focused at 1 m: a circle of confusion of about 2.5 px at 11 m.
    desc.camera.fstop = Some(1.0);
    desc.camera.focus_distance = Some(1.0);
    desc.camera.focal_length_mm = Some(50.0);
    let (both, _) = render(&desc, 2);
    assert!(energy(&streak) > 90.0);
    let (e0, e1) = (energy(&sharp), energy(&both));
    assert!((e1 - e0).abs() < 0.03 * e0, "energy {e1} against {e0}");
    // Across the motion, the streak is the square's 10 px high when sharp and grows by the
    // circle of confusion on either side through the lens.
    let rows = |image: &Image| {
        (0..image.height)
            .filter(|&y| alpha(image, 80, y) > 0.0)
            .count()
    };
    let (a, b) = (rows(&sharp), rows(&both));
    assert!(
        (a as i32 - 10).abs() <= 1,
        "the sharp streak is {a} rows high"
    );
    assert!(
        b >= a + 3,
        "defocus does not widen the streak: {a} rows, then {b}"
    );
}

/// Which sides of the test sphere render, and which way its faces wind.
#[derive(Debug, Clone, Copy)]
enum Sides {
    /// Single-sided, wound outwards.
    Single,
    /// Double-sided, wound outwards.
    DoubleOutwards,
    /// Double-sided, wound inwards (the winding then says nothing about the side seen).
    DoubleInwards,
}

/// A matte white sphere of radius 1 (sided as `sides` says) at the origin, lit from +X, seen by a 40° camera 4 m away
/// orbiting it about +Y by `turn` radians over a 0 to 1 s shutter (keyed every 1/8, as the
/// turntables key it); with `at`, a still frame of the camera at that time instead.
fn orbited_sphere(turn: f32, at: Option<f32>, sides: Sides) -> SceneDescription {
    let eye = |t: f32| {
        let a = turn * t;
        Vec3::new(4.0 * a.sin(), 0.0, 4.0 * a.cos())
    };
    let view = |t: f32| glam::camera::rh::view::look_at_mat4(eye(t), Vec3::ZERO, Vec3::Y).inverse();
    let mut camera = camera_at_origin(Projection::Perspective { yfov_deg: 40.0 }, 0.1, 100.0);
    camera.camera_to_world = match at {
        Some(t) => vec![TimeSample {
            time: t,
            value: view(t),
        }],
        None => (0..=8)
            .map(|k| TimeSample {
                time: k as f32 / 8.0,
                value: view(k as f32 / 8.0),
            })
            .collect(),
    };
    camera.shutter = match at {
        Some(t) => [t, t],
        None => [0.0, 1.0],
    };
    // The shared sphere's quads wind inwards; reversed, a single-sided sphere shows its outside.
    let mut mesh = common::uv_sphere(1.0, 24, 48);
    if let (
        Primitive::PolygonMesh {
            face_vertex_indices,
            ..
        },
        Sides::Single | Sides::DoubleOutwards,
    ) = (&mut mesh, sides)
    {
        face_vertex_indices.chunks_mut(4).for_each(<[u32]>::reverse);
    }
    let sphere = object("sphere", 0, Mat4::IDENTITY, mesh);
    let mut desc = white_scene(options(64, 64, 6, 1.0), camera, vec![sphere]);
    let mut matte = reyes_scene::Material::new(
        "matte",
        reyes_scene::MaterialModel::Matte { color: Vec3::ONE },
    );
    matte.double_sided = !matches!(sides, Sides::Single);
    desc.materials = vec![matte];
    desc.lights = vec![reyes_scene::Light::Distant {
        direction: Vec3::NEG_X,
        irradiance: 3.0,
        color: Vec3::ONE,
        shadows: false,
    }];
    desc
}

#[test]
fn a_turning_camera_sees_the_lit_front_of_the_limb_it_brings_into_view() {
    // Orbiting a sphere a quarter turn, the camera sees at the shutter's ends the limbs that
    // face away from it at the shading time (the middle). They must be kept (not culled as back
    // faces) and shaded from the front, as the mean of still frames over the shutter shows
    // them: a single-sided surface keeps its front's normal there, a double-sided one is shaded
    // on both sides (outside and inside) and each sample takes the side its micropolygon shows
    // it, whichever way it is wound. Shaded once with normals turned to the eye at the middle,
    // the error was 4.6 % of the mean level (single-sided, with the limbs culled too) and 7.6 %
    // (double-sided); 0.77 % now.
    let turn = std::f32::consts::FRAC_PI_2;
    for sides in [Sides::Single, Sides::DoubleOutwards, Sides::DoubleInwards] {
        let stills: Vec<Image> = (0..=8)
            .map(|k| render(&orbited_sphere(turn, Some(k as f32 / 8.0), sides), 2).0)
            .collect();
        let (blurred, _) = render(&orbited_sphere(turn, None, sides), 2);
        // Mean over stills weighted as the trapezoid rule weighs a box shutter.
        let mean = |p: usize| -> f32 {
            let w = |k: usize| if k == 0 || k == 8 { 0.5 } else { 1.0 };
            (0..=8).map(|k| w(k) * stills[k].rgba[p][0]).sum::<f32>() / 8.0
        };
        let pixels = blurred.rgba.len();
        let error: f32 = (0..pixels)
            .map(|p| (blurred.rgba[p][0] - mean(p)).abs())
            .sum::<f32>()
            / pixels as f32;
        let level: f32 = (0..pixels).map(mean).sum::<f32>() / pixels as f32;
        assert!(
            error < 0.012 * level,
            "{sides:?}: mean error {error} against a mean level {level}"
        );
    }
}

#[test]
fn a_turning_camera_sees_the_normals_of_the_limb_it_brings_into_view_turned_towards_it() {
    // The `N` AOV of the limbs the orbiting camera sees only near the shutter's ends: a sample
    // that sees a double-sided grid's inside takes the inside's normal, as the mean of still
    // frames shows it. With the shading side's normal there the limbs' normals pointed into the
    // sphere: a summed error of 15 % of the normals' summed magnitude; 2.2 % with each vertex's
    // sides chosen by how it faced the eye at the shading time (a micropolygon at the limb then
    // mixed vertices of both); 0.75 % with outside and inside.
    let turn = std::f32::consts::FRAC_PI_2;
    let normals = |desc: &SceneDescription| {
        let aovs = reyes::hiding::Aovs { normal: true };
        let (image, _) = reyes::render::render(desc, aovs, Some(2), &|_, _| {}).unwrap();
        assert_eq!(image.aov_stride, 3);
        image.aov
    };
    for sides in [Sides::DoubleOutwards, Sides::DoubleInwards] {
        let stills: Vec<Vec<f32>> = (0..=8)
            .map(|k| normals(&orbited_sphere(turn, Some(k as f32 / 8.0), sides)))
            .collect();
        let blurred = normals(&orbited_sphere(turn, None, sides));
        let w = |k: usize| if k == 0 || k == 8 { 0.5 } else { 1.0 };
        let mean = |i: usize| (0..=8).map(|k| w(k) * stills[k][i]).sum::<f32>() / 8.0;
        let values = blurred.len();
        let error: f32 = (0..values).map(|i| (blurred[i] - mean(i)).abs()).sum();
        let level: f32 = (0..values).map(|i| mean(i).abs()).sum();
        assert!(
            error < 0.015 * level,
            "{sides:?}: summed normal error {error} against a summed level {level}"
        );
    }
}
