//! Pixel reconstruction filters, separable, of a given total width (RenderMan's convention:
//! width 2 reaches one pixel either side of the centre).

use reyes_scene::{FilterKind, PixelFilter};
use wide::f32x8;

/// Entries per axis of the filter's lookup table, over offsets 0 to the radius.
const TABLE_SIZE: usize = 512;

/// Offsets per pixel at which [`Filter::taps`] tabulates a sample's weights.
const TAP_STEPS: usize = 2048;

/// Samples whose tap steps [`Filter::steps`] finds at once (one AVX register).
pub const TAP_LANES: usize = 8;

/// [`Pair::shift`] of a tap row whose three taps all weigh something (a sample exactly
/// halfway between two pixel centres under a filter that does not vanish at its radius).
pub const THREE_TAPS: u32 = u32::MAX;

/// For a filter reaching one pixel either way ([`Filter::in_pairs`]), a tap row as the film
/// splats it: the two adjacent taps that hold every weight, so a sample weighs 2 × 2 pixels
/// found without a test per pixel, read in one load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// Which of the row's three taps the pair starts at (0 or 1), or [`THREE_TAPS`].
    pub shift: u32,
    /// The pair's weights (0 when `shift` is [`THREE_TAPS`]: the row is then read whole).
    pub weights: [f32; 2],
}

/// A filter ready to weigh samples by their offset from a pixel centre. Weights come from a
/// table per axis (linearly interpolated), since a pixel weighs many samples.
#[derive(Debug, Clone)]
pub struct Filter {
    radius: [f32; 2],
    /// See [`Filter::margin`].
    margin: [i32; 2],
    /// Table entries per pixel of offset, per axis.
    scale: [f32; 2],
    tables: [Vec<f32>; 2],
    /// For a sample at offsets `i / TAP_STEPS` (`i` = 0 to `TAP_STEPS`) in its pixel, its
    /// weights towards the pixels −margin..=margin from its own: the rows of x, then those of
    /// y unless the axes are alike (y then reads x's, keeping the table small for the cache).
    taps: Vec<f32>,
    /// Where each axis's rows start in `taps`.
    tap_start: [usize; 2],
    /// For a filter reaching one pixel either way on both axes: each tap row of `taps` as a
    /// [`Pair`], in the same order. Empty for wider filters.
    pairs: Vec<Pair>,
}

impl Filter {
    /// The filter a scene asks for.
    pub fn new(f: &PixelFilter) -> Filter {
        let radius = [0.5 * f.width[0], 0.5 * f.width[1]];
        let tables = radius.map(|r| {
            (0..=TABLE_SIZE + 1)
                .map(|i| exact_1d(f.kind, (i as f32 / TABLE_SIZE as f32).min(1.0) * r, r))
                .collect()
        });
        let mut filter = Filter {
            radius,
            margin: f.margin().map(|m| m as i32),
            scale: radius.map(|r| TABLE_SIZE as f32 / r),
            tables,
            taps: Vec::new(),
            tap_start: [0, 0],
            pairs: Vec::new(),
        };
        let axes = if f.width[0] == f.width[1] { 1 } else { 2 };
        let taps: Vec<f32> = (0..axes)
            .flat_map(|axis| {
                let (filter, m) = (&filter, filter.margin[axis]);
                (0..=TAP_STEPS).flat_map(move |i| {
                    let offset = i as f32 / TAP_STEPS as f32 - 0.5;
                    (-m..=m).map(move |k| filter.weight_1d(offset - k as f32, axis))
                })
            })
            .collect();
        if axes == 2 {
            filter.tap_start[1] = (TAP_STEPS + 1) * (2 * filter.margin[0] as usize + 1);
        }
        if filter.margin == [1, 1] {
            let pair = |row: &[f32]| match (row[0] == 0.0, row[2] == 0.0) {
                (true, _) => Pair {
                    shift: 1,
                    weights: [row[1], row[2]],
                },
                (false, true) => Pair {
                    shift: 0,
                    weights: [row[0], row[1]],
                },
                (false, false) => Pair {
                    shift: THREE_TAPS,
                    weights: [0.0; 2],
                },
            };
            filter.pairs = taps.chunks_exact(3).map(pair).collect();
        }
        filter.taps = taps;
        filter
    }

