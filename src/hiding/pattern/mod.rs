//! The sample pattern: each pixel's samples in (x, y, time, lens), stratified in all of them
//! together when the strata counts are powers of two, the same for a pixel whichever bucket or
//! thread computes it, and with no period across the image.
//!
//! A bucket makes the samples of the pixels it needs when it needs them
//! ([`SamplePattern::pixel`]): they depend only on the pixel, the strata and the seed, all
//! values coming from hashes of (pixel, seed). When both strata counts are powers of two the
//! samples are an Owen-scrambled net (`net.rs`): x, y and time are stratified together in
//! every power-of-two split, and the lens is stratified with them (the motion-blurred and
//! defocused edges of `tools/bench_pattern.sh` converge faster for it). Other counts get
//! jittered x-by-y strata with time and lens each stratified apart (`jittered.rs`). Either
//! way, sample `k` of a pixel lies in its stratum (`k mod nx`, `k div nx`), which the hider
//! uses to find the samples a micropolygon can reach.

mod jittered;
mod net;

use glam::Vec2;

/// Samples whose positions are made at once, lane by lane (one AVX register of `u32`): the
/// hashes and scrambles vectorise.
const LANES: usize = 8;

/// One sample's coordinates in the dimensions the hider integrates over.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sample {
    /// Raster position.
    pub position: Vec2,
    /// Fraction of the way through the shutter interval, in [0, 1).
    pub time: f32,
    /// Position on the lens, in [0, 1)².
    pub lens: Vec2,
}

