//! The pattern for power-of-two strata: an Owen-scrambled net, scrambled anew for every pixel.
//!
//! A pixel's 2^m samples are the 2^m points of Sobol's (0, 2)-sequence in (x, y) with i / 2^m
//! as time, which together form a (0, m, 3)-net: every box of volume 2^−m whose sides are
//! power-of-two fractions of the pixel and the shutter (x-by-y strata, x-by-time, y-by-time,
//! and x-by-y-by-time) holds exactly one sample. The lens takes Sobol's next two dimensions,
//! so each lens coordinate is stratified into 2^m intervals, with time too, and pairs with x,
//! y and the other as (t, m, 2)-nets with t ≤ 2 (boxes of 2 or 4 samples). Each dimension is Owen-scrambled (a
//! nested random permutation of its binary digits, which keeps every one of these properties)
//! with seeds hashed from the pixel, so neighbouring pixels share no structure and the pattern
//! has no period. The scrambles act on bit-reversed values, where a hash whose every bit
//! depends only on lower bits is a nested permutation (Laine and Karras 2011, as Burley 2020
//! uses it; these constants are Vegdahl's 2021 improvement).

use glam::Vec2;

use super::{hash, pixel_hash, unit, Sample, LANES};

/// Sobol's direction numbers for one dimension from its primitive polynomial (degree `s`,
/// inner coefficients `a`) and initial numbers `m`, as Joe and Kuo tabulate them; bit-reversed,
/// as the scrambles use them.
const fn directions(s: usize, a: u32, m: &[u32]) -> [u32; 32] {
    let mut v = [0u32; 32];
    let mut k = 0;
    while k < 32 {
        v[k] = if k < s {
            m[k] << (31 - k)
        } else {
            let mut x = v[k - s] ^ (v[k - s] >> s);
            let mut j = 1;
            while j < s {
                if (a >> (s - 1 - j)) & 1 == 1 {
                    x ^= v[k - j];
                }
                j += 1;
            }
            x
        };
        k += 1;
    }
    let mut k = 0;
    while k < 32 {
        v[k] = v[k].reverse_bits();
        k += 1;
    }
    v
}

/// Direction numbers of Sobol's dimensions 1 (y), 2 and 3 (the lens), bit-reversed (dimension
/// 0, x, is the index itself).
const DIRECTIONS: [[u32; 32]; 3] = [
    directions(1, 0, &[1]),
    directions(2, 1, &[1, 3]),
    directions(3, 1, &[1, 3, 1]),
];

/// A nested uniform scramble of the bit-reversed value `x`: each output bit is its input bit
/// flipped by a hash of the lower (in the unreversed value: more significant) bits and `seed`.
#[inline]
fn scramble(mut x: u32, seed: u32) -> u32 {
    x ^= x.wrapping_mul(0x3d20_adea);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(0x0552_6c56);
    x ^= x.wrapping_mul(0x53a2_2864);
    x
}

/// The scrambled, bit-reversed values `s` as fractions, two per reversal: the low 16 bits of
/// each (the digits the net and its scramble define; 2^m ≤ 2^16 samples) reversed into its top
/// 16, and below them its high 16 bits, random functions of those digits, as jitter.
#[inline]
fn unreverse(s: [u32; 5]) -> [u32; 5] {
    let pair = |a: u32, b: u32| {
        let r = ((a & 0xffff) | (b << 16)).reverse_bits();
        [(r & 0xffff_0000) | (a >> 16), (r << 16) | (b >> 16)]
    };
    let [x, y] = pair(s[0], s[1]);
    let [t, u] = pair(s[2], s[3]);
    let v = (s[4].reverse_bits() & 0xffff_0000) | (s[4] >> 16);
    [x, y, t, u, v]
}

/// The scrambled, bit-reversed value `s` of one dimension as a fraction, as [`unreverse`]
/// makes it: for the dimensions made without x and y.
#[inline]
fn fraction(s: u32) -> u32 {
    (s.reverse_bits() & 0xffff_0000) | (s >> 16)
}

/// The top `bits` bits of `x` (0 when `bits` is 0), by two shifts that each stay below 32, so
/// that it vectorises lane by lane (a 64-bit shift did not).
#[inline]
fn top(x: u32, bits: u32) -> u32 {
    (x >> 1) >> (31 - bits)
}

