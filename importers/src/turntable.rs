//! Turntables: an asset seen from every side over a full turn, as `reyes turntable` renders it
//! and as a reference case's `turntable` field describes it.
//!
//! The orbit is about the vertical (+Y) axis through a pivot, counter-clockwise seen from +Y
//! (+Z towards +X), 2π·(frame − 1)/frames at frame `frame`, so frame 1 is the start and frame
//! frames + 1 would equal it (a seamless loop). Over a shutter the orbit is sampled at its ends
//! and every 1/8 between, finer when that turns more than 1° a step
//! ([`crate::motion::orbit_step`]), so motion blur follows the arc.
//!
//! [`Turntable`] frames an asset for one: the asset is posed once; its camera is made by the
//! `"auto"` rule of the reference cases at the chosen elevation (the bounding sphere fills the
//! smaller field of view, so it stays wholly in view at every angle), or is the file's camera;
//! either the camera orbits the asset or the asset turns in front of the camera. The asset's
//! own lights are replaced by the default rig unless asked for; lights keep their place
//! relative to the camera (as under a studio's fixed lights, the asset is lit alike on every
//! side) or relative to the asset ([`LightRig`]). Lights are placed once per frame (they do not
//! move within a shutter).

use std::f32::consts::TAU;

use glam::{Mat4, Vec3};

use crate::defaults;
use crate::motion;
use crate::scene::{Camera, Light, Object, SceneDescription, TimeSample, TimeSamples};

/// How a frame's shutter lies on the scene's time line: the shutter as (fractional) frames and
/// as seconds. The map between them is linear; a shutter of no length is the frame and its one
/// time, so a frame's own number is used exactly where nothing blurs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timeline {
    /// Shutter open and close in frames.
    pub frames: [f32; 2],
    /// Shutter open and close in seconds.
    pub seconds: [f32; 2],
}

impl Timeline {
    /// The scene time of a (fractional) frame.
    pub fn seconds_at(&self, frame: f32) -> f32 {
        let ([f0, f1], [s0, s1]) = (self.frames, self.seconds);
        if f1 > f0 {
            s0 + (frame - f0) * (s1 - s0) / (f1 - f0)
        } else {
            s0
        }
    }

    /// The (fractional) frame of a scene time.
    pub fn frame_at(&self, seconds: f32) -> f32 {
        let ([f0, f1], [s0, s1]) = (self.frames, self.seconds);
        if s1 > s0 {
            f0 + (seconds - s0) * (f1 - f0) / (s1 - s0)
        } else {
            f0
        }
    }
}

/// The turntable angle in radians at a (fractional) frame of a turn of `frames` frames:
/// 2π·(frame − 1)/frames.
pub fn angle_at(frames: u32, frame: f32) -> f32 {
    TAU * (frame - 1.0) / frames as f32
}

/// A turn by `angle` about the vertical axis through `pivot`.
fn about_y(pivot: Vec3, angle: f32) -> Mat4 {
    Mat4::from_translation(pivot) * Mat4::from_rotation_y(angle) * Mat4::from_translation(-pivot)
}

/// The transform `samples` give at `time`: the first before them, the last after them, else
/// interpolated between the two around it (scale and translation linearly, rotation along the
/// shorter arc), as the renderer interpolates.
fn sample_at(samples: &TimeSamples<Mat4>, time: f32) -> Mat4 {
    let (first, last) = (samples[0], samples[samples.len() - 1]);
    if time <= first.time {
        return first.value;
    }
    if time >= last.time {
        return last.value;
    }
    let k = samples.partition_point(|s| s.time <= time) - 1;
    let (a, b) = (samples[k], samples[k + 1]);
    let s = (time - a.time) / (b.time - a.time);
    let (sa, ra, ta) = a.value.to_scale_rotation_translation();
    let (sb, rb, tb) = b.value.to_scale_rotation_translation();
    Mat4::from_scale_rotation_translation(sa.lerp(sb, s), ra.slerp(rb, s), ta.lerp(tb, s))
}

/// `samples` turned about `pivot` by `angle_at(frame)` (`sign` +1 or −1) at each time the
/// orbit is sampled over `timeline`'s shutter (its ends, every 1/8 between or finer, see
/// [`motion::orbit_step`], and the samples' own times inside).
fn orbited(
    samples: &TimeSamples<Mat4>,
    pivot: Vec3,
    timeline: Timeline,
    sign: f32,
    angle_at: &dyn Fn(f32) -> f32,
) -> TimeSamples<Mat4> {
    let own = samples.iter().map(|s| s.time);
    let [open, close] = timeline.frames;
    let step = motion::orbit_step(angle_at(close) - angle_at(open));
    motion::shutter_times(timeline.seconds, own, Some(step))
        .iter()
        .map(|&time| TimeSample {
            time,
            value: about_y(pivot, sign * angle_at(timeline.frame_at(time)))
                * sample_at(samples, time),
        })
        .collect()
}

