//! Crop windows as people write them: RenderMan's `CropWindow` is fractions of the frame,
//! tiling scripts think in pixels. Both the command line (`--crop`) and the scene format
//! (`options.crop_window`) read four corners the same way, into the pixel window of
//! [`crate::Options::crop_window`].

/// Four corners `X0 Y0 X1 Y1` as the pixel window of a `resolution` frame: whole numbers are
/// pixels (X1, Y1 exclusive); with any written with a decimal point all are fractions of the
/// frame, rounded up to pixels as RenderMan rounds its CropWindow (the pixels whose centres
/// lie inside; fractions that meet at a tile edge give tiles that meet exactly). The error
/// says what is wrong, for the caller to prefix with the flag or field.
pub fn crop_window_pixels(corners: &[String], resolution: [u32; 2]) -> Result<[u32; 4], String> {
    let fractions = corners.iter().any(|c| c.contains('.'));
    let values = corners
        .iter()
        .map(|c| {
            c.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
        })
        .collect::<Option<Vec<f64>>>()
        .filter(|v| v.len() == 4)
        .ok_or("give four numbers X0 Y0 X1 Y1, none negative")?;
    let [w, h] = resolution.map(f64::from);
    let scale = |v: f64, side: f64| {
        if fractions {
            (v.min(1.0) * side).ceil()
        } else {
            v
        }
    };
    let window = [
        scale(values[0], w),
        scale(values[1], h),
        scale(values[2], w),
        scale(values[3], h),
    ];
    if !fractions
        && window
            .iter()
            .any(|v| v.fract() != 0.0 || *v > u32::MAX as f64)
    {
        return Err("pixels are whole numbers (write fractions with a decimal point)".into());
    }
    Ok(window.map(|v| v as u32))
}

/// A pixel window of a `from` frame carried to a `to` frame (the scene's window when the
/// command line changes the resolution): each corner scaled and rounded up as fractions are,
/// so windows that met still meet.
pub fn rescale(window: [u32; 4], from: [u32; 2], to: [u32; 2]) -> [u32; 4] {
    let at = |v: u32, f: u32, t: u32| {
        (u64::from(v) * u64::from(t))
            .div_ceil(u64::from(f.max(1)))
            .min(u64::from(t)) as u32
    };
    [
        at(window[0], from[0], to[0]),
        at(window[1], from[1], to[1]),
        at(window[2], from[0], to[0]),
        at(window[3], from[1], to[1]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corners(c: &[&str]) -> Vec<String> {
        c.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn pixels_and_fractions() {
        let frame = [200, 100];
        assert_eq!(
            crop_window_pixels(&corners(&["10", "20", "30", "40"]), frame),
            Ok([10, 20, 30, 40])
        );
        assert_eq!(
            crop_window_pixels(&corners(&["0.5", "0", "1", "0.5"]), frame),
            Ok([100, 0, 200, 50])
        );
        // Rounded up: a third of 100 rows starts at row 34.
        assert_eq!(
            crop_window_pixels(&corners(&["0", "0.3333", "1.0", "1"]), frame),
            Ok([0, 34, 200, 100])
        );
        for bad in [
            &["1", "2", "3"][..],
            &["1", "2", "3", "x"],
            &["-1", "0", "2", "2"],
            &["1", "2", "3", "1e40"],
        ] {
            assert!(crop_window_pixels(&corners(bad), frame).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn rescaled_windows_that_met_still_meet() {
        let (from, to) = ([100, 50], [333, 77]);
        let left = rescale([0, 0, 50, 25], from, to);
        let right = rescale([50, 0, 100, 25], from, to);
        assert_eq!(left[2], right[0]);
        assert_eq!(right[2], 333);
        assert_eq!(rescale([0, 0, 100, 50], from, to), [0, 0, 333, 77]);
    }
}
