//! Vertex colours' alpha (glTF's `COLOR_0` alpha): it multiplies a blended material's opacity,
//! enters a masked material's cutoff test and is ignored by an opaque one, in the image and in
//! the shadows the surface casts.

mod common;

use common::{camera_at_origin, constant, object, options, render};
use glam::{Mat4, Vec3, Vec4};
use reyes::film::Image;
use reyes_scene::{
    AlphaMode, Light, Material, MaterialModel, Primitive, Projection, SceneDescription,
};
use std::f32::consts::FRAC_PI_2;

/// A quad from (`x0`, `y0`) to (`x1`, `y1`) at z = 0 facing +Z ([`common::rect`]), white, its
/// vertex alpha 0 along x = `x0` rising linearly to 1 along x = `x1`.
fn alpha_ramp(x0: f32, y0: f32, x1: f32, y1: f32) -> Primitive {
    let mut quad = common::rect(x0, y0, x1, y1);
    if let Primitive::PolygonMesh { colors, .. } = &mut quad {
        let alpha = [0.0, 1.0, 1.0, 0.0];
        *colors = Some(alpha.map(|a| Vec4::new(1.0, 1.0, 1.0, a)).to_vec());
    }
    quad
}

fn with_mode(mut m: Material, mode: AlphaMode) -> Material {
    m.alpha_mode = mode;
    m
}

fn pixel(image: &Image, x: usize, y: usize) -> [f32; 4] {
    image.rgba[y * image.width + x]
}

const WIDTH: u32 = 80;
/// Pixels per metre of the front view (80 × 40 pixels over 8 × 4 m).
const FRONT_PX_PER_M: f32 = 10.0;

/// The ramp over the whole frame at depth 2 in front of an opaque blue plane at depth 3, seen
/// by an orthographic camera looking down −Z; the ramp's material is white with `mode`.
fn front_scene(mode: AlphaMode) -> SceneDescription {
    let ramp = alpha_ramp(-4.0, -2.0, 4.0, 2.0);
    let back = common::rect(-5.0, -3.0, 5.0, 3.0);
    let at = |z: f32| Mat4::from_translation(Vec3::new(0.0, 0.0, -z));
    SceneDescription {
        options: options(WIDTH, 40, 4, 1.0),
        camera: camera_at_origin(Projection::Orthographic { ymag: 2.0 }, 0.1, 100.0),
        lights: Vec::new(),
        materials: vec![
            with_mode(constant("ramp", Vec3::ONE), mode),
            constant("blue", Vec3::Z),
        ],
        objects: vec![
            object("ramp", 0, at(2.0), ramp),
            object("back", 1, at(3.0), back),
        ],
    }
}

/// The ramp's vertex alpha at the centre of pixel column `i` of the front view.
fn front_alpha(i: usize) -> f32 {
    let x = (i as f32 + 0.5 - WIDTH as f32 / 2.0) / FRONT_PX_PER_M;
    (x + 4.0) / 8.0
}

#[test]
fn vertex_alpha_blends_the_analytic_gradient_over_the_background() {
    let (image, _) = render(&front_scene(AlphaMode::Blend), 2);
    // White at opacity a over blue: (a, a, 1), alpha 1.
    for i in 0..WIDTH as usize {
        let a = front_alpha(i);
        let got = pixel(&image, i, 20);
        let want = [a, a, 1.0, 1.0];
        for c in 0..4 {
            assert!(
                (got[c] - want[c]).abs() < 0.01,
                "column {i}: {got:?}, want {want:?}"
            );
        }
    }
}

#[test]
fn vertex_alpha_enters_the_mask_cutoff_and_opaque_ignores_it() {
    let (masked, _) = render(&front_scene(AlphaMode::Mask), 2);
    let (opaque, _) = render(&front_scene(AlphaMode::Opaque), 2);
    for i in 0..WIDTH as usize {
        let a = front_alpha(i);
        // The cutoff (0.5, glTF's default) at x = 0: blue left of it, white right of it.
        if (a - 0.5).abs() > 0.02 {
            let want = if a > 0.5 { 1.0 } else { 0.0 };
            let got = pixel(&masked, i, 20);
            assert!((got[0] - want).abs() < 1e-3, "mask column {i}: {got:?}");
        }
        let got = pixel(&opaque, i, 20);
        assert!(
            (got[0] - 1.0).abs() < 1e-3 && (got[2] - 1.0).abs() < 1e-3,
            "opaque column {i}: {got:?}"
        );
    }
}

