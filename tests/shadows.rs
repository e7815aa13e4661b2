//! Ray-traced shadows and the lights that cast them, checked against geometry: where a hard
//! shadow edge falls, how wide an area light's penumbra is, how much a half-transparent
//! occluder lets through, and the white furnace (a white Lambert sphere under a uniform dome
//! has radiance 1 everywhere).

mod common;

use std::f32::consts::PI;

use common::*;
use glam::{Mat4, Vec3};
use reyes::film::Image;
use reyes_scene::{
    Camera, Light, Material, MaterialModel, Primitive, Projection, SceneDescription,
};

/// Pixels per metre of the top view.
const PX_PER_M: f32 = 50.0;
const WIDTH: u32 = 200;
const HEIGHT: u32 = 120;

/// An orthographic camera 10 m above the origin looking straight down, image right = +X,
/// `PX_PER_M` pixels per metre.
fn top_view() -> Camera {
    top_down(HEIGHT as f32 / (2.0 * PX_PER_M))
}

fn matte(name: &str, opacity: f32) -> Material {
    Material {
        opacity: Vec3::splat(opacity),
        ..Material::new(name, MaterialModel::Matte { color: Vec3::ONE })
    }
}

/// A horizontal rectangle [x0, x1] × [z0, z1] at height `y`, as one bilinear patch.
fn slab(x0: f32, x1: f32, z0: f32, z1: f32, y: f32) -> Primitive {
    Primitive::BilinearPatches {
        points: vec![
            Vec3::new(x0, y, z0),
            Vec3::new(x1, y, z0),
            Vec3::new(x0, y, z1),
            Vec3::new(x1, y, z1),
        ],
    }
}

/// The ground (material 0) with an occluder (material 1) covering x < 0.5 at height 1, lit by
/// `light` from above.
fn shadow_scene(light: Light, occluder_opacity: f32) -> SceneDescription {
    let mut options = options(WIDTH, HEIGHT, 4, 1.0);
    options.light_samples = 64;
    SceneDescription {
        options,
        camera: top_view(),
        lights: vec![light],
        materials: vec![matte("ground", 1.0), matte("occluder", occluder_opacity)],
        objects: vec![
            object("ground", 0, Mat4::IDENTITY, slab(-4.0, 4.0, -4.0, 4.0, 0.0)),
            object(
                "occluder",
                1,
                Mat4::IDENTITY,
                slab(-4.0, 0.5, -4.0, 4.0, 1.0),
            ),
        ],
    }
}

const LIGHT_AT: Vec3 = Vec3::new(0.0, 4.0, 0.0);
const POWER_W: f32 = 400.0;

fn point_light(radius: f32) -> Light {
    Light::Point {
        position: LIGHT_AT,
        power_w: POWER_W,
        color: Vec3::ONE,
        radius,
        shadows: true,
    }
}

/// Radiance of the white ground at `x` (on the middle row) lit by the unshadowed point light:
/// E cos θ / π with E = (P / 4π) / d².
fn lit_ground(x: f32) -> f32 {
    let to_light = LIGHT_AT - Vec3::new(x, 0.0, 0.0);
    let d2 = to_light.length_squared();
    let cos = to_light.y / d2.sqrt();
    POWER_W / (4.0 * PI) / d2 * cos / PI
}

/// World x of the centre of pixel column `i`.
fn column_x(i: usize) -> f32 {
    (i as f32 + 0.5 - WIDTH as f32 / 2.0) / PX_PER_M
}

/// Red of the middle row, pixel column `i`, as a fraction of the unshadowed ground there.
fn lit_fraction(frame: &Image, i: usize) -> f32 {
    let row = frame.height / 2;
    frame.rgba[row * frame.width + i][0] / lit_ground(column_x(i))
}

/// Raster column of world x.
fn raster_x(x: f32) -> f32 {
    WIDTH as f32 / 2.0 + x * PX_PER_M
}

