//! Displacement end to end: a sphere displaced by a constant grows its silhouette by exactly the
//! displacement, in object units, and its seams stay closed.

mod common;

use common::{alpha_sum, camera_at_origin, object, options, render, white_scene};
use glam::{Mat4, Vec3};
use reyes::importers::scene::{DisplacementDesc, Primitive, Projection};

/// A UV sphere of radius 1 as a polygon mesh of quads (triangles at the poles), with the
/// radial unit normals as vertex normals, so displacement moves every vertex radially.
fn sphere(segments: u32, rings: u32) -> Primitive {
    let mut points = Vec::new();
    for j in 0..=rings {
        let theta = std::f32::consts::PI * j as f32 / rings as f32;
        for i in 0..segments {
            let phi = 2.0 * std::f32::consts::PI * i as f32 / segments as f32;
            points.push(Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            ));
        }
    }
    let at = |i: u32, j: u32| j * segments + i % segments;
    let (mut counts, mut indices) = (Vec::new(), Vec::new());
    for j in 0..rings {
        for i in 0..segments {
            counts.push(4);
            indices.extend_from_slice(&[at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)]);
        }
    }
    let normals = points.clone();
    Primitive::PolygonMesh {
        points,
        face_vertex_counts: counts,
        face_vertex_indices: indices,
        normals: Some(normals),
        st: None,
        st_indices: None,
        st1: None,
        colors: None,
    }
}

/// The silhouette's radius in pixels (from its covered area) of the unit sphere placed at
/// `scale`, displaced by `amount` object units, under an orthographic camera of 40 px per
/// world unit.
fn silhouette_radius(scale: f32, amount: Option<f32>) -> (f64, u64) {
    let mut desc = white_scene(
        options(200, 200, 4, 1.0),
        camera_at_origin(Projection::Orthographic { ymag: 2.5 }, 0.1, 100.0),
        vec![object(
            "ball",
            0,
            Mat4::from_translation(Vec3::new(0.0, 0.0, -10.0))
                * Mat4::from_scale(Vec3::splat(scale)),
            sphere(96, 48),
        )],
    );
    desc.materials[0].displacement = amount.map(|a| DisplacementDesc {
        amount: a,
        texture: None,
        scale: 1.0,
        offset: 0.0,
        bound: a.abs(),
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
    let (flat, _) = silhouette_radius(1.0, None);
    assert!((flat - 40.0).abs() < 0.3, "undisplaced radius {flat} px");
    // 0.25 object units out: radius 1.25, 50 px.
    let (grown, exceeded) = silhouette_radius(1.0, Some(0.25));
    assert_eq!(exceeded, 0, "the declared bound was enough");
    assert!((grown - 50.0).abs() < 0.3, "displaced radius {grown} px");
    // Inwards works too: radius 0.75, 30 px.
    let (shrunk, _) = silhouette_radius(1.0, Some(-0.25));
    assert!((shrunk - 30.0).abs() < 0.3, "radius {shrunk} px");
    // Object units: on a sphere scaled by 1.5 the same amount moves 0.375 world units, so the
    // radius is 1.5 + 0.375 = 1.875 units, 75 px.
    let (scaled, _) = silhouette_radius(1.5, Some(0.25));
    assert!((scaled - 75.0).abs() < 0.4, "scaled radius {scaled} px");
}