/// Pixels per metre of the top view.
const TOP_PX_PER_M: f32 = 50.0;
const TOP_WIDTH: u32 = 200;
const TOP_HEIGHT: u32 = 120;
/// Height of the occluding ramp, and the distant light's horizontal travel per metre down.
const RAMP_Y: f32 = 1.0;
const LIGHT_RUN: f32 = 2.0;

/// The white ground seen from straight above (image right = +X), lit by a distant light
/// travelling (`LIGHT_RUN`, −1, 0); with `ramp`, a white ramp of `mode` at height `RAMP_Y`
/// over x ∈ [−3.5, −1.5], alpha 0 to 1 along x, whose shadow falls `LIGHT_RUN` m to the right,
/// on ground the camera sees.
fn shadow_scene(ramp: Option<AlphaMode>) -> SceneDescription {
    let camera = common::top_down(TOP_HEIGHT as f32 / (2.0 * TOP_PX_PER_M));
    let matte = || Material::new("matte", MaterialModel::Matte { color: Vec3::ONE });
    // Quads in the x-y plane laid flat, facing up: (x, y) → (x, height, −y).
    let flat =
        |height: f32| Mat4::from_translation(height * Vec3::Y) * Mat4::from_rotation_x(-FRAC_PI_2);
    let ground = common::rect(-4.0, -4.0, 4.0, 4.0);
    let mut objects = vec![object("ground", 0, flat(0.0), ground)];
    let mut materials = vec![matte()];
    if let Some(mode) = ramp {
        let prim = alpha_ramp(-3.5, -4.0, -1.5, 4.0);
        objects.push(object("ramp", 1, flat(RAMP_Y), prim));
        materials.push(with_mode(matte(), mode));
    }
    let mut options = options(TOP_WIDTH, TOP_HEIGHT, 4, 1.0);
    options.light_samples = 1;
    SceneDescription {
        options,
        camera,
        lights: vec![Light::Distant {
            direction: Vec3::new(LIGHT_RUN, -1.0, 0.0),
            irradiance: 3.0,
            color: Vec3::ONE,
            shadows: true,
        }],
        materials,
        objects,
    }
}

#[test]
fn the_shadow_of_vertex_alpha_follows_it() {
    let (lit, _) = render(&shadow_scene(None), 2);
    let (blend, stats) = render(&shadow_scene(Some(AlphaMode::Blend)), 2);
    let (opaque, _) = render(&shadow_scene(Some(AlphaMode::Opaque)), 2);
    assert!(stats.shadow_rays > 0, "{stats:?}");
    let row = TOP_HEIGHT as usize / 2;
    let mut checked = 0;
    for i in 0..TOP_WIDTH as usize {
        let x = (i as f32 + 0.5 - TOP_WIDTH as f32 / 2.0) / TOP_PX_PER_M;
        // Ground point x sees the light past the ramp at x − LIGHT_RUN · RAMP_Y, where its
        // alpha is (x − 2 + 3.5) / 2: the light let through is 1 − that.
        let ramp_x = x - LIGHT_RUN * RAMP_Y;
        if !(-3.4..=-1.6).contains(&ramp_x) {
            continue;
        }
        let unshadowed = pixel(&lit, i, row)[0];
        assert!(unshadowed > 0.1, "column {i} is lit: {unshadowed}");
        let through = pixel(&blend, i, row)[0] / unshadowed;
        let want = 1.0 - (ramp_x + 3.5) / 2.0;
        assert!(
            (through - want).abs() < 0.02,
            "column {i} (x {x}): {through} of the light, want {want}"
        );
        // An opaque ramp ignores its vertex alpha: a solid shadow.
        let solid = pixel(&opaque, i, row)[0] / unshadowed;
        assert!(solid < 1e-3, "opaque column {i}: {solid}");
        checked += 1;
    }
    assert!(checked > 80, "{checked} columns checked");
}
