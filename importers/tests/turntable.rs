//! The turntable library: the loop is seamless, the orbit counter-clockwise seen from above
//! about the bound's centre, and the asset stays in front of the camera at every angle.

use std::path::PathBuf;

use glam::Vec3;
use reyes_importers::load_scene;
use reyes_importers::turntable::{Orbit, Turntable, TurntableOptions};

fn teapot() -> reyes_importers::scene::SceneDescription {
    let path = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/teapot.bpt"));
    load_scene(&path).expect("the bundled teapot patch file")
}

/// Where the camera of a frame's scene is, in the world.
fn eye(scene: &reyes_importers::scene::SceneDescription) -> Vec3 {
    scene.camera.camera_to_world[0]
        .value
        .transform_point3(Vec3::ZERO)
}

#[test]
fn the_loop_is_seamless_and_turns_about_the_centre() {
    let options = TurntableOptions {
        frames: 8,
        ..TurntableOptions::default()
    };
    let (turntable, warnings) = Turntable::new(teapot(), options).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    let pivot = turntable.pivot();
    let first = turntable.frame(1);
    // Frame 9 would be frame 1 again: the seam is invisible.
    let again = turntable.frame(9);
    let (a, b) = (
        first.camera.camera_to_world[0].value,
        again.camera.camera_to_world[0].value,
    );
    assert!(a.abs_diff_eq(b, 1e-4), "{a} != {b}");
    // Half way round, the camera is opposite, at the same height and distance.
    let half = eye(&turntable.frame(5));
    let e = eye(&first);
    let expected = Vec3::new(2.0 * pivot.x - e.x, e.y, 2.0 * pivot.z - e.z);
    assert!((half - expected).length() < 1e-3, "{half} vs {expected}");
    // A quarter turn counter-clockwise seen from +Y takes +Z towards +X.
    let quarter = eye(&turntable.frame(3)) - pivot;
    let start = e - pivot;
    let turned = Vec3::new(start.z, start.y, -start.x);
    assert!((quarter - turned).length() < 1e-3, "{quarter} vs {turned}");
}

#[test]
fn turning_the_object_keeps_the_camera_still_and_blur_samples_the_arc() {
    let options = TurntableOptions {
        frames: 4,
        orbit: Orbit::Object,
        shutter_frames: Some(0.5),
        ..TurntableOptions::default()
    };
    let (turntable, _) = Turntable::new(teapot(), options).unwrap();
    let one = turntable.frame(1);
    let two = turntable.frame(2);
    assert_eq!(
        one.camera.camera_to_world[0].value,
        two.camera.camera_to_world[0].value
    );
    // Over a shutter of half a frame of a 4-frame turn (a 45° sweep): its ends and every
    // 32nd between (the eighths halved towards 1° a step, so the hider's straight paths
    // between samples keep to the arc, but no finer than its 32 time intervals), each a
    // rotation of the object.
    let samples = &two.objects[0].object_to_world;
    assert_eq!(samples.len(), 33);
    assert!(samples.windows(2).all(|w| w[0].time < w[1].time));
    assert_eq!(two.camera.shutter, [samples[0].time, samples[32].time]);
    assert!(Turntable::new(
        teapot(),
        TurntableOptions {
            frames: 0,
            ..TurntableOptions::default()
        }
    )
    .is_err());
}