/// A well-mixed 32-bit hash (the "lowbias32" finaliser).
#[inline]
fn mix(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

/// The hash of one pixel, from which all its samples' values are drawn.
#[inline]
fn pixel_hash(px: i32, py: i32, seed: u32) -> u32 {
    let h = mix(seed ^ 0x9e37_79b9);
    let h = mix(h ^ px as u32);
    mix(h ^ (py as u32).wrapping_mul(0x85eb_ca6b))
}

/// A value for sample `index`, dimension `dim`, of the pixel with hash `pixel`.
#[inline]
fn hash(pixel: u32, index: u32, dim: u32) -> u32 {
    mix(pixel ^ index.wrapping_mul(0xc2b2_ae35) ^ dim.wrapping_mul(0x27d4_eb2f))
}

/// The top 24 bits of `h` as a fraction in [0, 1).
#[inline]
fn unit(h: u32) -> f32 {
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// How every pixel's samples are made: the strata and the seed.
#[derive(Debug, Clone)]
pub struct SamplePattern {
    /// Strata per pixel in x and y.
    strata: [u32; 2],
    /// The render's seed: another seed moves every sample.
    seed: u32,
}

impl SamplePattern {
    /// The pattern for `strata` samples per pixel (each 1 to 256) and `seed`.
    pub fn new(strata: [u32; 2], seed: u32) -> SamplePattern {
        let [nx, ny] = strata;
        assert!(
            (1..=256).contains(&nx) && (1..=256).contains(&ny),
            "strata {strata:?} outside 1 to 256"
        );
        SamplePattern { strata, seed }
    }

    /// Strata per pixel in x and y.
    pub fn strata(&self) -> [u32; 2] {
        self.strata
    }

    /// Samples per pixel.
    pub fn samples_per_pixel(&self) -> usize {
        (self.strata[0] * self.strata[1]) as usize
    }

    /// Appends the samples of pixel (`px`, `py`) to `out`, at raster positions, stratum by
    /// stratum (row-major).
    pub fn pixel(&self, px: i32, py: i32, out: &mut Vec<Sample>) {
        match self.log_strata() {
            Some(log) => net::pixel_samples(px, py, log, self.seed, out),
            None => jittered::pixel_samples(px, py, self.strata, self.seed, out),
        }
    }

    /// Calls `visit` with the slot, raster position and index in the pixel's pattern of each of
    /// [`SamplePattern::pixel`]'s samples, in no set order: positions are all that still
    /// geometry needs, and cheaper to make alone; the index is what
    /// [`SamplePattern::times_and_lenses`] makes the rest from. A sample's slot is its stratum
    /// row times `columns` plus its stratum column (a bucket's rows of strata are `columns`
    /// apart; `columns` ≥ the strata in x, and the slots fit in `u32`, as the buffer's sample
    /// indices do), so the caller stores each sample where it wants it with no copy between.
    #[inline]
    pub fn positions(
        &self,
        px: i32,
        py: i32,
        columns: u32,
        mut visit: impl FnMut(usize, Vec2, u16),
    ) {
        match self.log_strata() {
            Some(log) => net::positions(px, py, log, self.seed, columns, visit),
            None => jittered::positions(px, py, self.strata, self.seed, |sx, sy, p, point| {
                visit(sy * columns as usize + sx, p, point)
            }),
        }
    }

    /// Appends to `out` the time and lens position of each sample of pixel (`px`, `py`) whose
    /// index is in `points` (as [`SamplePattern::positions`] gives them), the same as
    /// [`SamplePattern::pixel`] makes; the lens positions are 0 unless `lens`. Only the
    /// dimensions asked for are made, so a bucket with moving grids and a pinhole makes one
    /// coordinate per sample, not five.
    pub fn times_and_lenses(
        &self,
        px: i32,
        py: i32,
        points: &[u16],
        lens: bool,
        out: &mut Vec<(f32, Vec2)>,
    ) {
        match self.log_strata() {
            Some(log) => net::times_and_lenses(px, py, log, self.seed, points, lens, out),
            None => jittered::times_and_lenses(px, py, self.strata, self.seed, points, lens, out),
        }
    }

    /// Writes the times of samples of pixel (`px`, `py`) into `runs`, each a run of their
    /// indices (as [`SamplePattern::positions`] gives them) and where their times go: the same
    /// as [`SamplePattern::times_and_lenses`] makes and cheaper (several at once, the pixel's
    /// hash made once for all its runs), what a bucket needs whose grids move through a
    /// pinhole.
    #[inline]
    pub fn times<'a>(
        &self,
        px: i32,
        py: i32,
        runs: impl Iterator<Item = (&'a [u16], &'a mut [f32])>,
    ) {
        match self.log_strata() {
            Some(log) => net::times(px, py, log, self.seed, runs),
            None => jittered::times(px, py, self.strata, self.seed, runs),
        }
    }

    /// The base-2 logarithms of the strata when both are powers of two (the net's case).
    fn log_strata(&self) -> Option<[u32; 2]> {
        let [nx, ny] = self.strata;
        (nx.is_power_of_two() && ny.is_power_of_two())
            .then(|| [nx.trailing_zeros(), ny.trailing_zeros()])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(pattern: &SamplePattern, px: i32, py: i32) -> Vec<Sample> {
        let mut out = Vec::new();
        pattern.pixel(px, py, &mut out);
        out
    }

    /// The samples of pixel (`px`, `py`) as fractions: offset in the pixel, time, lens.
    fn points(pattern: &SamplePattern, px: i32, py: i32) -> Vec<[f32; 5]> {
        samples(pattern, px, py)
            .iter()
            .map(|s| {
                let p = s.position - Vec2::new(px as f32, py as f32);
                [p.x, p.y, s.time, s.lens.x, s.lens.y]
            })
            .collect()
    }

    /// Whether `points` in dimensions `dims` form a (t, m, s)-net in base 2: every box whose
    /// sides along `dims` are 2^−e (the e summing to m − t) holds exactly 2^t points (any 2^m
    /// points do when t ≥ m).
    fn is_net(points: &[[f32; 5]], dims: &[usize], m: u32, t: u32) -> bool {
        let t = t.min(m);
        fn splits(left: u32, parts: usize) -> Vec<Vec<u32>> {
            if parts == 1 {
                return vec![vec![left]];
            }
            (0..=left)
                .flat_map(|e| {
                    splits(left - e, parts - 1)
                        .into_iter()
                        .map(move |mut rest| {
                            rest.push(e);
                            rest
                        })
                })
                .collect()
        }
        splits(m - t, dims.len()).iter().all(|e| {
            let mut counts = vec![0u32; 1 << (m - t)];
            for p in points {
                let cell = dims.iter().zip(e).fold(0, |cell, (&d, &e)| {
                    let c = (p[d] * (1u32 << e) as f32) as usize;
                    assert!(c < 1 << e, "coordinate {} outside [0, 1)", p[d]);
                    (cell << e) | c
                });
                counts[cell] += 1;
            }
            counts.iter().all(|&c| c == 1 << t)
        })
    }

    /// Every strata shape the tests try that the net makes (both counts powers of two).
    const NET_STRATA: [[u32; 2]; 9] = [
        [1, 1],
        [2, 1],
        [1, 4],
        [2, 2],
        [4, 4],
        [2, 8],
        [8, 8],
        [16, 16],
        [64, 64],
    ];

    #[test]
    fn power_of_two_strata_stratify_x_y_and_time_together() {
        for strata in NET_STRATA {
            let pattern = SamplePattern::new(strata, 7);
            let m = pattern.samples_per_pixel().trailing_zeros();
            // Pixels next to the origin, where a raster position holds every bit of its offset
            // in the pixel.
            for (px, py) in [(0, 0), (-1, -1), (-1, 0)] {
                let p = points(&pattern, px, py);
                assert_eq!(p.len(), pattern.samples_per_pixel());
                for (k, s) in p.iter().enumerate() {
                    let cell = [
                        (s[0] * strata[0] as f32) as usize,
                        (s[1] * strata[1] as f32) as usize,
                    ];
                    let k = k as u32;
                    assert_eq!(cell, [(k % strata[0]) as usize, (k / strata[0]) as usize]);
                }
                // A (0, m, 3)-net: one sample in every x-by-y-by-time box of volume 2^-m, so
                // in every x-by-y, x-by-time and y-by-time split and every time interval.
                assert!(is_net(&p, &[0, 1, 2], m, 0), "{strata:?} at ({px}, {py})");
            }
        }
    }

    #[test]
    fn lens_is_stratified_with_time_and_nearly_with_position() {
        for strata in NET_STRATA {
            let pattern = SamplePattern::new(strata, 3);
            let m = pattern.samples_per_pixel().trailing_zeros();
            for (px, py) in [(0, 0), (0, -1)] {
                let p = points(&pattern, px, py);
                let pair = |a, b, t| is_net(&p, &[a, b], m, t);
                // Each lens coordinate is stratified with time into 2^m boxes...
                assert!(pair(2, 3, 0) && pair(2, 4, 0), "{strata:?}");
                // ... and with x and y into 2^(m-1) or 2^(m-2) boxes of 2 or 4 samples each,
                // as is the lens itself.
                assert!(pair(0, 3, 1) && pair(1, 3, 1), "{strata:?}");
                assert!(
                    pair(0, 4, 2) && pair(1, 4, 2) && pair(3, 4, 2),
                    "{strata:?}"
                );
            }
        }
    }

    #[test]
    fn other_strata_are_jittered_with_time_and_lens_stratified() {
        for strata in [[3, 3], [5, 5], [2, 3], [3, 1], [7, 2], [6, 6]] {
            let pattern = SamplePattern::new(strata, 1);
            let n = pattern.samples_per_pixel();
            let p = points(&pattern, -4, 9);
            assert_eq!(p.len(), n);
            let (mut times, mut lenses) = (vec![0; n], vec![0; n]);
            for (k, s) in p.iter().enumerate() {
                let k = k as u32;
                let cell = |x: f32, n: u32| (x * n as f32) as u32;
                assert_eq!(
                    [cell(s[0], strata[0]), cell(s[1], strata[1])],
                    [k % strata[0], k / strata[0]]
                );
                times[cell(s[2], n as u32) as usize] += 1;
                lenses[(cell(s[4], strata[1]) * strata[0] + cell(s[3], strata[0])) as usize] += 1;
            }
            assert!(times.iter().all(|&c| c == 1), "{strata:?}: {times:?}");
            assert!(lenses.iter().all(|&c| c == 1), "{strata:?}: {lenses:?}");
        }
    }

    #[test]
    fn positions_then_times_and_lenses_are_the_samples() {
        for strata in [[4, 4], [2, 8], [8, 8], [3, 3], [1, 1], [16, 16]] {
            let pattern = SamplePattern::new(strata, 11);
            for (px, py) in [(-3, 8), (700, 2)] {
                let n = pattern.samples_per_pixel();
                let (mut positions, mut points) = (vec![Vec2::NAN; n], vec![u16::MAX; n]);
                pattern.positions(px, py, strata[0], |k, position, point| {
                    assert!(points[k] == u16::MAX, "{strata:?}: stratum {k} twice");
                    (positions[k], points[k]) = (position, point);
                });
                // Rows of strata `columns` apart, as a bucket lays them out: the same samples
                // at slot (row · columns + column).
                let columns = strata[0] * 3 + 1;
                let mut slots = vec![None; ((strata[1] - 1) * columns + strata[0]) as usize];
                pattern.positions(px, py, columns, |at, position, point| {
                    assert!(slots[at].replace((position, point)).is_none(), "{strata:?}");
                });
                for (k, (&position, &point)) in positions.iter().zip(&points).enumerate() {
                    let at = k / strata[0] as usize * columns as usize + k % strata[0] as usize;
                    assert_eq!(
                        slots[at],
                        Some((position, point)),
                        "{strata:?}: stratum {k}"
                    );
                }
                let want = samples(&pattern, px, py);
                let got: Vec<Vec2> = want.iter().map(|s| s.position).collect();
                assert_eq!(positions, got, "{strata:?}");
                // In runs of every length up to 3, as a bucket's stratum rows give them.
                let mut times = vec![f32::NAN; n];
                let runs = points.chunks(3).zip(times.chunks_mut(3));
                pattern.times(px, py, runs);
                for (time, s) in times.iter().zip(&want) {
                    assert_eq!(time.to_bits(), s.time.to_bits(), "{strata:?}");
                }
                for lens in [false, true] {
                    let mut made = Vec::new();
                    pattern.times_and_lenses(px, py, &points, lens, &mut made);
                    assert_eq!(made.len(), want.len());
                    for (&(time, l), s) in made.iter().zip(&want) {
                        assert_eq!(time.to_bits(), s.time.to_bits(), "{strata:?}");
                        let l_want = if lens { s.lens } else { Vec2::ZERO };
                        assert_eq!(l, l_want, "{strata:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn pattern_is_deterministic_and_has_no_period() {
        for strata in [[4, 4], [3, 3]] {
            let pattern = SamplePattern::new(strata, 0);
            assert_eq!(samples(&pattern, 3, 4), samples(&pattern, 3, 4));
            assert_ne!(
                samples(&SamplePattern::new(strata, 9), 3, 4),
                samples(&pattern, 3, 4)
            );
            // No pixel repeats (5, 7)'s samples, relative to its corner, at any offset along a
            // row or a column up to 1024 pixels (the old pattern repeated every 128).
            let here = points(&pattern, 5, 7);
            for d in 1..=1024 {
                assert_ne!(
                    points(&pattern, 5 + d, 7),
                    here,
                    "{strata:?}: period {d} in x"
                );
                assert_ne!(
                    points(&pattern, 5, 7 + d),
                    here,
                    "{strata:?}: period {d} in y"
                );
            }
            assert_ne!(points(&pattern, 5 + 128, 7 + 128), here);
        }
    }

    #[test]
    fn neighbouring_pixels_are_uncorrelated() {
        // The correlation of each coordinate of a sample (x and y: its offset in its stratum)
        // with the same sample's in the pixel to the right and the pixel below, over 64 × 64
        // pixels: near zero when the pixels' scrambles are independent.
        let pattern = SamplePattern::new([4, 4], 2);
        let grid: Vec<Vec<[f32; 5]>> = (0..65 * 65)
            .map(|i| points(&pattern, i % 65, i / 65))
            .collect();
        for d in 0..5 {
            for (dx, dy) in [(1, 0), (0, 1)] {
                let (mut sab, mut sa, mut sb, mut saa, mut sbb, mut n) =
                    (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
                for y in 0..64 {
                    for x in 0..64 {
                        let (p, q) = (&grid[y * 65 + x], &grid[(y + dy) * 65 + x + dx]);
                        for (a, b) in p.iter().zip(q) {
                            let c = |p: &[f32; 5]| match d {
                                0 | 1 => f64::from(p[d] * 4.0).fract(),
                                _ => f64::from(p[d]),
                            };
                            let (a, b) = (c(a), c(b));
                            (sab, sa, sb, saa, sbb, n) = (
                                sab + a * b,
                                sa + a,
                                sb + b,
                                saa + a * a,
                                sbb + b * b,
                                n + 1.0,
                            );
                        }
                    }
                }
                let cov = sab / n - sa / n * sb / n;
                let r = cov / ((saa / n - (sa / n).powi(2)) * (sbb / n - (sb / n).powi(2))).sqrt();
                assert!(
                    r.abs() < 0.03,
                    "dimension {d}, neighbour ({dx}, {dy}): correlation {r}"
                );
            }
        }
    }
}