    /// Whether every tap row has its weights in two adjacent taps but a few ([`Filter::pair`]
    /// gives them): a filter reaching one pixel either way, so a sample weighs at most 2 × 2
    /// pixels, found without a test per pixel.
    pub fn in_pairs(&self) -> bool {
        !self.pairs.is_empty()
    }

    /// For a filter [`Filter::in_pairs`], the tap row along `axis` at `step` (from
    /// [`Filter::steps`]) as a [`Pair`].
    #[inline]
    pub fn pair(&self, step: usize, axis: usize) -> Pair {
        // Rows of three taps: a row's pair is at its start in `taps` over 3.
        self.pairs[self.tap_start[axis] / 3 + step]
    }

    /// Half-widths in x and y, in pixels.
    pub fn radius(&self) -> [f32; 2] {
        self.radius
    }

    /// How many pixels of samples beyond a block of pixels the filter reaches.
    pub fn margin(&self) -> [i32; 2] {
        self.margin
    }

    /// Weight of a sample at offset (dx, dy) pixels from the pixel centre.
    #[inline]
    pub fn weight(&self, dx: f32, dy: f32) -> f32 {
        self.weight_1d(dx, 0) * self.weight_1d(dy, 1)
    }

    /// Weight along one axis (0 = x, 1 = y) of a sample `d` pixels from the pixel centre; the
    /// filter is separable, so a sample's weight is the product over the axes.
    #[inline]
    pub fn weight_1d(&self, d: f32, axis: usize) -> f32 {
        let r = self.radius[axis];
        let d = d.abs();
        if d.is_nan() || d > r {
            return 0.0;
        }
        let t = d * self.scale[axis];
        let i = t as usize;
        let table = &self.tables[axis];
        table[i] + (table[i + 1] - table[i]) * (t - i as f32)
    }

    /// The weights along `axis` of a sample at `offset` (0 to 1) from its pixel's corner
    /// towards the pixels −margin..=margin from its own, as tabulated at the nearest multiple of
    /// 1/2048 pixel (about the precision of a raster position near x = 4096): every sample
    /// reaches several pixels, and one row serves them all.
    #[inline]
    pub fn taps(&self, offset: f32, axis: usize) -> &[f32] {
        self.tap_row(Self::step(offset), axis)
    }

    /// The tap step (0 to `TAP_STEPS`) nearest `offset` (0 to 1) in its pixel.
    #[inline]
    fn step(offset: f32) -> usize {
        ((offset * TAP_STEPS as f32 + 0.5) as usize).min(TAP_STEPS)
    }

    /// The tap steps of up to [`TAP_LANES`] samples at raster coordinates `coords` (along
    /// either axis) in the pixel starting at `corner` (for [`Filter::tap_row`] and
    /// [`Filter::pair`]; lanes past `coords` are left 0): what [`Filter::taps`] finds, for a
    /// run of samples at once. A whole run of [`TAP_LANES`] is one vector; a shorter one
    /// (4 × 4 strata) goes sample by sample, as filling a vector from it in memory stalls the
    /// load that follows (it costs more than it saves).
    #[inline]
    pub fn steps(coords: &[f32], corner: f32) -> [usize; TAP_LANES] {
        let Ok(&lanes) = <&[f32; TAP_LANES]>::try_from(coords) else {
            let mut steps = [0; TAP_LANES];
            for (step, &c) in steps.iter_mut().zip(coords) {
                *step = Self::step(c - corner);
            }
            return steps;
        };
        let offset = f32x8::new(lanes) - f32x8::splat(corner);
        let steps = offset * f32x8::splat(TAP_STEPS as f32) + f32x8::splat(0.5);
        // Clamped first, so truncating is what `step` does by a saturating cast and `min`.
        let i = steps
            .max(f32x8::ZERO)
            .min(f32x8::splat(TAP_STEPS as f32))
            .trunc_int();
        i.to_array().map(|i| i as usize)
    }

    /// The row of taps along `axis` at `step` (from [`Filter::steps`]).
    #[inline]
    pub fn tap_row(&self, step: usize, axis: usize) -> &[f32] {
        let n = self.tap_count(axis);
        &self.taps[self.tap_start[axis] + step * n..][..n]
    }

