//! Filtered lookups in a [`MipMap`]: a footprint's probes, and lookups for many points at once.
//!
//! A footprint is the parallelogram spanned by two texture-space vectors (one pixel's, or one
//! grid step's, image in the texture), measured by its sides as pbrt-v4 measures them. The
//! lookup takes trilinear probes spread evenly along the longer side, as many as it is long in
//! shorter sides (rounded up, but 1 for a footprint up to 1.1 times as long as it is wide), at
//! most [`MAX_ANISOTROPY`], and never closer together than a texel of the finest level (closer
//! ones would read the same four texels: this is what spares most probes where textures are
//! magnified). The level is the one whose texels match the shorter side.
//! (Tried and dropped: measuring the footprint's ellipse — singular values, which see a sheared
//! parallelogram's true width — took 1.7 times the probes on the textured teapot; rounding the
//! count to the nearest whole number with the level raised to the probes' spacing blurred a
//! cut-out's edge past what `tests/transparency.rs` allows.)
//!
//! [`MipMap::filtered_many`] does this for a whole grid's points (structure of arrays in,
//! colours out): the per-texture work — which texel format and colour decoding, the levels'
//! sizes, the wrap modes — is settled once per call, the footprints' probes are worked out in
//! one loop over plain arrays, and the bilinear taps of each probe are weighted sums of four
//! RGBA texels.

use std::sync::LazyLock;

use glam::{Vec2, Vec4};
use reyes_scene::Wrap;

use super::decode::Texels;
use super::mipmap::{srgb_to_linear, Level, MipMap};

/// Most probes along a footprint's major axis; footprints longer than this many times their
/// width are blurred along the minor axis rather than probed more.
pub const MAX_ANISOTROPY: f32 = 16.0;

/// A footprint longer than this many probe spacings past a whole number of them is probed
/// once more.
const ROUND_UP_PAST: f32 = 0.1;

/// sRGB-encoded byte → linear value.
static SRGB_TO_LINEAR: LazyLock<[f32; 256]> =
    LazyLock::new(|| std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0)));

/// `x` rounded down, inline: `f32::floor` is a library call on x86-64 without SSE4.1 (12 % of
/// a textured grid's lookup instructions). |x| is clamped to 2³⁰ first (a coordinate that far
/// out has no fraction left at f32 precision), so the whole part fits an `i32`.
#[inline]
fn floor(x: f32) -> f32 {
    const LIMIT: f32 = (1u32 << 30) as f32;
    let x = x.clamp(-LIMIT, LIMIT);
    let whole = x as i32 as f32;
    if whole > x {
        whole - 1.0
    } else {
        whole
    }
}

/// How one footprint is filtered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Probes {
    /// Trilinear probes, spread evenly along `major`.
    pub count: u32,
    /// Their level (continuous; 0 is the finest, past the coarsest clamps to it).
    pub lod: f32,
    /// The footprint's major axis in texture coordinates: probe k is at
    /// centre + major · ((k + ½)/count − ½).
    pub major: Vec2,
}

/// The probes filtering the footprint with axes `a` and `b` (texture coordinates) in a texture
/// of `texels` (width, height) texels.
pub(super) fn probes(a: Vec2, b: Vec2, texels: Vec2) -> Probes {
    let (ta, tb) = (a * texels, b * texels);
    // The footprint's sides in texels, longer first (as pbrt-v4 measures them).
    let (major, major_len, minor_len) = if ta.length_squared() >= tb.length_squared() {
        (a, ta.length(), tb.length())
    } else {
        (b, tb.length(), ta.length())
    };
    if !(major_len.is_finite() && minor_len.is_finite()) {
        // A footprint without bound: the coarsest level, the whole texture's mean.
        return Probes {
            count: 1,
            lod: f32::INFINITY,
            major: Vec2::ZERO,
        };
    }
    let minor_len = minor_len.max(major_len / MAX_ANISOTROPY);
    // Probes closer than a texel of the finest level read the same texels, which bilinear
    // interpolation already reconstructs between: a footprint narrower than a texel is probed
    // a texel apart.
    let count = (major_len / minor_len.max(1.0) + (1.0 - ROUND_UP_PAST))
        .floor()
        .clamp(1.0, MAX_ANISOTROPY);
    Probes {
        count: count as u32,
        lod: minor_len.max(1e-6).log2(),
        major,
    }
}

