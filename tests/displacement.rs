//! Displacement end to end: a sphere displaced by a constant grows its silhouette by exactly the
//! displacement, in object units, and its seams stay closed.

mod common;

use common::{alpha_sum, camera_at_origin, object, options, render, white_scene};
use glam::{Mat4, Vec3};
use reyes_scene::{DisplacementDesc, Projection};

/// The silhouette's radius in pixels (from its covered area) of the unit sphere placed at
/// `scale`, displaced by `amount` object units with a bound of `bound` (`None`: `amount`'s
/// size), under an orthographic camera of 40 px per world unit.
fn silhouette_radius(scale: f32, amount: Option<f32>, bound: Option<f32>) -> (f64, u64) {
    let mut desc = white_scene(
        options(200, 200, 4, 1.0),
        camera_at_origin(Projection::Orthographic { ymag: 2.5 }, 0.1, 100.0),
        vec![object(
            "ball",
            0,
            Mat4::from_translation(Vec3::new(0.0, 0.0, -10.0))
                * Mat4::from_scale(Vec3::splat(scale)),
            common::uv_sphere(1.0, 48, 96),
        )],
    );
    desc.materials[0].displacement = amount.map(|a| DisplacementDesc {
        amount: a,
        texture: None,
        scale: 1.0,
        offset: 0.0,
        bound: bound.unwrap_or(a.abs()),
    });
    let (frame, stats) = render(&desc, 2);
    let area = alpha_sum(&frame);
    (
        (area / std::f64::consts::PI).sqrt(),
        stats.displacement_bound_exceeded,
    )
}

#[test]
fn a_constant_displacement_grows_the_silhouette_by_its_amount() {
    // 200 px over a view 5 units high: 40 px per unit.
    let (flat, _) = silhouette_radius(1.0, None, None);
    assert!((flat - 40.0).abs() < 0.3, "undisplaced radius {flat} px");
    // 0.25 object units out: radius 1.25, 50 px.
    let (grown, exceeded) = silhouette_radius(1.0, Some(0.25), None);
    assert_eq!(exceeded, 0, "the declared bound was enough");
    assert!((grown - 50.0).abs() < 0.3, "displaced radius {grown} px");
    // Inwards works too: radius 0.75, 30 px.
    let (shrunk, _) = silhouette_radius(1.0, Some(-0.25), None);
    assert!((shrunk - 30.0).abs() < 0.3, "radius {shrunk} px");
    // Object units: on a sphere scaled by 1.5 the same amount moves 0.375 world units, so the
    // radius is 1.5 + 0.375 = 1.875 units, 75 px.
    let (scaled, _) = silhouette_radius(1.5, Some(0.25), None);
    assert!((scaled - 75.0).abs() < 0.4, "scaled radius {scaled} px");
}

#[test]
fn a_displacement_past_its_bound_is_clamped_to_the_bound_and_counted() {
    // 0.25 units asked with a bound of 0.1: the sphere grows to radius 1.1, 44 px, the bound
    // that culled and bucketed it, and every grid is counted.
    let (clamped, exceeded) = silhouette_radius(1.0, Some(0.25), Some(0.1));
    assert!(exceeded > 0, "the overshoot is counted");
    assert!((clamped - 44.0).abs() < 0.3, "clamped radius {clamped} px");
}
