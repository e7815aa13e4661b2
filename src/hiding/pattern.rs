//! The sample pattern: stratified, jittered, and the same for a pixel whichever bucket or
//! thread computes it.
//!
//! Patterns are made once per render for a square tile of pixels ([`SamplePattern`]) and repeat
//! across the image with the tile's period (128 pixels at 16 samples per pixel), so buckets copy
//! them instead of hashing anew.
//!
//! Pixel samples form an N × M grid of strata, each jittered. Every sample also gets a time in
//! [0, 1) and a lens position in [0, 1)², each stratified over the pixel's samples through its own
//! random permutation, so time, lens and position are stratified but uncorrelated. All values
//! come from a hash of (pixel, sample, dimension, seed).

use glam::Vec2;

/// One sample's coordinates in the dimensions the hider integrates over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Raster position.
    pub position: Vec2,
    /// Fraction of the way through the shutter interval.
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

#[inline]
fn unit(h: u32) -> f32 {
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Fills `p` with a random permutation of `0..n` for one pixel and dimension (Fisher-Yates on
/// the hash).
fn permutation(p: &mut Vec<u32>, n: usize, pixel: u32, dim: u32) {
    p.clear();
    p.extend(0..n as u32);
    for i in (1..n).rev() {
        let j = (hash(pixel, i as u32, dim) as usize) % (i + 1);
        p.swap(i, j);
    }
}

/// Writes the `nx · ny` samples of pixel (`px`, `py`) into `out`.
pub fn pixel_samples(px: i32, py: i32, nx: u32, ny: u32, seed: u32, out: &mut Vec<Sample>) {
    let n = (nx * ny) as usize;
    let (mut time_perm, mut lens_perm) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let pixel = pixel_hash(px, py, seed);
    permutation(&mut time_perm, n, pixel, 10);
    permutation(&mut lens_perm, n, pixel, 11);
    for k in 0..n as u32 {
        let (sx, sy) = (k % nx, k / nx);
        let jx = unit(hash(pixel, k, 0));
        let jy = unit(hash(pixel, k, 1));
        let position = Vec2::new(
            px as f32 + (sx as f32 + jx) / nx as f32,
            py as f32 + (sy as f32 + jy) / ny as f32,
        );
        let time = (time_perm[k as usize] as f32 + unit(hash(pixel, k, 2))) / n as f32;
        let l = lens_perm[k as usize];
        let lens = Vec2::new(
            ((l % nx) as f32 + unit(hash(pixel, k, 3))) / nx as f32,
            ((l / nx) as f32 + unit(hash(pixel, k, 4))) / ny as f32,
        );
        out.push(Sample {
            position,
            time,
            lens,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_stratified_in_every_dimension() {
        let mut s = Vec::new();
        pixel_samples(7, -3, 4, 4, 1, &mut s);
        assert_eq!(s.len(), 16);
        let mut pos_cells = [0; 16];
        let mut time_cells = [0; 16];
        let mut lens_cells = [0; 16];
        for x in &s {
            let fx = x.position.x - 7.0;
            let fy = x.position.y + 3.0;
            assert!((0.0..1.0).contains(&fx) && (0.0..1.0).contains(&fy));
            pos_cells[(fy * 4.0) as usize * 4 + (fx * 4.0) as usize] += 1;
            time_cells[(x.time * 16.0) as usize] += 1;
            lens_cells[(x.lens.y * 4.0) as usize * 4 + (x.lens.x * 4.0) as usize] += 1;
        }
        assert!(pos_cells.iter().all(|&c| c == 1));
        assert!(time_cells.iter().all(|&c| c == 1));
        assert!(lens_cells.iter().all(|&c| c == 1));
    }

    #[test]
    fn tiles_repeat_and_shrink_for_many_samples() {
        let p = SamplePattern::new([4, 4], 3);
        assert_eq!(p.pixel(5, 7), p.pixel(5 + 128, 7 - 128));
        assert_ne!(p.pixel(5, 7), p.pixel(6, 7));
        let mut direct = Vec::new();
        pixel_samples(5, 7, 4, 4, 3, &mut direct);
        assert!(
            (p.pixel(5, 7)[3].position + Vec2::new(5.0, 7.0) - direct[3].position).length() < 1e-5
        );
        let big = SamplePattern::new([64, 64], 0);
        assert!(big.samples.len() <= TILE_SAMPLE_BUDGET);
        assert_eq!(big.pixel(-1, -1).len(), 4096);
    }

    #[test]
    fn pattern_is_deterministic_and_varies_by_pixel_and_seed() {
        let (mut a, mut b, mut c, mut d) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        pixel_samples(3, 4, 2, 2, 0, &mut a);
        pixel_samples(3, 4, 2, 2, 0, &mut b);
        pixel_samples(4, 4, 2, 2, 0, &mut c);
        pixel_samples(3, 4, 2, 2, 9, &mut d);
        assert_eq!(a, b);
        assert_ne!(
            a[0].position - Vec2::new(3.0, 4.0),
            c[0].position - Vec2::new(4.0, 4.0)
        );
        assert_ne!(a, d);
    }
}

/// The samples of a tile of pixels, repeated across the image.
#[derive(Debug, Clone)]
pub struct SamplePattern {
    /// Tile edge in pixels (a power of two).
    tile: usize,
    /// Strata per pixel in x and y.
    strata: [u32; 2],
    /// Samples of every tile pixel, with positions relative to the pixel's corner.
    samples: Vec<Sample>,
}

/// Most samples a pattern tile holds; the tile shrinks for high sample counts.
const TILE_SAMPLE_BUDGET: usize = 1 << 18;

impl SamplePattern {
    /// The pattern for `strata` samples per pixel and `seed`.
    pub fn new(strata: [u32; 2], seed: u32) -> SamplePattern {
        let spp = (strata[0] * strata[1]).max(1) as usize;
        let mut tile = 128;
        while tile > 1 && tile * tile * spp > TILE_SAMPLE_BUDGET {
            tile /= 2;
        }
        let mut samples = Vec::with_capacity(tile * tile * spp);
        for y in 0..tile as i32 {
            for x in 0..tile as i32 {
                let start = samples.len();
                pixel_samples(x, y, strata[0], strata[1], seed, &mut samples);
                for s in &mut samples[start..] {
                    s.position -= Vec2::new(x as f32, y as f32);
                }
            }
        }
        SamplePattern {
            tile,
            strata,
            samples,
        }
    }

    /// Strata per pixel in x and y.
    pub fn strata(&self) -> [u32; 2] {
        self.strata
    }

    /// Samples per pixel.
    pub fn samples_per_pixel(&self) -> usize {
        (self.strata[0] * self.strata[1]) as usize
    }

    /// Index in [`SamplePattern::all`] of the first sample of pixel (`px`, `py`).
    pub fn first_sample(&self, px: i32, py: i32) -> usize {
        let t = self.tile as i32;
        (py.rem_euclid(t) * t + px.rem_euclid(t)) as usize * self.samples_per_pixel()
    }

    /// The samples of pixel (`px`, `py`), positions relative to the pixel's corner.
    pub fn pixel(&self, px: i32, py: i32) -> &[Sample] {
        let first = self.first_sample(px, py);
        &self.samples[first..first + self.samples_per_pixel()]
    }

    /// Every sample of the tile, pixel by pixel.
    pub fn all(&self) -> &[Sample] {
        &self.samples
    }
}