/// How texels of one format become linear RGBA.
trait Format {
    /// A stored texel.
    type Texel: Copy;
    /// The level's texels (every level of a map has its first level's format).
    fn texels(level: &Level) -> &[Self::Texel];
    /// A texel's linear straight RGBA.
    fn linear(&self, texel: Self::Texel) -> Vec4;
}

/// 8-bit sRGB-encoded colour, linear alpha.
struct Srgb8(&'static [f32; 256]);
/// 8-bit linear values.
struct Linear8;
/// 32-bit linear floats.
struct Float32;

impl Format for Srgb8 {
    type Texel = [u8; 4];
    #[inline]
    fn texels(level: &Level) -> &[[u8; 4]] {
        match &level.texels {
            Texels::Bytes(t) => t,
            Texels::Floats(_) => &[],
        }
    }
    #[inline]
    fn linear(&self, [r, g, b, a]: [u8; 4]) -> Vec4 {
        let lut = self.0;
        Vec4::new(
            lut[r as usize],
            lut[g as usize],
            lut[b as usize],
            a as f32 * (1.0 / 255.0),
        )
    }
}

impl Format for Linear8 {
    type Texel = [u8; 4];
    #[inline]
    fn texels(level: &Level) -> &[[u8; 4]] {
        Srgb8::texels(level)
    }
    #[inline]
    fn linear(&self, [r, g, b, a]: [u8; 4]) -> Vec4 {
        Vec4::new(r as f32, g as f32, b as f32, a as f32) * (1.0 / 255.0)
    }
}

impl Format for Float32 {
    type Texel = [f32; 4];
    #[inline]
    fn texels(level: &Level) -> &[[f32; 4]] {
        match &level.texels {
            Texels::Floats(t) => t,
            Texels::Bytes(_) => &[],
        }
    }
    #[inline]
    fn linear(&self, texel: [f32; 4]) -> Vec4 {
        Vec4::from_array(texel)
    }
}

/// A level as lookups read it: its texels in one format and its size.
struct Plane<'a, T> {
    texels: &'a [T],
    width: usize,
    height: usize,
    /// Width and height as floats.
    size: Vec2,
}

/// One map's lookups in one texel format: everything settled once per call.
struct Sampler<'a, F: Format, const ASSOCIATED: bool> {
    format: F,
    planes: Vec<Plane<'a, F::Texel>>,
    wrap: [Wrap; 2],
}

