//! Frames and seconds: the one frame rate the description, the readers and the command line
//! share.
//!
//! Time in the description is in seconds. Frames are counted as Blender and the reference cases
//! count them: frame 1 is time 0, at [`FRAMES_PER_SECOND`] (glTF animation, native scenes and
//! cases; a USD stage has its own time codes and rate).

/// Frames per second wherever a file does not say (glTF counts seconds; cases use 24).
pub const FRAMES_PER_SECOND: f32 = 24.0;

/// The time in seconds of frame `frame` (frame 1 starts at 0).
pub fn frame_to_seconds(frame: f32) -> f32 {
    (frame - 1.0) / FRAMES_PER_SECOND
}

/// The frame (possibly fractional) showing time `seconds`; the inverse of [`frame_to_seconds`].
pub fn seconds_to_frame(seconds: f32) -> f32 {
    seconds * FRAMES_PER_SECOND + 1.0
}

/// A duration of `frames` frames, in seconds (a shutter given in frames).
pub fn frames_to_seconds(frames: f32) -> f32 {
    frames / FRAMES_PER_SECOND
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_one_is_time_zero_and_the_conversions_invert() {
        assert_eq!(frame_to_seconds(1.0), 0.0);
        assert_eq!(frame_to_seconds(25.0), 1.0);
        assert_eq!(seconds_to_frame(frame_to_seconds(13.0)), 13.0);
        assert_eq!(frames_to_seconds(12.0), 0.5);
    }
}