/// Turns the camera about the vertical axis through `pivot` by `angle_at(frame)` at each of
/// its samples over the shutter (the camera placed at each by interpolating its own samples),
/// so the renderer blurs along the orbit rather than its chord.
pub fn orbit_camera(
    camera: &mut Camera,
    pivot: Vec3,
    timeline: Timeline,
    angle_at: impl Fn(f32) -> f32,
) {
    camera.camera_to_world = orbited(&camera.camera_to_world, pivot, timeline, 1.0, &angle_at);
}

/// Turns every object the other way about the axis through `pivot`: the image the orbiting
/// camera of [`orbit_camera`] would see, with the camera standing still.
fn orbit_objects(
    objects: &mut [Object],
    pivot: Vec3,
    timeline: Timeline,
    angle_at: impl Fn(f32) -> f32,
) {
    for object in objects {
        object.object_to_world = orbited(&object.object_to_world, pivot, timeline, -1.0, &angle_at);
    }
}

/// `light` turned by `m` (a rotation about a vertical axis).
fn turned(light: &Light, m: Mat4) -> Light {
    let mut light = light.clone();
    match &mut light {
        Light::Point { position, .. } => *position = m.transform_point3(*position),
        Light::Spot {
            position,
            direction,
            ..
        } => {
            *position = m.transform_point3(*position);
            *direction = m.transform_vector3(*direction);
        }
        Light::Distant { direction, .. } => *direction = m.transform_vector3(*direction),
        Light::Rect { transform, .. }
        | Light::Disk { transform, .. }
        | Light::Dome { transform, .. } => *transform = m * *transform,
    }
    light
}

/// What turns in a turntable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Orbit {
    /// The camera circles the asset.
    #[default]
    Camera,
    /// The asset turns in front of a still camera.
    Object,
}

/// Where the lights keep their place over the turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LightRig {
    /// Relative to the camera: every side of the asset is lit alike, as on a studio turntable.
    #[default]
    Camera,
    /// Relative to the asset: the light falls on one side, which comes round and goes.
    World,
}

/// How to make a turntable.
#[derive(Debug, Clone, PartialEq)]
pub struct TurntableOptions {
    /// Frames in one full turn (frame frames + 1 would equal frame 1).
    pub frames: u32,
    /// Frames per second of the turntable's time line (and of a video made from it).
    pub fps: f32,
    /// The camera's height above the pivot as an angle, in degrees (the auto camera's 30 by
    /// default); ignored with `file_camera`.
    pub elevation_deg: f32,
    /// What turns.
    pub orbit: Orbit,
    /// Where the lights keep their place.
    pub lights: LightRig,
    /// Motion blur: the shutter's length in frames, centred on each frame; `None` for none.
    pub shutter_frames: Option<f32>,
    /// Keep the asset's own camera (it orbits the bound's centre) instead of framing one.
    pub file_camera: bool,
    /// Keep the asset's own lights instead of the default rig.
    pub file_lights: bool,
}

impl Default for TurntableOptions {
    fn default() -> TurntableOptions {
        TurntableOptions {
            frames: 48,
            fps: 24.0,
            elevation_deg: defaults::AUTO_ELEVATION_DEG,
            orbit: Orbit::Camera,
            lights: LightRig::Camera,
            shutter_frames: None,
            file_camera: false,
            file_lights: false,
        }
    }
}

/// An asset framed for a turntable: [`Turntable::frame`] gives the scene of each frame.
#[derive(Debug, Clone)]
pub struct Turntable {
    options: TurntableOptions,
    asset: SceneDescription,
    pivot: Vec3,
}

impl Turntable {
    /// Frames `asset` (posed once, with its render options set: the resolution decides the
    /// framing's aspect). Errors say why no turntable can be made: no frames, a frame rate or
    /// elevation out of range, an asset without geometry. The warnings say what was replaced.
    pub fn new(
        mut asset: SceneDescription,
        options: TurntableOptions,
    ) -> Result<(Turntable, Vec<String>), String> {
        if options.frames == 0 {
            return Err("a turntable needs at least one frame".into());
        }
        if !(options.fps.is_finite() && options.fps > 0.0 && options.fps <= 1000.0) {
            return Err(format!(
                "--fps {}: must be above 0 and at most 1000",
                options.fps
            ));
        }
        if options.elevation_deg.is_nan() || options.elevation_deg.abs() >= 90.0 {
            return Err(format!(
                "--elevation {}: must be between −90 and 90 degrees (exclusive)",
                options.elevation_deg
            ));
        }
        if let Some(s) = options.shutter_frames {
            if !(s.is_finite() && (0.0..=1000.0).contains(&s)) {
                return Err(format!(
                    "--motion-blur {s}: the shutter must be 0 to 1000 frames"
                ));
            }
        }
        let Some((min, max)) = defaults::world_bound(&asset.objects) else {
            return Err("the asset has no geometry to turn".into());
        };
        let mut warnings = Vec::new();
        let pivot = 0.5 * (min + max);
        if !options.file_camera {
            let [w, h] = asset.options.resolution;
            asset.camera =
                defaults::auto_camera_at(min, max, w as f32 / h as f32, options.elevation_deg);
        } else if asset.camera.camera_to_world.len() > 1 {
            warnings.push(
                "the file's camera moves: the turntable starts from its first sample".to_string(),
            );
            asset.camera.camera_to_world.truncate(1);
        }
        if !options.file_lights {
            asset.lights = defaults::default_lights();
        }
        Ok((
            Turntable {
                options,
                asset,
                pivot,
            },
            warnings,
        ))
    }

