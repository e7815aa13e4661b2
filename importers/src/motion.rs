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
/// rotation but moves its translation in a straight line, and the hider moves raster positions
/// in straight lines between samples, so a point carried round by a turning parent (or an
/// orbiting camera) cuts the chord between samples; in eighths, a quarter turn strays from its
/// arc by under 0.5 % of its radius, for a handful of samples.
pub const MAX_TURNING_STEP: f32 = 1.0 / 8.0;

/// The largest turn between consecutive samples of an orbit whose angle over the shutter is
/// known (a turntable's), in radians: 1°. A chord of a turn `θ` strays from its arc by up to
/// `θ²/8` of the radius, on average two thirds of that; in eighths of the turntable reference
/// case's 30° shutter (3.75° each) that shrank the blurred teapot by about 0.12 px on each side
/// at 1080p; at 1° it is under 0.01 px.
pub const MAX_ORBIT_STEP: f32 = std::f32::consts::PI / 180.0;

/// The gap between samples, as a fraction of the shutter, for an orbit that turns `angle`
/// radians over it: [`MAX_TURNING_STEP`], halved until each step turns at most
/// [`MAX_ORBIT_STEP`], but never below one of the hider's time intervals
/// (`1 / MAX_TIME_INTERVALS`): halved, so the samples fall on the intervals' boundaries, which
/// halve the shutter too. A sample inside an interval would bend it (every candidate sample
/// tested there, each one's corners found among the samples), so an orbit of more than 32° in
/// one shutter keeps samples 1/32 of it apart, a little over 1°.
pub fn orbit_step(angle: f32) -> f32 {
    let finest = 1.0 / reyes_scene::limits::MAX_TIME_INTERVALS as f32;
    let mut step = MAX_TURNING_STEP;
    while step * angle.abs() > MAX_ORBIT_STEP && step > finest {
        step *= 0.5;
    }
    step
}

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
/// the shutter's ends, every time of `keys` strictly inside it, and, when something turns
/// (`turning_step`: [`MAX_TURNING_STEP`], or an orbit's [`orbit_step`]), extra times so that
/// no two consecutive samples are more than that fraction of the shutter apart (each gap
/// between the others split evenly). Sorted, without repeats; a shutter whose ends are equal
/// gives that one time.
pub fn shutter_times(
    shutter: [f32; 2],
    keys: impl IntoIterator<Item = f32>,
    turning_step: Option<f32>,
) -> Vec<f32> {
    let [open, close] = shutter;
    if close <= open {
        return vec![open];
    }
    let mut times = vec![open, close];
    times.extend(keys.into_iter().filter(|&k| k > open && k < close));
    times.sort_by(f32::total_cmp);
    times.dedup();
    let Some(fraction) = turning_step else {
        return times;
    };
    let step = fraction * (close - open);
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
        let eighth = Some(MAX_TURNING_STEP);
        assert_eq!(
            shutter_times([1.0, 1.0], [0.5, 1.0, 2.0], eighth),
            vec![1.0]
        );
        assert_eq!(
            shutter_times([0.0, 1.0], [-1.0, 0.0, 0.25, 0.25, 1.0, 3.0], None),
            vec![0.0, 0.25, 1.0]
        );
        let eighths: Vec<f32> = (0..=8).map(|i| i as f32 / 8.0).collect();
        assert_eq!(shutter_times([0.0, 1.0], [], eighth), eighths);
        // A key splits its gaps, each into the fewest even parts of at most 1/8.
        let t = shutter_times([0.0, 1.0], [0.3], eighth);
        assert!(t.contains(&0.3));
        assert!(t
            .windows(2)
            .all(|w| w[1] > w[0] && w[1] - w[0] <= 0.125 + 1e-6));
        assert_eq!(t.len(), 3 + 2 + 5);
    }

    #[test]
    fn an_orbit_is_sampled_at_most_a_degree_apart_in_halvings_of_an_eighth() {
        let degrees = |d: f32| d.to_radians();
        // Up to 8° over the shutter, eighths; the reference case's 30° in 32nds (0.94° each).
        assert_eq!(orbit_step(0.0), MAX_TURNING_STEP);
        assert_eq!(orbit_step(degrees(7.9)), MAX_TURNING_STEP);
        assert_eq!(orbit_step(degrees(30.0)), 1.0 / 32.0);
        assert_eq!(orbit_step(degrees(-30.0)), 1.0 / 32.0);
        // Never finer than the hider's time intervals, so every sample is on their boundaries.
        assert_eq!(orbit_step(degrees(45.0)), 1.0 / 32.0);
        assert_eq!(orbit_step(degrees(720.0)), 1.0 / 32.0);
        for turn in [1.0f32, 9.0, 45.0, 90.0, 360.0] {
            let step = orbit_step(degrees(turn));
            assert!(
                step * degrees(turn) <= MAX_ORBIT_STEP * (1.0 + 1e-6) || step == 1.0 / 32.0,
                "{turn}°"
            );
            assert!(2.0 * step * degrees(turn) > MAX_ORBIT_STEP || step == MAX_TURNING_STEP);
            assert_eq!(
                (1.0 / step).fract(),
                0.0,
                "{turn}°: a power-of-two fraction"
            );
        }
        let times = shutter_times([0.0, 2.0], [], Some(orbit_step(degrees(30.0))));
        assert_eq!(times.len(), 33);
        assert!(times
            .windows(2)
            .all(|w| (w[1] - w[0] - 2.0 / 32.0).abs() < 1e-6));
    }

    #[test]
    fn a_bad_shutter_is_an_error() {
        let path = Path::new("scene.glb");
        assert!(check_shutter([0.0, 0.5], path, "shutter").is_ok());
        assert!(check_shutter([0.5, 0.0], path, "shutter").is_err());
        assert!(check_shutter([f32::NAN, 0.0], path, "shutter").is_err());
    }
}
