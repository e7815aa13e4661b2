//! The sample positions area and dome lights draw on: a (0, 2)-sequence in [0, 1)² (van der
//! Corput's radical inverse against Sobol's second dimension), digitally scrambled per shading
//! point so that neighbours do not share their errors.
//!
//! Every run of 2^m of its points starting at a multiple of 2^m is a (0, m, 2)-net: stratified
//! in every elementary interval of area 2^−m (an XOR scramble keeps that), so the first N
//! samples of a point are as stratified as N samples can be, and taking the sequence on to a
//! multiple of N (more samples in a penumbra) keeps the whole set stratified.

use glam::Vec2;

/// A point's scrambled copy of the sequence.
#[derive(Debug, Clone, Copy)]
pub struct SampleSequence {
    /// XOR masks of the two dimensions.
    scramble: [u32; 2],
}

impl SampleSequence {
    /// The sequence scrambled by `seed` (a hash of the point and the light).
    pub fn scrambled(seed: u32) -> SampleSequence {
        SampleSequence {
            scramble: [seed, hash(seed)],
        }
    }

    /// Point `k` of the sequence, in [0, 1)².
    #[inline]
    pub fn at(&self, k: u32) -> Vec2 {
        Vec2::new(
            to_unit(k.reverse_bits() ^ self.scramble[0]),
            to_unit(sobol_second(k) ^ self.scramble[1]),
        )
    }
}

/// Sobol's second dimension (the generator matrix of the polynomial x + 1) as 32 bits of a
/// fraction.
fn sobol_second(mut k: u32) -> u32 {
    let mut v = 1u32 << 31;
    let mut bits = 0;
    while k != 0 {
        if k & 1 != 0 {
            bits ^= v;
        }
        k >>= 1;
        v ^= v >> 1;
    }
    bits
}

/// The top 24 bits of a 32-bit fraction as a number in [0, 1).
fn to_unit(bits: u32) -> f32 {
    (bits >> 8) as f32 / (1u32 << 24) as f32
}

/// A 32-bit integer hash (Wellons' lowbias32).
pub fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether points `from..from + 2^m` of `s` put exactly one point in every elementary
    /// interval of area 2^−m (every split of m bits between the two axes).
    fn is_net(s: &SampleSequence, from: u32, m: u32) -> bool {
        (0..=m).all(|bits_x| {
            let (nx, ny) = (1usize << bits_x, 1usize << (m - bits_x));
            let mut cells = vec![0; nx * ny];
            for k in from..from + (1 << m) {
                let u = s.at(k);
                cells[(u.y * ny as f32) as usize * nx + (u.x * nx as f32) as usize] += 1;
            }
            cells.iter().all(|&c| c == 1)
        })
    }

    #[test]
    fn every_scrambled_run_of_a_power_of_two_is_a_net() {
        for seed in [0, 1, 0xdead_beef, 12345] {
            let s = SampleSequence::scrambled(seed);
            // The first 16 (a point's first pass), the next 48 as the penumbra's refinement
            // adds them (16..32 and 32..64 each a net), and all 64 together.
            assert!(is_net(&s, 0, 4));
            assert!(is_net(&s, 16, 4) && is_net(&s, 32, 5));
            assert!(is_net(&s, 0, 6));
            assert!(is_net(&s, 0, 8));
        }
    }

    #[test]
    fn scrambles_differ_between_points() {
        let a = SampleSequence::scrambled(hash(1)).at(0);
        let b = SampleSequence::scrambled(hash(2)).at(0);
        assert!((a - b).length() > 1e-3);
    }
}