    /// The frames of one turn, 1 to `frames`.
    pub fn frames(&self) -> Vec<i32> {
        (1..=self.options.frames as i32).collect()
    }

    /// The point the turntable turns about: the centre of the asset's bounding box.
    pub fn pivot(&self) -> Vec3 {
        self.pivot
    }

    /// The scene of frame `frame` (any integer: the turn repeats).
    pub fn frame(&self, frame: i32) -> SceneDescription {
        let o = &self.options;
        let number = frame as f32;
        let half = 0.5 * o.shutter_frames.unwrap_or(0.0);
        let frames = [number - half, number + half];
        let timeline = Timeline {
            frames,
            seconds: frames.map(|f| (f - 1.0) / o.fps),
        };
        let angle = |f: f32| angle_at(o.frames, f);
        let mut scene = self.asset.clone();
        scene.camera.shutter = timeline.seconds;
        // The camera's one sample is at the frame's time, like everything else.
        for sample in &mut scene.camera.camera_to_world {
            sample.time = timeline.seconds_at(number);
        }
        let light_turn = match (o.orbit, o.lights) {
            (Orbit::Camera, LightRig::Camera) => about_y(self.pivot, angle(number)),
            (Orbit::Object, LightRig::World) => about_y(self.pivot, -angle(number)),
            (Orbit::Camera, LightRig::World) | (Orbit::Object, LightRig::Camera) => Mat4::IDENTITY,
        };
        match o.orbit {
            Orbit::Camera => orbit_camera(&mut scene.camera, self.pivot, timeline, angle),
            Orbit::Object => orbit_objects(&mut scene.objects, self.pivot, timeline, angle),
        }
        if light_turn != Mat4::IDENTITY {
            scene.lights = scene.lights.iter().map(|l| turned(l, light_turn)).collect();
        }
        scene
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_turn_is_seamless_and_counter_clockwise_from_above() {
        assert_eq!(angle_at(48, 1.0), 0.0);
        assert!((angle_at(48, 49.0) - TAU).abs() < 1e-6);
        // A quarter turn takes +Z to +X.
        let p = about_y(Vec3::ZERO, angle_at(4, 2.0)).transform_point3(Vec3::Z);
        assert!((p - Vec3::X).length() < 1e-6, "{p}");
        // About a pivot: the pivot stays.
        let pivot = Vec3::new(1.0, 2.0, 3.0);
        let q = about_y(pivot, 1.0).transform_point3(pivot);
        assert!((q - pivot).length() < 1e-6);
    }

    #[test]
    fn an_orbit_over_a_long_shutter_is_sampled_close_enough_to_stay_on_its_arc() {
        // The turntable case's frame: 24 frames a turn, a shutter of two frames (30°).
        let timeline = Timeline {
            frames: [3.0, 5.0],
            seconds: [2.0 / 24.0, 4.0 / 24.0],
        };
        let eye = Mat4::from_translation(Vec3::new(0.0, 1.0, 10.0));
        let own = vec![TimeSample {
            time: 0.0,
            value: eye,
        }];
        let samples = orbited(&own, Vec3::ZERO, timeline, 1.0, &|f| angle_at(24, f));
        assert_eq!(samples.len(), 33, "1/32 of the shutter, under 1° each");
        // Halfway between two samples, where a straight line strays most from the arc, the
        // camera stays within 0.004 % of the orbit's radius (eighths: 0.054 %).
        for pair in samples.windows(2) {
            let mid = 0.5 * (pair[0].time + pair[1].time);
            let on_chord = 0.5 * (pair[0].value.w_axis + pair[1].value.w_axis).truncate();
            let on_arc = about_y(Vec3::ZERO, angle_at(24, timeline.frame_at(mid)))
                .transform_point3(Vec3::new(0.0, 1.0, 10.0));
            assert!(
                (on_chord - on_arc).length() < 4e-5 * 10.0,
                "{on_chord} {on_arc}"
            );
        }
    }

    #[test]
    fn timelines_map_frames_and_seconds_both_ways() {
        let t = Timeline {
            frames: [3.75, 4.25],
            seconds: [0.1, 0.2],
        };
        assert!((t.seconds_at(4.0) - 0.15).abs() < 1e-6);
        assert!((t.frame_at(0.2) - 4.25).abs() < 1e-6);
        let still = Timeline {
            frames: [4.0, 4.0],
            seconds: [0.125, 0.125],
        };
        assert_eq!(still.frame_at(0.125), 4.0);
        assert_eq!(still.seconds_at(4.0), 0.125);
    }
}
