//! Hidden surfaces cost no dicing: a primitive whose bound lies wholly behind opaque surfaces
//! already sampled in every bucket it touches is never diced, and the image is the one the
//! visible surfaces alone make; also when it moves over the shutter and is seen through a
//! lens. A diced grid whose own bound is hidden (tighter than its primitive's) is not shaded,
//! moving or not.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use reyes::stats::Stats;
use reyes_scene::{Basis, Object, Primitive, Projection, SceneDescription, TimeSample};

/// A white wall 3 m in front of a perspective camera at the origin, `wall_half_width` either
/// side of its axis (8 m fills the view), and, when `with_sphere`, a sphere of radius 1 m at
/// 6 m, half a metre right of the axis: wholly behind a full wall, partly past a narrow one.
fn scene(with_sphere: bool, wall_half_width: f32) -> SceneDescription {
    let at = |x: f32, z: f32| Mat4::from_translation(Vec3::new(x, 0.0, z));
    let mut objects: Vec<Object> = vec![object(
        "wall",
        0,
        at(0.0, -3.0),
        rect(-wall_half_width, -4.0, wall_half_width, 4.0),
    )];
    if with_sphere {
        objects.push(object("sphere", 0, at(0.5, -6.0), uv_sphere(1.0, 12, 24)));
    }
    white_scene(
        options(96, 64, 2, 1.0),
        camera_at_origin(Projection::Perspective { yfov_deg: 60.0 }, 0.1, 100.0),
        objects,
    )
}

/// Grids the render decided to dice, whether or not it then diced them.
fn grids_decided(stats: &Stats) -> u64 {
    stats.grids + stats.grids_hidden_undiced
}

#[test]
fn a_sphere_behind_a_wall_is_never_diced() {
    let (wall, wall_stats) = render(&scene(false, 8.0), 2);
    let (both, stats) = render(&scene(true, 8.0), 2);
    // The sphere alone, without the wall, makes this many grids (its own back half hides
    // some of them, so count those decided, diced or not).
    let mut sphere_only = scene(true, 8.0);
    sphere_only.objects.remove(0);
    let (_, sphere_stats) = render(&sphere_only, 2);
    let sphere_grids = grids_decided(&sphere_stats);
    assert!(sphere_grids > 4, "the sphere makes {sphere_grids} grids");
    assert_eq!(
        stats.grids, wall_stats.grids,
        "only the wall's grids are diced"
    );
    assert_eq!(stats.grids_hidden_undiced, sphere_grids);
    assert_eq!(stats.micropolygons, wall_stats.micropolygons);
    assert_eq!(stats.grids_hidden_unshaded, 0);
    assert_eq!(both.rgba, wall.rgba, "the hidden sphere changes no pixel");
}

#[test]
fn a_sphere_partly_behind_a_wall_is_diced_where_seen() {
    // The wall covers x < 0.5 m at 3 m; the sphere at x = 0.5 m, 6 m away, shows its right
    // part past the wall's edge: its grids there are diced and shaded, those behind are not.
    let (image, stats) = render(&scene(true, 0.25), 2);
    let mut sphere_only = scene(true, 0.25);
    sphere_only.objects.remove(0);
    let (_, sphere_stats) = render(&sphere_only, 2);
    assert!(stats.grids_hidden_undiced > sphere_stats.grids_hidden_undiced);
    // Every grid is decided alike with or without the wall: the wall adds its own.
    let (_, wall_stats) = render(&scene(false, 0.25), 2);
    assert_eq!(
        grids_decided(&stats),
        grids_decided(&sphere_stats) + grids_decided(&wall_stats)
    );
    // The sphere's part right of the wall is drawn: the image's right half holds more than
    // the wall.
    let covered = alpha_sum(&image);
    assert!(covered > alpha_sum(&render(&scene(false, 0.25), 2).0) + 50.0);
}