/// Calls `visit` with the stratum, the point's index in the net and the scrambled coordinates,
/// as 32-bit fractions (x, y, time, lens u, lens v), of every sample of pixel (`px`, `py`) for
/// `2^a × 2^b` strata.
#[inline(always)]
fn for_each_sample(
    px: i32,
    py: i32,
    [a, b]: [u32; 2],
    seed: u32,
    mut visit: impl FnMut(usize, u32, [u32; 5]),
) {
    let m = a + b;
    let pixel = pixel_hash(px, py, seed);
    let seeds: [u32; 5] = std::array::from_fn(|d| hash(pixel, 0, d as u32));
    // Bit-reversed coordinates of the current point, walking the indices in Gray-code order so
    // each step flips one index bit.
    let mut r = [0u32; 5];
    for k in 0..1usize << m {
        if k > 0 {
            let c = k.trailing_zeros();
            r[0] ^= 1 << c;
            r[1] ^= DIRECTIONS[0][c as usize];
            r[2] ^= 1 << (m - 1 - c);
            r[3] ^= DIRECTIONS[1][c as usize];
            r[4] ^= DIRECTIONS[2][c as usize];
        }
        let v = unreverse(std::array::from_fn(|d| scramble(r[d], seeds[d])));
        visit(((top(v[1], b) << a) | top(v[0], a)) as usize, r[0], v);
    }
}

/// Sobol's y (dimension 1, bit-reversed) of the points 0 to [`LANES`] − 1: a block of points
/// `base + l` (`base` a multiple of [`LANES`]) has y `y(base) ^ LOW_Y[l]`, as y is linear in
/// the index's bits.
const LOW_Y: [u32; LANES] = {
    let mut y = [0u32; LANES];
    let mut l = 1;
    while l < LANES {
        y[l] = y[l & (l - 1)] ^ DIRECTIONS[0][l.trailing_zeros() as usize];
        l += 1;
    }
    y
};

/// Appends the samples of pixel (`px`, `py`) for `2^a × 2^b` strata (`log_strata` = [a, b]),
/// sample `k` in stratum (`k mod 2^a`, `k div 2^a`).
pub(super) fn pixel_samples(
    px: i32,
    py: i32,
    log_strata: [u32; 2],
    seed: u32,
    out: &mut Vec<Sample>,
) {
    let start = out.len();
    out.resize(
        start + (1 << (log_strata[0] + log_strata[1])),
        Sample::default(),
    );
    let corner = Vec2::new(px as f32, py as f32);
    for_each_sample(px, py, log_strata, seed, |stratum, _, v| {
        out[start + stratum] = Sample {
            position: corner + Vec2::new(unit(v[0]), unit(v[1])),
            time: unit(v[2]),
            lens: Vec2::new(unit(v[3]), unit(v[4])),
        };
    });
}

/// Calls `visit` with the slot (stratum row times `columns` plus stratum column), raster
/// position and index in the net of every sample of [`pixel_samples`], without making their
/// times and lens positions (what [`times_and_lenses`] makes from the index). Each point's
/// coordinates come from its index, not from a walk, so [`LANES`] points are scrambled, and
/// their slots made, at once; the values are those of [`pixel_samples`] bit for bit.
#[inline(always)]
pub(super) fn positions(
    px: i32,
    py: i32,
    [a, b]: [u32; 2],
    seed: u32,
    columns: u32,
    mut visit: impl FnMut(usize, Vec2, u16),
) {
    let n = 1u32 << (a + b);
    let pixel = pixel_hash(px, py, seed);
    let (sx, sy) = (hash(pixel, 0, 0), hash(pixel, 0, 1));
    let corner = Vec2::new(px as f32, py as f32);
    // The block's indices and their (unscrambled, bit-reversed) y, carried from block to block:
    // made from constants in every block, the first lanes' scrambles were simplified apart
    // from the rest and the vector split up.
    let (mut index, mut y_index): ([u32; LANES], _) = (std::array::from_fn(|l| l as u32), LOW_Y);
    let mut y_prev = 0;
    for base in (0..n).step_by(LANES) {
        // y of the block's first point: the direction numbers of its set bits.
        let (mut y0, mut bits) = (0u32, base);
        while bits != 0 {
            y0 ^= DIRECTIONS[0][bits.trailing_zeros() as usize];
            bits &= bits - 1;
        }
        y_index = std::array::from_fn(|l| y_index[l] ^ y0 ^ y_prev);
        y_prev = y0;
        // x is the index itself (bit-reversed); both scrambled and turned into fractions as
        // `unreverse` does, lane by lane.
        let x: [u32; LANES] = std::array::from_fn(|l| scramble(index[l], sx));
        let y: [u32; LANES] = std::array::from_fn(|l| scramble(y_index[l], sy));
        let r: [u32; LANES] =
            std::array::from_fn(|l| ((x[l] & 0xffff) | (y[l] << 16)).reverse_bits());
        let fx: [u32; LANES] = std::array::from_fn(|l| (r[l] & 0xffff_0000) | (x[l] >> 16));
        let fy: [u32; LANES] = std::array::from_fn(|l| (r[l] << 16) | (y[l] >> 16));
        let ux: [f32; LANES] = std::array::from_fn(|l| corner.x + unit(fx[l]));
        let uy: [f32; LANES] = std::array::from_fn(|l| corner.y + unit(fy[l]));
        // The slots lane by lane too (vectorised: two shifts, a multiply and an add).
        let slot: [u32; LANES] = std::array::from_fn(|l| top(fy[l], b) * columns + top(fx[l], a));
        // At most 2^16 points (256 × 256 strata); lane by lane, so each is stored from its lane.
        let point: [u16; LANES] = std::array::from_fn(|l| index[l] as u16);
        index = std::array::from_fn(|l| index[l] + LANES as u32);
        let mut place = |l: usize| visit(slot[l] as usize, Vec2::new(ux[l], uy[l]), point[l]);
        // A whole block in a loop of fixed length, which unrolls.
        if n as usize >= LANES {
            (0..LANES).for_each(place);
        } else {
            (0..n as usize).for_each(&mut place);
        }
    }
}

