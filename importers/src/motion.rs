//! Sample times over a shutter, shared by the readers that evaluate motion themselves (glTF
//! animation) and by the reference cases (a turntable's orbit).
//!
//! The renderer interpolates between the samples it is given and uses only those inside the
//! shutter plus the shutter's ends. Readers therefore sample at both ends, at every key the
//! file has inside (so the motion between samples is the file's own interpolation), and, where
//! something turns, often enough that the renderer's interpolation between samples stays on
//! the arc rather than cutting its chord.

use crate::ImportError;
use std::path::Path;

/// The largest gap between consecutive samples while something turns inside the shutter, as a
/// fraction of the shutter's length. The renderer turns each world matrix's rotation as a
/// rotation but moves its translation in a straight line, so a point carried round by a
/// turning parent (or an orbiting camera) cuts the chord between samples; in eighths, a
/// quarter turn strays from its arc by under 0.5 % of its radius, for a handful of samples.
pub const MAX_TURNING_STEP: f32 = 1.0 / 8.0;

/// Checks a shutter given to a reader: both times finite, open ≤ close. `path` and `location`
/// name it in the error. It exists so every reader refuses a bad shutter the same way.
pub fn check_shutter(shutter: [f32; 2], path: &Path, location: &str) -> Result<(), ImportError> {
    let [open, close] = shutter;
    if open.is_finite() && close.is_finite() && open <= close {
        return Ok(());
    }
    Err(ImportError::Invalid {
        path: path.to_path_buf(),
        location: location.to_string(),
        message: format!(
            "the shutter must be two finite times in seconds, open ≤ close, got [{open}, {close}]"
        ),
    })
}

/// The times at which to sample motion over `shutter` (`[open, close]`, open ≤ close):
/// the shutter's ends, every time of `keys` strictly inside it, and, when `turning`, extra
/// times so that no two consecutive samples are more than [`MAX_TURNING_STEP`] of the
/// shutter apart (each gap between the others split evenly). Sorted, without repeats; a
/// shutter whose ends are equal gives that one time.
pub fn shutter_times(
    shutter: [f32; 2],
    keys: impl IntoIterator<Item = f32>,
    turning: bool,
) -> Vec<f32> {
    let [open, close] = shutter;
    if close <= open {
        return vec![open];
    }
    let mut times = vec![open, close];
    times.extend(keys.into_iter().filter(|&k| k > open && k < close));
    times.sort_by(f32::total_cmp);
    times.dedup();
    if !turning {
        return times;
    }
    let step = MAX_TURNING_STEP * (close - open);
    let mut out = Vec::with_capacity(times.len() + 8);
    for pair in times.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        out.push(a);
        // A gap a rounding error above the step is not split again.
        let parts = ((b - a) / step * (1.0 - 1e-5)).ceil().max(1.0) as usize;
        out.extend((1..parts).map(|i| a + (b - a) * i as f32 / parts as f32));
    }
    out.push(close);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_keys_inside_and_turning_steps() {
        assert_eq!(shutter_times([1.0, 1.0], [0.5, 1.0, 2.0], true), vec![1.0]);
        assert_eq!(
            shutter_times([0.0, 1.0], [-1.0, 0.0, 0.25, 0.25, 1.0, 3.0], false),
            vec![0.0, 0.25, 1.0]
        );
        let eighths: Vec<f32> = (0..=8).map(|i| i as f32 / 8.0).collect();
        assert_eq!(shutter_times([0.0, 1.0], [], true), eighths);
        // A key splits its gaps, each into the fewest even parts of at most 1/8.
        let t = shutter_times([0.0, 1.0], [0.3], true);
        assert!(t.contains(&0.3));
        assert!(t
            .windows(2)
            .all(|w| w[1] > w[0] && w[1] - w[0] <= 0.125 + 1e-6));
        assert_eq!(t.len(), 3 + 2 + 5);
    }

    #[test]
    fn a_bad_shutter_is_an_error() {
        let path = Path::new("scene.glb");
        assert!(check_shutter([0.0, 0.5], path, "shutter").is_ok());
        assert!(check_shutter([0.5, 0.0], path, "shutter").is_err());
        assert!(check_shutter([f32::NAN, 0.0], path, "shutter").is_err());
    }
}
