//! Determinism: the image depends on the scene and its seed only, not on how the work is cut
//! into buckets or spread over threads, for every pixel filter (filters wider than a pixel
//! make buckets read samples of their neighbours' pixels).

mod common;

use common::render;
use reyes::film::Image;
use reyes_scene::{FilterKind, PixelFilter, SceneDescription};

fn teapot(filter: FilterKind, width: f32) -> SceneDescription {
    let mut desc = common::load(&common::scene_path("teapot.json"));
    desc.options.resolution = [160, 120];
    desc.options.pixel_filter = PixelFilter {
        kind: filter,
        width: [width, width],
    };
    desc
}

fn render_with(desc: &SceneDescription, bucket_size: u32, threads: usize) -> Image {
    let mut desc = desc.clone();
    desc.options.bucket_size = bucket_size;
    render(&desc, threads).0
}

/// A differing pixel: x, y, and its RGBA in both frames.
type Difference = (usize, usize, [f32; 4], [f32; 4]);

/// Pixels whose colour, alpha or depth differ in any bit, with the first few of them.
fn differences(a: &Image, b: &Image) -> (usize, Vec<Difference>) {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let mut n = 0;
    let mut first = Vec::new();
    for k in 0..a.rgba.len() {
        let same_rgba = a.rgba[k]
            .iter()
            .zip(&b.rgba[k])
            .all(|(x, y)| x.to_bits() == y.to_bits());
        let same_depth = a.depth[k].to_bits() == b.depth[k].to_bits();
        if !(same_rgba && same_depth) {
            n += 1;
            if first.len() < 4 {
                first.push((k % a.width, k / a.width, a.rgba[k], b.rgba[k]));
            }
        }
    }
    (n, first)
}

#[test]
fn image_does_not_depend_on_buckets_threads_or_filter_reach() {
    let filters = [
        (FilterKind::Box, 1.0),
        (FilterKind::Gaussian, 2.0),
        (FilterKind::BlackmanHarris, 3.0),
        (FilterKind::Mitchell, 4.0),
    ];
    let mut failures = Vec::new();
    for (kind, width) in filters {
        let mut desc = teapot(kind, width);
        // A background that is not black: pixels no hit reaches must match it exactly however
        // the buckets fall (an empty bucket writes it without filtering).
        desc.options.background = [0.2, 0.3, 0.45];
        let reference = render_with(&desc, 16, 1);
        let covered = reference.rgba.iter().filter(|p| p[3] > 0.0).count();
        assert!(
            covered > 2000,
            "{kind:?} {width}: the teapot covers only {covered} pixels"
        );
        for (bucket_size, threads) in [(64, 1), (16, 2), (64, 2), (7, 2)] {
            let other = render_with(&desc, bucket_size, threads);
            let (n, first) = differences(&reference, &other);
            println!(
                "{kind:?} {width}: bucket 16 / 1 thread vs bucket {bucket_size} / {threads} \
                 threads: {n} pixels differ"
            );
            if n > 0 {
                failures.push(format!(
                    "{kind:?} width {width}: bucket size {bucket_size} on {threads} threads \
                     differs from bucket size 16 on 1 thread in {n} pixels; first (x, y, ref, \
                     other): {first:?}"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn repeated_renders_are_identical() {
    let desc = teapot(FilterKind::Gaussian, 2.0);
    let a = render_with(&desc, 16, 2);
    let b = render_with(&desc, 16, 2);
    let (n, first) = differences(&a, &b);
    assert_eq!(
        n, 0,
        "two identical renders differ in {n} pixels: {first:?}"
    );
}

/// The comparisons above are not vacuous: a different seed moves the samples and so changes
/// the image (edge pixels at least).
#[test]
fn a_different_seed_gives_a_different_image() {
    let desc = teapot(FilterKind::Gaussian, 2.0);
    let a = render_with(&desc, 16, 2);
    let mut reseeded = desc.clone();
    reseeded.options.seed = desc.options.seed.wrapping_add(1);
    let b = render_with(&reseeded, 16, 2);
    let (n, _) = differences(&a, &b);
    println!(
        "seed {} vs {}: {n} pixels differ",
        desc.options.seed, reseeded.options.seed
    );
    assert!(
        n > 100,
        "changing the seed changed only {n} pixels: is the seed used?"
    );
}
