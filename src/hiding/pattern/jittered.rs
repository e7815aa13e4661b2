//! The pattern for strata that are not powers of two (3 × 3, 5 × 5, 2 × 3): jittered strata in
//! (x, y), with time and lens each stratified over the pixel's samples through its own random
//! permutation, so every dimension is stratified but the pairs are not stratified together.

use glam::Vec2;

use super::{hash, pixel_hash, unit, Sample, LANES};

/// Element `i` of a random permutation of `0..n` chosen by `seed`, computed on its own (no
/// table): a hash that is a bijection on the smallest power-of-two range holding `n`, walked
/// until it lands inside `0..n` (Kensler 2013, "Correlated multi-jittered sampling").
fn permute(mut i: u32, n: u32, seed: u32) -> u32 {
    let w = u32::MAX >> (n - 1).max(1).leading_zeros();
    loop {
        i ^= seed;
        i = i.wrapping_mul(0xe170_893d);
        i ^= seed >> 16;
        i ^= (i & w) >> 4;
        i ^= seed >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= seed >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | seed >> 27);
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= w;
        i ^= i >> 5;
        if i < n {
            return (i + seed % n) % n;
        }
    }
}

/// Calls `visit` with the stratum (column, row), index and raster position of every sample of
/// pixel (`px`, `py`), whose hash is `pixel`, stratum by stratum.
#[inline(always)]
fn for_each_position(
    px: i32,
    py: i32,
    [nx, ny]: [u32; 2],
    pixel: u32,
    mut visit: impl FnMut(usize, usize, u32, Vec2),
) {
    let corner = Vec2::new(px as f32, py as f32);
    let scale = Vec2::new(1.0 / nx as f32, 1.0 / ny as f32);
    let (mut sx, mut sy) = (0, 0);
    for base in (0..nx * ny).step_by(LANES) {
        // The jitter of [`LANES`] samples hashed at once (vectorised), then placed one by one.
        let hx: [u32; LANES] = std::array::from_fn(|l| hash(pixel, base + l as u32, 0));
        let hy: [u32; LANES] = std::array::from_fn(|l| hash(pixel, base + l as u32, 1));
        for l in 0..LANES.min((nx * ny - base) as usize) {
            let jitter = Vec2::new(unit(hx[l]), unit(hy[l]));
            let position = corner + (Vec2::new(sx as f32, sy as f32) + jitter) * scale;
            visit(sx as usize, sy as usize, base + l as u32, position);
            sx += 1;
            if sx == nx {
                (sx, sy) = (0, sy + 1);
            }
        }
    }
}

/// The time and lens position of sample `k` of the `n = nx · ny` samples of the pixel whose
/// hash is `pixel` and whose time and lens permutations are chosen by `seeds`
/// ([`permutation_seeds`]); the lens position is 0 unless `lens`.
#[inline]
fn time_and_lens(
    pixel: u32,
    seeds: [u32; 2],
    k: u32,
    [nx, ny]: [u32; 2],
    lens: bool,
) -> (f32, Vec2) {
    let n = nx * ny;
    let jitter = |dim| unit(hash(pixel, k, dim));
    let time = (permute(k, n, seeds[0]) as f32 + jitter(2)) / n as f32;
    if !lens {
        return (time, Vec2::ZERO);
    }
    let l = permute(k, n, seeds[1]);
    let lens = Vec2::new(
        ((l % nx) as f32 + jitter(3)) / nx as f32,
        ((l / nx) as f32 + jitter(4)) / ny as f32,
    );
    (time, lens)
}

/// The seeds of the time and the lens permutations of the pixel whose hash is `pixel`.
fn permutation_seeds(pixel: u32) -> [u32; 2] {
    [hash(pixel, 0, 10), hash(pixel, 0, 11)]
}

/// Appends the `nx · ny` samples of pixel (`px`, `py`), sample `k` in stratum
/// (`k mod nx`, `k div nx`).
pub(super) fn pixel_samples(px: i32, py: i32, strata: [u32; 2], seed: u32, out: &mut Vec<Sample>) {
    let pixel = pixel_hash(px, py, seed);
    let seeds = permutation_seeds(pixel);
    for_each_position(px, py, strata, pixel, |_, _, k, position| {
        let (time, lens) = time_and_lens(pixel, seeds, k, strata, true);
        out.push(Sample {
            position,
            time,
            lens,
        });
    });
}

/// Calls `visit` with the stratum (column, row), raster position and index of every sample of
/// [`pixel_samples`], without making their times and lens positions.
#[inline]
pub(super) fn positions(
    px: i32,
    py: i32,
    strata: [u32; 2],
    seed: u32,
    mut visit: impl FnMut(usize, usize, Vec2, u16),
) {
    let pixel = pixel_hash(px, py, seed);
    for_each_position(px, py, strata, pixel, |sx, sy, k, position| {
        // At most 256 × 256 strata.
        visit(sx, sy, position, k as u16);
    });
}

/// Appends the time and lens position (0 unless `lens`) of the samples of pixel (`px`, `py`)
/// with indices `points`, as [`pixel_samples`] makes them.
pub(super) fn times_and_lenses(
    px: i32,
    py: i32,
    strata: [u32; 2],
    seed: u32,
    points: &[u16],
    lens: bool,
    out: &mut Vec<(f32, Vec2)>,
) {
    let pixel = pixel_hash(px, py, seed);
    let seeds = permutation_seeds(pixel);
    out.extend(
        points
            .iter()
            .map(|&k| time_and_lens(pixel, seeds, u32::from(k), strata, lens)),
    );
}

/// Writes the times of samples of pixel (`px`, `py`) into `runs` (runs of sample indices and
/// where their times go), as [`times_and_lenses`] makes them.
pub(super) fn times<'a>(
    px: i32,
    py: i32,
    strata: [u32; 2],
    seed: u32,
    runs: impl Iterator<Item = (&'a [u16], &'a mut [f32])>,
) {
    let pixel = pixel_hash(px, py, seed);
    let seeds = permutation_seeds(pixel);
    for (points, out) in runs {
        for (&k, out) in points.iter().zip(out) {
            *out = time_and_lens(pixel, seeds, u32::from(k), strata, false).0;
        }
    }
}
