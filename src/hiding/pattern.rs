//! The sample pattern: stratified, jittered, and the same for a pixel whichever bucket or
//! thread computes it.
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

#[inline]
fn hash(px: i32, py: i32, index: u32, dim: u32, seed: u32) -> u32 {
    let mut h = mix(seed ^ 0x9e37_79b9);
    h = mix(h ^ px as u32);
    h = mix(h ^ (py as u32).wrapping_mul(0x85eb_ca6b));
    h = mix(h ^ index.wrapping_mul(0xc2b2_ae35));
    mix(h ^ dim.wrapping_mul(0x27d4_eb2f))
}

#[inline]
fn unit(h: u32) -> f32 {
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// A random permutation of `0..n` for one pixel and dimension (Fisher-Yates on the hash).
fn permutation(n: usize, px: i32, py: i32, dim: u32, seed: u32) -> Vec<u32> {
    let mut p: Vec<u32> = (0..n as u32).collect();
    for i in (1..n).rev() {
        let j = (hash(px, py, i as u32, dim, seed) as usize) % (i + 1);
        p.swap(i, j);
    }
    p
}

/// Writes the `nx · ny` samples of pixel (`px`, `py`) into `out`.
pub fn pixel_samples(px: i32, py: i32, nx: u32, ny: u32, seed: u32, out: &mut Vec<Sample>) {
    let n = (nx * ny) as usize;
    let time_perm = permutation(n, px, py, 10, seed);
    let lens_perm = permutation(n, px, py, 11, seed);
    for k in 0..n as u32 {
        let (sx, sy) = (k % nx, k / nx);
        let jx = unit(hash(px, py, k, 0, seed));
        let jy = unit(hash(px, py, k, 1, seed));
        let position = Vec2::new(
            px as f32 + (sx as f32 + jx) / nx as f32,
            py as f32 + (sy as f32 + jy) / ny as f32,
        );
        let time = (time_perm[k as usize] as f32 + unit(hash(px, py, k, 2, seed))) / n as f32;
        let l = lens_perm[k as usize];
        let lens = Vec2::new(
            ((l % nx) as f32 + unit(hash(px, py, k, 3, seed))) / nx as f32,
            ((l / nx) as f32 + unit(hash(px, py, k, 4, seed))) / ny as f32,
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