#[test]
fn hard_shadow_edge_falls_where_the_geometry_puts_it() {
    let (frame, stats) = render(&shadow_scene(point_light(0.0), 1.0), 2);
    assert!(
        stats.shadow_rays > 0 && stats.bvh_triangles == 4,
        "{stats:?}"
    );
    // The occluder's edge at x = 0.5, 1 m up, seen from the light 4 m up, falls at x = 2/3.
    let edge = raster_x(0.5 * 4.0 / 3.0);
    let first = raster_x(0.5).ceil() as usize + 1;
    let lit = (first..WIDTH as usize)
        .find(|&i| lit_fraction(&frame, i) > 0.5)
        .expect("the ground is lit somewhere");
    let centre = lit as f32 + 0.5;
    assert!(
        (centre - edge).abs() <= 1.0,
        "first lit pixel centred at {centre}, edge at {edge}"
    );
    // Fully dark inside, fully lit outside (no acne on the ground, no light leaking).
    for i in first..(edge - 1.5) as usize {
        assert!(lit_fraction(&frame, i) < 0.01, "column {i} not in shadow");
    }
    for i in (edge + 1.5) as usize..WIDTH as usize - 2 {
        let f = lit_fraction(&frame, i);
        assert!((f - 1.0).abs() < 0.01, "column {i} lit at {f}");
    }
}

#[test]
fn sphere_light_casts_a_penumbra_as_wide_as_the_geometry_says() {
    let r = 0.3;
    let (frame, _) = render(&shadow_scene(point_light(r), 1.0), 2);
    // A ground point at x sees the light's centre through the occluder's edge at x_l = 2 − 3x:
    // the light is wholly hidden for x ≤ (2 − r)/3 and wholly visible for x ≥ (2 + r)/3.
    let umbra = raster_x((2.0 - r) / 3.0);
    let lit = raster_x((2.0 + r) / 3.0);
    for i in (raster_x(0.5) as usize + 2)..(umbra - 1.0) as usize {
        assert!(
            lit_fraction(&frame, i) < 0.01,
            "column {i} not in the umbra"
        );
    }
    for i in (lit + 1.0) as usize..WIDTH as usize - 2 {
        let f = lit_fraction(&frame, i);
        assert!((f - 1.0).abs() < 0.02, "column {i} lit at {f}");
    }
    // Across the penumbra the light grows steadily, half way in the middle.
    let mid = lit_fraction(&frame, ((umbra + lit) / 2.0) as usize);
    assert!((0.3..0.7).contains(&mid), "penumbra middle at {mid}");
    let mut last = 0.0;
    for i in umbra as usize..lit as usize {
        let f = lit_fraction(&frame, i);
        assert!(
            f >= last - 0.05,
            "penumbra not monotonic at {i}: {f} after {last}"
        );
        last = f;
    }
}

#[test]
fn a_half_transparent_occluder_lets_half_the_light_through() {
    let (frame, _) = render(&shadow_scene(point_light(0.0), 0.5), 2);
    let edge = raster_x(0.5 * 4.0 / 3.0);
    for i in (raster_x(0.5) as usize + 2)..(edge - 1.5) as usize {
        let f = lit_fraction(&frame, i);
        assert!((f - 0.5).abs() < 0.01, "column {i} transmits {f}");
    }
}

#[test]
fn lights_without_shadows_shine_through() {
    let mut light = point_light(0.0);
    if let Light::Point { shadows, .. } = &mut light {
        *shadows = false;
    }
    let (frame, stats) = render(&shadow_scene(light, 1.0), 2);
    assert_eq!(stats.shadow_rays, 0);
    assert_eq!(
        stats.bvh_triangles, 0,
        "no BVH is built when nothing casts shadows"
    );
    let i = raster_x(0.6) as usize;
    assert!((lit_fraction(&frame, i) - 1.0).abs() < 0.01);
}

fn dome(strength: f32) -> Light {
    Light::Dome {
        color: Vec3::ONE,
        strength,
        texture: None,
        transform: Mat4::IDENTITY,
        shadows: true,
    }
}

#[test]
fn white_furnace_a_white_lambert_sphere_under_a_uniform_dome_is_one() {
    let mut options = options(160, 120, 2, 1.0);
    options.light_samples = 16;
    let desc = SceneDescription {
        options,
        camera: look_at(
            Projection::Perspective { yfov_deg: 30.0 },
            Vec3::new(0.0, 1.0, 6.0),
            Vec3::ZERO,
            0.1,
            100.0,
        ),
        lights: vec![dome(1.0)],
        materials: vec![matte("white", 1.0)],
        objects: vec![object(
            "sphere",
            0,
            Mat4::IDENTITY,
            common::uv_sphere(1.0, 24, 48),
        )],
    };
    let (frame, stats) = render(&desc, 2);
    assert!(stats.shadow_rays > 0);
    let inside: Vec<f32> = frame
        .rgba
        .iter()
        .filter(|p| p[3] > 0.999)
        .map(|p| p[0] / p[3])
        .collect();
    assert!(
        inside.len() > 2000,
        "the sphere covers {} pixels",
        inside.len()
    );
    let mean = inside.iter().sum::<f32>() / inside.len() as f32;
    assert!((mean - 1.0).abs() < 0.01, "mean radiance {mean}");
    let worst = inside.iter().fold(0.0f32, |m, v| m.max((v - 1.0).abs()));
    assert!(worst < 0.05, "a pixel is {worst} off 1");
}

