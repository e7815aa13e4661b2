//! Memory stays bounded by the bucket, not the frame: the shaded grids alive at once grow with
//! the image's width (the band of buckets in flight), far slower than its pixel count.

mod common;

use common::{load, render, scene_path};

fn peak_grid_bytes(width: u32, height: u32, bucket: u32) -> usize {
    let mut desc = load(&scene_path("teapot.json"));
    desc.options.resolution = [width, height];
    desc.options.bucket_size = bucket;
    desc.options.pixel_samples = [2, 2];
    let (_, stats) = render(&desc, 2);
    assert!(stats.micropolygons > 0);
    stats.peak_grid_bytes
}

#[test]
fn grid_memory_grows_far_slower_than_the_frame() {
    let small = peak_grid_bytes(320, 240, 16);
    let large = peak_grid_bytes(1280, 960, 16);
    println!("peak grid bytes: 320×240 {small}, 1280×960 {large}");
    assert!(small > 0);
    // 16 times the pixels (and about 16 times the micropolygons): at most 6 times the grids.
    assert!(
        (large as f64) < 6.0 * small as f64,
        "peak grid memory {large} B at 1280×960 vs {small} B at 320×240"
    );
}
