//! Real asset files render with no scene file: glTF and OBJ importers feed the renderer, which
//! frames them (their own camera or the automatic one) and lights them (their own lights or the
//! default rig).

mod common;

use common::{load, render};

/// A file of the shared assets; the tests calling it first return early (with a note) when
/// [`common::shared`] finds no `../shared/assets`.
fn asset(rel: &str) -> std::path::PathBuf {
    common::shared_dir()
        .expect("the test checks common::shared(\"assets\") first")
        .join("assets")
        .join(rel)
}

/// Renders `rel` at 160×120 and returns the fraction of the image covered.
fn covered_fraction(rel: &str) -> f64 {
    let mut desc = load(&asset(rel));
    desc.options.resolution = [160, 120];
    desc.options.pixel_samples = [2, 2];
    let (frame, stats) = render(&desc, 2);
    assert!(
        frame.rgba.iter().flatten().all(|v| v.is_finite()),
        "{rel}: non-finite pixels"
    );
    assert!(stats.micropolygons > 0, "{rel}: nothing diced");
    // A lit, non-black surface: the default rig or the file's lights reach it.
    let brightest = frame
        .rgba
        .iter()
        .map(|p| p[0].max(p[1]).max(p[2]))
        .fold(0.0f32, f32::max);
    assert!(brightest > 0.05, "{rel}: brightest pixel {brightest}");
    stats.covered_pixels / (160.0 * 120.0)
}

#[test]
fn gltf_assets_render() {
    if common::shared("assets").is_none() {
        return;
    }
    for rel in [
        "gltf/khronos/Box/glTF-Binary/Box.glb",
        "gltf/khronos/Duck/glTF-Binary/Duck.glb",
        "gltf/khronos/BoxTextured/glTF-Embedded/BoxTextured.gltf",
        "gltf/blender-io-tests/02_suzanne/02_suzanne.gltf",
    ] {
        let f = covered_fraction(rel);
        println!("{rel}: {:.1}% covered", 100.0 * f);
        assert!(f > 0.02 && f < 0.95, "{rel}: {:.1}% covered", 100.0 * f);
    }
}

#[test]
fn obj_assets_render() {
    if common::shared("assets").is_none() {
        return;
    }
    for rel in [
        "obj/cornell-box/cornell_box.obj",
        "obj/suzanne/suzanne.obj",
        "obj/stanford-bunny/stanford-bunny.obj",
    ] {
        let f = covered_fraction(rel);
        println!("{rel}: {:.1}% covered", 100.0 * f);
        // The automatic camera frames the whole bound: the asset fills a good part of the view.
        assert!(f > 0.1 && f < 0.95, "{rel}: {:.1}% covered", 100.0 * f);
    }
}