impl<F: Format, const ASSOCIATED: bool> Sampler<'_, F, ASSOCIATED> {
    /// Linear RGBA of a texel, premultiplied when the map is associated.
    #[inline]
    fn texel(&self, texel: F::Texel) -> Vec4 {
        let v = self.format.linear(texel);
        if ASSOCIATED {
            (v.truncate() * v.w).extend(v.w)
        } else {
            v
        }
    }

    /// Bilinear lookup in level `l` at `st`.
    #[inline]
    fn bilinear(&self, l: usize, st: Vec2) -> Vec4 {
        let plane = &self.planes[l];
        let (w, h) = (plane.width, plane.height);
        let xy = st * plane.size - Vec2::splat(0.5);
        let corner = Vec2::new(floor(xy.x), floor(xy.y));
        let f = xy - corner;
        let (xi, yi) = (corner.x as i64, corner.y as i64);
        // Inside the image (the usual case) no texel needs wrapping.
        let (xa, xb, ya, yb) = if xi >= 0 && yi >= 0 && xi + 1 < w as i64 && yi + 1 < h as i64 {
            let (x, y) = (xi as usize, yi as usize);
            (x, x + 1, y, y + 1)
        } else {
            (
                wrap_index(xi, w, self.wrap[0]),
                wrap_index(xi + 1, w, self.wrap[0]),
                wrap_index(yi, h, self.wrap[1]),
                wrap_index(yi + 1, h, self.wrap[1]),
            )
        };
        let t = plane.texels;
        let (row_a, row_b) = (ya * w, yb * w);
        let (wx, wy) = (f.x, f.y);
        self.texel(t[row_a + xa]) * ((1.0 - wx) * (1.0 - wy))
            + self.texel(t[row_a + xb]) * (wx * (1.0 - wy))
            + self.texel(t[row_b + xa]) * ((1.0 - wx) * wy)
            + self.texel(t[row_b + xb]) * (wx * wy)
    }

    /// Trilinear lookup at `st` and continuous level `lod`, before the colour is made
    /// straight.
    #[inline]
    fn trilinear(&self, st: Vec2, lod: f32) -> Vec4 {
        let top = (self.planes.len() - 1) as f32;
        let lod = lod.clamp(0.0, top);
        let l0 = lod.floor();
        let f = lod - l0;
        let a = self.bilinear(l0 as usize, st);
        if f == 0.0 {
            a
        } else {
            a.lerp(self.bilinear(l0 as usize + 1, st), f)
        }
    }

    /// The footprint's filtered value, before the colour is made straight.
    #[inline]
    fn filter(&self, st: Vec2, p: Probes) -> Vec4 {
        if p.count == 1 {
            return self.trilinear(st, p.lod);
        }
        let n = p.count as f32;
        let step = p.major / n;
        let first = st + step * 0.5 - p.major * 0.5;
        let mut sum = Vec4::ZERO;
        for k in 0..p.count {
            sum += self.trilinear(first + step * k as f32, p.lod);
        }
        sum / n
    }

    /// Filters the points at `st` with `probes` into `out`, straight; returns the
    /// probes taken. Points whose coordinates are not finite read zero.
    fn filter_all(&self, map: &MipMap, st: &[Vec2], probes: &[Probes], out: &mut [Vec4]) -> u64 {
        let mut taken = 0u64;
        for ((o, p), &st) in out.iter_mut().zip(probes).zip(st) {
            *o = if st.is_finite() {
                taken += u64::from(p.count);
                map.straight(self.filter(st, *p))
            } else {
                Vec4::ZERO
            };
        }
        taken
    }
}

/// Points to filter a texture at, as arrays of one entry per point: texture coordinates and
/// the footprints' axes `a` and `b` (in texture coordinates).
#[derive(Debug, Clone, Copy)]
pub struct Points<'a> {
    /// Texture coordinates (s, t) of each point.
    pub st: &'a [Vec2],
    /// The footprints' first axes.
    pub a: &'a [Vec2],
    /// The footprints' second axes.
    pub b: &'a [Vec2],
}

impl MipMap {
    /// The map's levels in format `F`, sampled with `wrap`.
    fn sampler<F: Format, const ASSOCIATED: bool>(
        &self,
        format: F,
        wrap: [Wrap; 2],
    ) -> Sampler<'_, F, ASSOCIATED> {
        let planes = self
            .levels
            .iter()
            .map(|l| Plane {
                texels: F::texels(l),
                width: l.width,
                height: l.height,
                size: Vec2::new(l.width as f32, l.height as f32),
            })
            .collect();
        Sampler {
            format,
            planes,
            wrap,
        }
    }

    /// The texture filtered over each point's footprint (see the module's documentation), into
    /// `out` (as long as the points); returns the trilinear probes taken. Points whose
    /// coordinates are not finite read zero.
    pub fn filtered_many(&self, points: Points, wrap: [Wrap; 2], out: &mut [Vec4]) -> u64 {
        let Points { st, a, b } = points;
        let n = out.len();
        assert!(
            st.len() == n && a.len() == n && b.len() == n,
            "one coordinate and footprint per output"
        );
        let (w, h) = self.size();
        let texels = Vec2::new(w as f32, h as f32);
        // The footprints first, in one loop over plain arrays.
        let probes: Vec<Probes> = a
            .iter()
            .zip(b)
            .map(|(&a, &b)| probes(a, b, texels))
            .collect();
        self.filter_points(st, &probes, wrap, out)
    }

    /// Trilinear lookup at (`s`, `t`) and continuous level `lod` (0 is the finest).
    pub fn trilinear(&self, st: Vec2, lod: f32, wrap: [Wrap; 2]) -> Vec4 {
        let mut out = [Vec4::ZERO];
        let probe = Probes {
            count: 1,
            lod,
            major: Vec2::ZERO,
        };
        self.filter_points(&[st], &[probe], wrap, &mut out);
        out[0]
    }

    /// [`Sampler::filter_all`] in the map's texel format, chosen once.
    fn filter_points(
        &self,
        st: &[Vec2],
        probes: &[Probes],
        wrap: [Wrap; 2],
        out: &mut [Vec4],
    ) -> u64 {
        let lut = &*SRGB_TO_LINEAR;
        let associated = self.associated;
        match (&self.levels[0].texels, self.srgb) {
            (Texels::Floats(_), _) if associated => self
                .sampler::<_, true>(Float32, wrap)
                .filter_all(self, st, probes, out),
            (Texels::Floats(_), _) => self
                .sampler::<_, false>(Float32, wrap)
                .filter_all(self, st, probes, out),
            (Texels::Bytes(_), true) if associated => self
                .sampler::<_, true>(Srgb8(lut), wrap)
                .filter_all(self, st, probes, out),
            (Texels::Bytes(_), true) => self
                .sampler::<_, false>(Srgb8(lut), wrap)
                .filter_all(self, st, probes, out),
            (Texels::Bytes(_), false) if associated => self
                .sampler::<_, true>(Linear8, wrap)
                .filter_all(self, st, probes, out),
            (Texels::Bytes(_), false) => self
                .sampler::<_, false>(Linear8, wrap)
                .filter_all(self, st, probes, out),
        }
    }
}

