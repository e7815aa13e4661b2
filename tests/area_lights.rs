//! Area lights in whole renders: a rect light lights the floor below it as the analytic form
//! factor says (in Blender's watts as Cycles renders them), and its soft shadow at the default
//! `light_samples` lies within a measured noise bound of the converged shadow.

mod common;

use std::f32::consts::PI;

use common::*;
use glam::{Mat4, Vec3};
use reyes::film::Image;
use reyes_scene::{Light, Material, MaterialModel, Projection, SceneDescription};

/// Pixels per metre of the top view.
const PX_PER_M: f32 = 40.0;
const WIDTH: u32 = 160;
const HEIGHT: u32 = 96;
/// The rect light: 2 × 2 m, 100 W, 4 m above the origin, facing down.
const POWER_W: f32 = 100.0;
const LIGHT_HEIGHT: f32 = 4.0;

/// A white matte wall (the "floor", 10 m in front of an orthographic camera at the origin
/// looking down −Z, image right = +X, `PX_PER_M` pixels per metre), an occluder covering
/// x < 0 one metre in front of it, and the rect light `LIGHT_HEIGHT` in front of it facing it,
/// at `light_samples`.
fn scene(light_samples: u32) -> SceneDescription {
    let mut options = options(WIDTH, HEIGHT, 4, 1.0);
    options.light_samples = light_samples;
    let camera = camera_at_origin(
        Projection::Orthographic {
            ymag: HEIGHT as f32 / (2.0 * PX_PER_M),
        },
        0.1,
        100.0,
    );
    let matte = Material::new("white", MaterialModel::Matte { color: Vec3::ONE });
    let at = |z: f32| Mat4::from_translation(Vec3::new(0.0, 0.0, z));
    SceneDescription {
        options,
        camera,
        lights: vec![Light::Rect {
            // Emitting towards its −Z: the wall.
            transform: at(-10.0 + LIGHT_HEIGHT),
            width: 2.0,
            height: 2.0,
            power_w: POWER_W,
            color: Vec3::ONE,
            shadows: true,
        }],
        materials: vec![matte],
        objects: vec![
            object("floor", 0, at(-10.0), rect(-4.0, -4.0, 4.0, 4.0)),
            object("occluder", 0, at(-9.0), rect(-4.0, -4.0, 0.0, 4.0)),
        ],
    }
}

/// The pixel column of ground position `x` metres.
fn column(x: f32) -> usize {
    (WIDTH as f32 / 2.0 + x * PX_PER_M) as usize
}

fn red(image: &Image, x: usize, y: usize) -> f32 {
    image.rgba[y * image.width + x][0]
}

/// Form factor from a point to a parallel `a` × `b` rectangle with a corner straight above
/// it, the sides in units of the height.
fn corner_form_factor(a: f32, b: f32) -> f32 {
    let (sa, sb) = ((1.0 + a * a).sqrt(), (1.0 + b * b).sqrt());
    (a / sa * (b / sa).atan() + b / sb * (a / sb).atan()) / (2.0 * PI)
}

#[test]
fn a_rect_light_lights_the_floor_as_its_form_factor_says() {
    let (image, _) = render(&scene(16), 2);
    // At x = 1 m, fully lit: the light spans 2 m on one side and 1 m either way along z, so
    // two corner rectangles of 2 × 1 m at 4 m. Radiance P / (πA), E = π L F, a white Lambert
    // floor shows E / π.
    let f = 2.0 * corner_form_factor(2.0 / LIGHT_HEIGHT, 1.0 / LIGHT_HEIGHT);
    let expected = POWER_W / (PI * 4.0) * f;
    let y = HEIGHT as usize / 2;
    let got: f32 = (y - 4..y + 4)
        .map(|y| red(&image, column(1.0), y))
        .sum::<f32>()
        / 8.0;
    assert!((got / expected - 1.0).abs() < 0.01, "{got} vs {expected}");
    // In the penumbra, at x in (0, 1/3) m, the occluder's edge (1 m up) hides the light's part
    // beyond −3x: what is seen spans −4x to 1 − x of the point along x, and 1 m either way
    // along z.
    for x in [0.06, 0.16, 0.26] {
        let c = column(x);
        let centre = (c as f32 + 0.5 - WIDTH as f32 / 2.0) / PX_PER_M;
        let f = 2.0
            * (corner_form_factor(4.0 * centre / LIGHT_HEIGHT, 1.0 / LIGHT_HEIGHT)
                + corner_form_factor((1.0 - centre) / LIGHT_HEIGHT, 1.0 / LIGHT_HEIGHT));
        let expected = POWER_W / (PI * 4.0) * f;
        let got: f32 = (y - 4..y + 4).map(|y| red(&image, c, y)).sum::<f32>() / 8.0;
        assert!(
            (got / expected - 1.0).abs() < 0.02,
            "x = {centre}: {got} vs {expected}"
        );
    }
}

#[test]
fn soft_shadow_noise_stays_below_its_measured_bound() {
    // The penumbra of the occluder's edge spans x in [−1/3, 1/3] m (the light's 2 m seen past
    // an edge 1 m up from 4 m); the camera sees its lit half, beyond the occluder. The
    // render at the default samples against a converged one at 1024.
    let (ours, _) = render(&scene(reyes_scene::Options::default().light_samples), 2);
    let (converged, _) = render(&scene(1024), 2);
    let lit = red(&converged, column(1.5), HEIGHT as usize / 2);
    let (x0, x1) = (column(0.0) + 2, column(1.0 / 3.0));
    let mut squared = 0.0f64;
    let mut n = 0;
    for y in 8..HEIGHT as usize - 8 {
        for x in x0..=x1 {
            let d = (red(&ours, x, y) - red(&converged, x, y)) / lit;
            squared += f64::from(d * d);
            n += 1;
        }
    }
    let rms = (squared / n as f64).sqrt();
    println!("penumbra noise: RMS {rms:.5} of the lit floor");
    // Measured: 0.0057 with the penumbra refinement, 0.0149 without it (16 samples a point).
    assert!(rms < 0.008, "penumbra noise RMS {rms} of the lit floor");
}