    /// Taps per row along `axis`: the pixels −margin..=margin.
    #[inline]
    fn tap_count(&self, axis: usize) -> usize {
        2 * self.margin[axis] as usize + 1
    }
}

/// The filter's weight at offset `d` (|d| ≤ r) along one axis.
fn exact_1d(kind: FilterKind, d: f32, r: f32) -> f32 {
    {
        let x = d.abs() / r; // 0 at the centre, 1 at the edge
        match kind {
            FilterKind::Box => 1.0,
            FilterKind::Triangle => 1.0 - x,
            FilterKind::Gaussian => (-2.0 * x * x).exp(),
            FilterKind::CatmullRom => cubic(2.0 * x, 0.0, 0.5),
            FilterKind::Mitchell => cubic(2.0 * x, 1.0 / 3.0, 1.0 / 3.0),
            FilterKind::BlackmanHarris => {
                // Cycles' window over the full width: v = 2π (offset / width + ½).
                let v = std::f32::consts::TAU * (0.5 * x + 0.5);
                0.35875 - 0.48829 * v.cos() + 0.14128 * (2.0 * v).cos() - 0.01168 * (3.0 * v).cos()
            }
        }
    }
}

/// The Mitchell-Netravali family on |x| < 2 (B = 0, C = ½ is Catmull-Rom).
fn cubic(x: f32, b: f32, c: f32) -> f32 {
    let x = x.abs();
    let v = if x < 1.0 {
        (12.0 - 9.0 * b - 6.0 * c) * x * x * x
            + (-18.0 + 12.0 * b + 6.0 * c) * x * x
            + (6.0 - 2.0 * b)
    } else if x < 2.0 {
        (-b - 6.0 * c) * x * x * x
            + (6.0 * b + 30.0 * c) * x * x
            + (-12.0 * b - 48.0 * c) * x
            + (8.0 * b + 24.0 * c)
    } else {
        0.0
    };
    v / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filter(kind: FilterKind, width: f32) -> Filter {
        Filter::new(&PixelFilter {
            kind,
            width: [width, width],
        })
    }

    #[test]
    fn every_filter_peaks_at_the_centre_and_vanishes_beyond_its_width() {
        for kind in [
            FilterKind::Box,
            FilterKind::Triangle,
            FilterKind::Gaussian,
            FilterKind::CatmullRom,
            FilterKind::Mitchell,
            FilterKind::BlackmanHarris,
        ] {
            let f = filter(kind, 3.0);
            let c = f.weight(0.0, 0.0);
            assert!(c > 0.0, "{kind:?}");
            for d in [0.3, 0.9, 1.4] {
                assert!(f.weight(d, 0.0) <= c + 1e-6, "{kind:?} at {d}");
            }
            assert_eq!(f.weight(1.51, 0.0), 0.0, "{kind:?}");
        }
    }

    #[test]
    fn known_values() {
        // RenderMan's gaussian: exp(-2 (2x/width)²).
        let g = filter(FilterKind::Gaussian, 2.0);
        assert!((g.weight(0.5, 0.0) / g.weight(0.0, 0.0) - (-0.5f32).exp()).abs() < 1e-6);
        // Blackman-Harris is 1 at the centre and ~6e-5 at the edge.
        let bh = filter(FilterKind::BlackmanHarris, 3.0);
        assert!((bh.weight(0.0, 0.0) - 1.0).abs() < 1e-4);
        assert!(bh.weight(1.4999, 0.0) < 1e-3);
        // Catmull-Rom crosses zero at one lobe (x = 1 in its own units).
        let cr = filter(FilterKind::CatmullRom, 4.0);
        assert!(cr.weight(1.0, 0.0).abs() < 1e-6);
        assert!(cr.weight(1.5, 0.0) < 0.0);
        assert_eq!(filter(FilterKind::Box, 1.0).margin(), [0, 0]);
        assert_eq!(filter(FilterKind::BlackmanHarris, 3.0).margin(), [1, 1]);
        assert_eq!(filter(FilterKind::Gaussian, 2.0).margin(), [1, 1]);
    }

    #[test]
    fn a_filter_reaching_one_pixel_either_way_weighs_two_adjacent_taps() {
        // The Gaussian of width 2 is e^-2 at its radius, so a sample exactly halfway between
        // two pixel centres weighs three; the triangle vanishes there and never does.
        for (kind, three) in [(FilterKind::Gaussian, 1), (FilterKind::Triangle, 0)] {
            let f = filter(kind, 2.0);
            assert!(f.in_pairs(), "{kind:?}");
            let mut rows_of_three = 0;
            for step in 0..=TAP_STEPS {
                let taps = f.tap_row(step, 0);
                let pair = f.pair(step, 0);
                assert_eq!(f.pair(step, 1), pair, "{kind:?} row {step}: y as x");
                match pair.shift {
                    THREE_TAPS => {
                        rows_of_three += 1;
                        assert!(taps.iter().all(|&w| w != 0.0), "{kind:?} row {step}");
                    }
                    // The pair holds every weight: the tap outside it weighs nothing.
                    0 | 1 => {
                        let k = pair.shift as usize;
                        assert_eq!(pair.weights, [taps[k], taps[k + 1]], "{kind:?} {step}");
                        assert_eq!(taps[2 - 2 * k], 0.0, "{kind:?} row {step}");
                    }
                    other => panic!("{kind:?} row {step}: shift {other}"),
                }
            }
            assert_eq!(rows_of_three, three, "{kind:?}");
        }
        // Axes of different widths, both reaching one pixel: each axis its own pairs (the
        // wider one weighs three pixels for samples within a quarter pixel of the centre).
        let f = Filter::new(&PixelFilter {
            kind: FilterKind::Triangle,
            width: [2.0, 2.5],
        });
        assert!(f.in_pairs());
        assert_eq!(f.pair(TAP_STEPS / 2, 1).shift, THREE_TAPS);
        assert_ne!(f.pair(TAP_STEPS / 2, 0).shift, THREE_TAPS);
        for step in [0, 100, 1800, TAP_STEPS] {
            for axis in [0, 1] {
                let (pair, taps) = (f.pair(step, axis), f.tap_row(step, axis));
                let k = pair.shift as usize;
                assert_eq!(pair.weights, [taps[k], taps[k + 1]], "axis {axis}, {step}");
            }
        }
        // Wider or narrower filters are splatted tap by tap.
        assert!(!filter(FilterKind::CatmullRom, 4.0).in_pairs());
        assert!(!filter(FilterKind::Box, 1.0).in_pairs());
    }

    #[test]
    fn taps_are_the_weights_towards_the_reached_pixels() {
        for (kind, width) in [(FilterKind::Gaussian, 2.0), (FilterKind::CatmullRom, 4.0)] {
            let f = filter(kind, width);
            let m = f.margin()[0];
            for offset in [0.0, 0.013, 0.5, 0.77, 0.999, 1.0] {
                let taps = f.taps(offset, 0);
                assert_eq!(taps.len(), 2 * m as usize + 1);
                for (k, w) in (-m..=m).zip(taps) {
                    let exact = f.weight_1d(offset - 0.5 - k as f32, 0);
                    assert!((w - exact).abs() < 1e-3, "{kind:?} at {offset}, pixel {k}");
                }
                assert_eq!(f.taps(offset, 1), taps, "{kind:?}: y as x");
                // Found eight at a time, in a pixel far from the origin: the same rows.
                let corner = 1917.0;
                let coords = [offset, 0.5, 0.99, 0.2, 0.7, 0.01, 0.45, 0.6].map(|d| corner + d);
                // A whole run (one vector) and a short one (sample by sample).
                for run in [&coords[..], &coords[..3]] {
                    let steps = Filter::steps(run, corner);
                    for (c, &step) in run.iter().zip(&steps) {
                        assert_eq!(f.tap_row(step, 0), f.taps(c - corner, 0), "{kind:?} at {c}");
                    }
                }
            }
        }
        // Axes of different widths: each its own taps.
        let f = Filter::new(&PixelFilter {
            kind: FilterKind::Triangle,
            width: [2.0, 4.0],
        });
        assert_eq!((f.taps(0.25, 0).len(), f.taps(0.25, 1).len()), (3, 5));
        assert!((f.taps(0.25, 0)[1] - f.weight_1d(-0.25, 0)).abs() < 1e-3);
        assert!((f.taps(0.25, 1)[2] - f.weight_1d(-0.25, 1)).abs() < 1e-3);
    }
}