/// Texel index `i` of a row (or column) of `n` wrapped into `0..n`.
#[inline]
pub(super) fn wrap_index(i: i64, n: usize, wrap: Wrap) -> usize {
    let n = n as i64;
    (match wrap {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::Clamp => i.clamp(0, n - 1),
        Wrap::Mirror => {
            let m = i.rem_euclid(2 * n);
            if m >= n {
                2 * n - 1 - m
            } else {
                m
            }
        }
    }) as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::decode::Decoded;
    use crate::texture::mipmap::checker;

    /// One point's filtered value and the probes it took.
    fn filtered(m: &MipMap, st: Vec2, a: Vec2, b: Vec2, wrap: [Wrap; 2]) -> (Vec4, u64) {
        let mut out = [Vec4::ZERO];
        let probes = m.filtered_many(
            Points {
                st: &[st],
                a: &[a],
                b: &[b],
            },
            wrap,
            &mut out,
        );
        (out[0], probes)
    }

    #[test]
    fn probes_follow_the_footprints_anisotropy() {
        let texels = Vec2::splat(256.0);
        let t = 1.0 / 256.0;
        let at = |a: [f32; 2], b: [f32; 2]| probes(Vec2::from(a) * t, Vec2::from(b) * t, texels);
        // Round: one probe at the level of its width, whichever way it is turned.
        let round = at([4.0, 0.0], [0.0, 4.0]);
        assert_eq!((round.count, round.lod), (1, 2.0));
        let turned = at([2.0, 2.0], [-2.0, 2.0]);
        assert_eq!(turned.count, 1);
        assert!((turned.lod - 1.5).abs() < 1e-5, "{turned:?}");
        // Nearly round (up to 1.1 times as long as wide): still one probe, at the level of its
        // width; 1.4 times: two.
        let oval = at([4.3, 0.0], [0.0, 4.0]);
        assert_eq!((oval.count, oval.lod), (1, 2.0));
        assert_eq!(at([5.6, 0.0], [0.0, 4.0]).count, 2);
        // Four times as long as wide: four probes at the level of the width, along the length.
        let long = at([0.0, 16.0], [4.0, 0.0]);
        assert_eq!((long.count, long.lod), (4, 2.0));
        assert!(
            (long.major.abs() - Vec2::new(0.0, 16.0 * t)).length() < 1e-7,
            "{long:?}"
        );
        // Past the cap: 16 probes, the width blurred to a sixteenth of the length.
        let thin = at([64.0, 0.0], [0.0, 1.0]);
        assert_eq!((thin.count, thin.lod), (16, 2.0));
        // Narrower than a texel: probes a texel apart (closer ones would read the same
        // texels), so a footprint up to 1.1 texels long takes one.
        assert_eq!(at([1.05, 0.0], [0.0, 0.1]).count, 1);
        let needle = at([6.0, 0.0], [0.0, 0.1]);
        assert!(needle.count == 6 && needle.lod < 0.0, "{needle:?}");
        // Degenerate footprints: a point reads the finest level, an unbounded one the coarsest.
        assert_eq!(at([0.0, 0.0], [0.0, 0.0]).count, 1);
        assert!(at([0.0, 0.0], [0.0, 0.0]).lod < 0.0);
        assert_eq!(at([f32::INFINITY, 0.0], [0.0, 1.0]).lod, f32::INFINITY);
    }

    #[test]
    fn a_grid_of_lookups_is_the_lookups_one_at_a_time() {
        let m = MipMap::new(checker(32), true);
        let wrap = [Wrap::Mirror, Wrap::Clamp];
        let n = 50;
        let st: Vec<Vec2> = (0..n)
            .map(|i| Vec2::new(i as f32 * 0.037 - 0.3, 1.2 - i as f32 * 0.029))
            .collect();
        let a: Vec<Vec2> = (0..n).map(|i| Vec2::new(0.001 * i as f32, 0.002)).collect();
        let b: Vec<Vec2> = (0..n)
            .map(|i| Vec2::new(-0.003, 0.0005 * i as f32))
            .collect();
        let mut grid = vec![Vec4::ZERO; n];
        let taken = m.filtered_many(
            Points {
                st: &st,
                a: &a,
                b: &b,
            },
            wrap,
            &mut grid,
        );
        let mut probes = 0;
        for i in 0..n {
            let (v, p) = filtered(&m, st[i], a[i], b[i], wrap);
            assert_eq!(v, grid[i], "point {i}");
            probes += p;
        }
        assert_eq!(taken, probes);
        assert!(
            probes > n as u64,
            "some footprints are anisotropic: {probes}"
        );
    }

    #[test]
    fn footprints_pick_levels_and_anisotropic_probes_average_along_the_major_axis() {
        let m = MipMap::new(checker(64), false);
        let wrap = [Wrap::Repeat; 2];
        let st = Vec2::new(19.5 / 64.0, 38.5 / 64.0);
        // A footprint of one texel at a texel centre reads the checker sharply (0 or 1).
        let texel = 1.0 / 64.0;
        let (sharp, _) = filtered(&m, st, Vec2::new(texel, 0.0), Vec2::new(0.0, texel), wrap);
        assert!(sharp.x < 0.05 || sharp.x > 0.95, "{sharp}");
        // A footprint of 8 texels averages it to grey.
        let (wide, _) = filtered(
            &m,
            st,
            Vec2::new(8.0 * texel, 0.0),
            Vec2::new(0.0, 8.0 * texel),
            wrap,
        );
        assert!((wide.x - 0.5).abs() < 0.02, "{wide}");
        // A footprint 16 texels long and 1 wide also averages to grey (probes along the major
        // axis), where an isotropic filter at the minor axis would alias and one at the major
        // axis would blur across too.
        let (thin, _) = filtered(
            &m,
            st,
            Vec2::new(16.0 * texel, 0.0),
            Vec2::new(0.0, texel),
            wrap,
        );
        assert!((thin.x - 0.5).abs() < 0.1, "{thin}");
        // Level 0 of a stripe image (vertical stripes): a footprint along the stripes keeps them.
        let stripes = Decoded {
            width: 64,
            height: 64,
            texels: Texels::Bytes(
                (0..64 * 64)
                    .map(|i| {
                        if (i % 64) % 2 == 0 {
                            [255; 4]
                        } else {
                            [0, 0, 0, 255]
                        }
                    })
                    .collect(),
            ),
            has_alpha: false,
        };
        let m = MipMap::new(stripes, false);
        let s = Vec2::new(0.5 / 64.0, 0.5);
        let (along, _) = filtered(
            &m,
            s,
            Vec2::new(0.0, 16.0 * texel),
            Vec2::new(texel, 0.0),
            wrap,
        );
        assert!(along.x > 0.9, "stripes blurred along their length: {along}");
    }
}