/// The blurred form of [`scene`]: a one-second shutter, an f/2 lens focused at 4 m, and the
/// second object (if any) moving half a metre right over the shutter at 6 m.
fn blurred(with_sphere: bool) -> SceneDescription {
    let mut desc = scene(with_sphere, 8.0);
    desc.camera.shutter = [0.0, 1.0];
    desc.camera.fstop = Some(2.0);
    desc.camera.focus_distance = Some(4.0);
    desc.camera.focal_length_mm = Some(50.0);
    if let Some(sphere) = desc.objects.get_mut(1) {
        // Half a metre across the shutter, still behind the wall.
        let key = |time: f32, x: f32| TimeSample {
            time,
            value: Mat4::from_translation(Vec3::new(x, 0.0, -6.0)),
        };
        sphere.object_to_world = vec![key(0.0, 0.25), key(1.0, 0.75)];
    }
    desc
}

#[test]
fn a_moving_sphere_behind_a_wall_seen_through_a_lens_is_never_diced() {
    let (wall, wall_stats) = render(&blurred(false), 2);
    let (both, stats) = render(&blurred(true), 2);
    assert!(stats.moving_grids > 0, "sampled in time and on the lens");
    assert_eq!(
        stats.grids, wall_stats.grids,
        "only the wall's grids are diced"
    );
    assert!(
        stats.grids_hidden_undiced > 4,
        "{}",
        stats.grids_hidden_undiced
    );
    assert_eq!(stats.micropolygons, wall_stats.micropolygons);
    assert_eq!(both.rgba, wall.rgba, "the hidden sphere changes no pixel");
}

/// A 2 m square Bezier patch whose four inner control points stand 4 m to its right: its hull
/// reaches 4.3 m right of its middle, the surface itself only 2.4 m.
fn bulge() -> Primitive {
    let mut points = Vec::new();
    for j in 0..4 {
        for i in 0..4 {
            let inner = (1..3).contains(&i) && (1..3).contains(&j);
            let x = i as f32 * 2.0 / 3.0 - 1.0 + if inner { 4.0 } else { 0.0 };
            points.push(Vec3::new(x, j as f32 * 2.0 / 3.0 - 1.0, 0.0));
        }
    }
    Primitive::BicubicPatches {
        u_basis: Basis::Bezier,
        v_basis: Basis::Bezier,
        points,
    }
}

#[test]
fn a_moving_grid_whose_own_bound_is_hidden_is_diced_but_never_shaded() {
    // The wall at 3 m reaches 1.95 m right of the axis: in view, 0.65 m right per metre of
    // depth. The patch at 6 m moves from 0.25 to 0.75 m right: its surface reaches at most
    // (2.4 + 0.75) / 6 = 0.52 m per metre, behind the wall; its hull (4.3 + 0.25) / 6 = 0.76,
    // past the wall's edge.
    let with_bulge = |bulge_too: bool| {
        let mut desc = blurred(true);
        desc.objects[0].primitive = rect(-8.0, -4.0, 1.95, 4.0);
        if bulge_too {
            desc.objects[1].primitive = bulge();
        } else {
            desc.objects.pop();
        }
        // Coarse enough for the patch to be one grid, never split towards its surface.
        desc.options.shading_rate = 16.0;
        desc
    };
    let mut bulge_only = with_bulge(true);
    bulge_only.objects.remove(0);
    assert!(
        alpha_sum(&render(&bulge_only, 2).0) > 100.0,
        "the patch is in view"
    );
    let (wall, wall_stats) = render(&with_bulge(false), 2);
    let (both, stats) = render(&with_bulge(true), 2);
    assert!(stats.moving_grids > 0, "sampled in time and on the lens");
    assert_eq!(stats.grids, wall_stats.grids + 1, "the patch is diced");
    assert_eq!(stats.grids_hidden_unshaded, 1, "and not shaded");
    assert_eq!(stats.micropolygons, wall_stats.micropolygons);
    assert_eq!(both.rgba, wall.rgba, "the hidden patch changes no pixel");
}