#[test]
fn a_sphere_on_the_ground_occludes_the_dome_near_its_contact() {
    let mut options = options(WIDTH, HEIGHT, 2, 1.0);
    options.light_samples = 32;
    let desc = SceneDescription {
        options,
        camera: top_view(),
        lights: vec![dome(2.0)],
        materials: vec![matte("white", 1.0)],
        objects: vec![
            object("ground", 0, Mat4::IDENTITY, slab(-4.0, 4.0, -4.0, 4.0, 0.0)),
            object(
                "ball",
                0,
                Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0)),
                common::uv_sphere(0.5, 16, 32),
            ),
        ],
    };
    let (frame, _) = render(&desc, 2);
    let row = frame.height / 2;
    let at = |x: f32| frame.rgba[row * frame.width + raster_x(x) as usize][0];
    // Far from the ball the ground sees the whole sky but for the ball's small solid angle.
    let far = at(1.9);
    assert!((far - 2.0).abs() < 0.06, "open ground {far}");
    // Just beside the contact the ball hides a large part of the sky.
    let near = at(0.55);
    assert!(
        near < 0.8 * far,
        "no occlusion beside the ball: {near} vs {far}"
    );
    // Ambient occlusion falls off with distance from the ball.
    assert!(at(0.55) < at(0.8) && at(0.8) < at(1.3), "not monotonic");
}

/// The ground seen from above under a dome with lat-long image `texture` turned by `transform`.
fn dome_over_ground(texture: &std::path::Path, transform: Mat4) -> SceneDescription {
    let mut options = options(40, 30, 1, 4.0);
    options.light_samples = 64;
    SceneDescription {
        options,
        camera: top_view(),
        lights: vec![Light::Dome {
            color: Vec3::ONE,
            strength: 2.0,
            texture: Some(texture.to_path_buf()),
            transform,
            shadows: true,
        }],
        materials: vec![matte("ground", 1.0)],
        objects: vec![object(
            "ground",
            0,
            Mat4::IDENTITY,
            slab(-4.0, 4.0, -4.0, 4.0, 0.0),
        )],
    }
}

#[test]
fn dome_texture_is_mapped_lat_long_with_up_at_the_top_and_turns_with_its_transform() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sky.exr");
    // Upper half of the image white, lower half black.
    let (w, h) = (64usize, 32usize);
    exr::prelude::write_rgba_file(&path, w, h, |_x, y| {
        let v = if y < h / 2 { 1.0f32 } else { 0.0 };
        (v, v, v, 1.0f32)
    })
    .unwrap();
    let mean_red =
        |frame: &Image| frame.rgba.iter().map(|p| p[0]).sum::<f32>() / frame.rgba.len() as f32;
    let (up, _) = render(&dome_over_ground(&path, Mat4::IDENTITY), 2);
    let sky = mean_red(&up);
    assert!((sky - 2.0).abs() < 0.04, "ground under a white sky: {sky}");
    let (down, _) = render(&dome_over_ground(&path, Mat4::from_rotation_z(PI)), 2);
    let dark = mean_red(&down);
    assert!(dark < 0.04, "ground under the turned (black) sky: {dark}");
}

#[test]
fn a_missing_dome_texture_is_an_error_naming_it() {
    let desc = dome_over_ground(std::path::Path::new("/nonexistent/sky.exr"), Mat4::IDENTITY);
    let e = reyes::render::render(
        &desc,
        reyes::hiding::Aovs { normal: false },
        Some(1),
        &|_, _| {},
    )
    .expect_err("the texture does not exist");
    let msg = e.to_string();
    assert!(
        msg.contains("lights[0]") && msg.contains("/nonexistent/sky.exr"),
        "{msg}"
    );
}