/// Appends the time and lens position of the samples of pixel (`px`, `py`) whose indices in the
/// net are `points` (as [`positions`] gives them), the same as [`pixel_samples`] makes, without
/// remaking their positions; the lens positions are 0 unless `lens`. Each coordinate is made
/// from its point's index directly, not by walking the net.
pub(super) fn times_and_lenses(
    px: i32,
    py: i32,
    log_strata: [u32; 2],
    seed: u32,
    points: &[u16],
    lens: bool,
    out: &mut Vec<(f32, Vec2)>,
) {
    let m = log_strata[0] + log_strata[1];
    let pixel = pixel_hash(px, py, seed);
    let seeds: [u32; 3] = std::array::from_fn(|d| hash(pixel, 0, d as u32 + 2));
    out.extend(points.iter().map(|&point| {
        let point = u32::from(point);
        let time = time(point, m, seeds[0]);
        if !lens {
            return (time, Vec2::ZERO);
        }
        // Sobol's dimensions 2 and 3 for this index: the direction numbers of its set bits.
        let (mut u, mut v, mut bits) = (0u32, 0u32, point);
        while bits != 0 {
            let c = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            u ^= DIRECTIONS[1][c];
            v ^= DIRECTIONS[2][c];
        }
        let lens = Vec2::new(
            unit(fraction(scramble(u, seeds[1]))),
            unit(fraction(scramble(v, seeds[2]))),
        );
        (time, lens)
    }));
}

/// The time of the point with index `point` in a net of 2^`m` points whose time scramble is
/// `seed`: the index reversed in m bits (the net's third dimension, bit-reversed), scrambled.
#[inline(always)]
fn time(point: u32, m: u32, seed: u32) -> f32 {
    // With m = 0 the only point is 0, whose reversal is 0 shifted by any amount.
    let reversed = point.reverse_bits().wrapping_shr(32 - m);
    unit(fraction(scramble(reversed, seed)))
}

/// Writes the times of samples of pixel (`px`, `py`) into `runs`, each a run of sample indices
/// in the net and where their times go, the same as [`times_and_lenses`] makes them:
/// [`LANES`] points at once, so the bit reversals and the scramble vectorise (a bucket whose
/// grids move through a pinhole needs only these).
#[inline]
pub(super) fn times<'a>(
    px: i32,
    py: i32,
    log_strata: [u32; 2],
    seed: u32,
    runs: impl Iterator<Item = (&'a [u16], &'a mut [f32])>,
) {
    let m = log_strata[0] + log_strata[1];
    let seed = hash(pixel_hash(px, py, seed), 0, 2);
    for (points, out) in runs {
        for (points, out) in points.chunks(LANES).zip(out.chunks_mut(LANES)) {
            let mut p = [0u32; LANES];
            for (p, &point) in p.iter_mut().zip(points) {
                *p = point.into();
            }
            let t: [f32; LANES] = std::array::from_fn(|l| time(p[l], m, seed));
            out.copy_from_slice(&t[..out.len()]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn top_is_the_top_bits() {
        let mut values = vec![0, 1, 0x7fff_ffff, 0x8000_0000, 0xffff_fffe, u32::MAX];
        values.extend((0..1000).map(super::super::mix));
        for x in values {
            for bits in 0..=16 {
                let want = (u64::from(x) >> (32 - bits)) as u32;
                assert_eq!(top(x, bits), want, "{x:#x}, {bits} bits");
            }
        }
    }
}
