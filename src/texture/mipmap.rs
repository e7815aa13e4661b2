//! Mip-map pyramids and their filtered lookups.
//!
//! Coordinates are glTF's: s runs 0 → 1 left to right across the image and t 0 → 1 from the
//! top row down; texel (i, j) has its centre at ((i + ½)/width, (j + ½)/height). Levels halve
//! (rounding down, at least 1) until 1 × 1, each texel the box average of the 2 × 2 (edge:
//! clamped) texels below it, averaged in linear values. Lookups are trilinear at the level
//! whose texels match the footprint's minor axis, with several trilinear probes spread along
//! the major axis (up to [`MAX_ANISOTROPY`]) for anisotropic footprints.
//!
//! Colour images with alpha are filtered with associated (premultiplied) colour, as Cycles
//! filters them, and lookups give the colour back straight: the colour of clear texels (often
//! black in cut-out textures) does not bleed into the opaque ones beside them.

use std::sync::LazyLock;

use glam::{Vec2, Vec4};
use reyes_scene::Wrap;

use super::decode::{Decoded, Texels};

/// Most probes along a footprint's major axis; footprints longer than this many times their
/// width are blurred along the minor axis rather than probed more.
pub const MAX_ANISOTROPY: f32 = 16.0;

/// sRGB-encoded byte → linear value.
static SRGB_TO_LINEAR: LazyLock<[f32; 256]> =
    LazyLock::new(|| std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0)));

/// The sRGB transfer function's inverse (IEC 61966-2-1).
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The sRGB transfer function (IEC 61966-2-1).
pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

#[derive(Debug)]
struct Level {
    width: usize,
    height: usize,
    texels: Texels,
}

/// A texture's pyramid of levels, finest first, shared between threads.
#[derive(Debug)]
pub struct MipMap {
    levels: Vec<Level>,
    /// Bytes are sRGB-encoded in R, G and B (alpha is always linear).
    srgb: bool,
    /// Whether the image had an alpha channel.
    pub has_alpha: bool,
    /// Colour with alpha: filtered premultiplied, levels stored straight.
    associated: bool,
}

impl MipMap {
    /// The pyramid of a decoded image; `srgb` says its bytes are sRGB-encoded colour (ignored
    /// for float images, which are linear).
    pub fn new(image: Decoded, srgb: bool) -> MipMap {
        let associated = srgb && image.has_alpha;
        let srgb = srgb && matches!(image.texels, Texels::Bytes(_));
        let mut levels = vec![Level {
            width: image.width,
            height: image.height,
            texels: image.texels,
        }];
        while let Some(last) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
            let next = downsample(last, srgb, associated);
            levels.push(next);
        }
        MipMap {
            levels,
            srgb,
            has_alpha: image.has_alpha,
            associated,
        }
    }

    /// Bytes the texels take.
    pub fn bytes(&self) -> usize {
        self.levels
            .iter()
            .map(|l| match &l.texels {
                Texels::Bytes(t) => t.len() * 4,
                Texels::Floats(t) => t.len() * 16,
            })
            .sum()
    }

    /// Number of levels.
    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// Width and height of the finest level kept.
    pub fn size(&self) -> (usize, usize) {
        (self.levels[0].width, self.levels[0].height)
    }

    /// Drops the finest level (halving the resolution) if a coarser one exists; returns
    /// whether it did. This is how texture memory is kept under its limit.
    pub fn drop_finest(&mut self) -> bool {
        if self.levels.len() > 1 {
            self.levels.remove(0);
            true
        } else {
            false
        }
    }

    /// Linear RGBA of texel `i` (row-major) of `level`, premultiplied when the map is
    /// associated.
    #[inline]
    fn texel(&self, level: &Level, i: usize, lut: &[f32; 256]) -> Vec4 {
        let v = self.straight_texel(level, i, lut);
        if self.associated {
            (v.truncate() * v.w).extend(v.w)
        } else {
            v
        }
    }

    /// Linear straight RGBA of texel `i` (row-major) of `level`.
    #[inline]
    fn straight_texel(&self, level: &Level, i: usize, lut: &[f32; 256]) -> Vec4 {
        match &level.texels {
            Texels::Floats(t) => Vec4::from_array(t[i]),
            Texels::Bytes(t) => {
                let [r, g, b, a] = t[i];
                if self.srgb {
                    Vec4::new(
                        lut[r as usize],
                        lut[g as usize],
                        lut[b as usize],
                        a as f32 / 255.0,
                    )
                } else {
                    Vec4::new(r as f32, g as f32, b as f32, a as f32) / 255.0
                }
            }
        }
    }

    /// Bilinear lookup in level `l` at (`s`, `t`).
    fn bilinear(&self, l: usize, st: Vec2, wrap: [Wrap; 2], lut: &[f32; 256]) -> Vec4 {
        let level = &self.levels[l];
        let (w, h) = (level.width, level.height);
        let x = st.x * w as f32 - 0.5;
        let y = st.y * h as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (xi, yi) = (x0 as i64, y0 as i64);
        // Inside the image (the usual case) no texel needs wrapping.
        let (xa, xb, ya, yb) = if xi >= 0 && yi >= 0 && xi + 1 < w as i64 && yi + 1 < h as i64 {
            let (x, y) = (xi as usize, yi as usize);
            (x, x + 1, y, y + 1)
        } else {
            (
                wrap_index(xi, w, wrap[0]),
                wrap_index(xi + 1, w, wrap[0]),
                wrap_index(yi, h, wrap[1]),
                wrap_index(yi + 1, h, wrap[1]),
            )
        };
        let a = self.texel(level, ya * w + xa, lut);
        let b = self.texel(level, ya * w + xb, lut);
        let c = self.texel(level, yb * w + xa, lut);
        let d = self.texel(level, yb * w + xb, lut);
        a.lerp(b, fx).lerp(c.lerp(d, fx), fy)
    }

    /// Trilinear lookup at (`s`, `t`) and continuous level `lod` (0 is the finest).
    pub fn trilinear(&self, st: Vec2, lod: f32, wrap: [Wrap; 2]) -> Vec4 {
        self.straight(self.trilinear_associated(st, lod, wrap))
    }

    /// A filtered value made straight again (colour divided by alpha where associated).
    #[inline]
    fn straight(&self, v: Vec4) -> Vec4 {
        if self.associated && v.w > 0.0 {
            (v.truncate() / v.w).extend(v.w)
        } else {
            v
        }
    }

    /// [`MipMap::trilinear`] before the colour is made straight.
    fn trilinear_associated(&self, st: Vec2, lod: f32, wrap: [Wrap; 2]) -> Vec4 {
        let top = (self.levels.len() - 1) as f32;
        let lod = lod.clamp(0.0, top);
        let l0 = lod.floor();
        let f = lod - l0;
        let lut = &*SRGB_TO_LINEAR;
        let a = self.bilinear(l0 as usize, st, wrap, lut);
        if f == 0.0 {
            a
        } else {
            a.lerp(self.bilinear(l0 as usize + 1, st, wrap, lut), f)
        }
    }

    /// The texture filtered over the footprint with centre `st` and axes `a` and `b` (the
    /// texture-space vectors one grid step along u and along v spans): trilinear probes along
    /// the major axis at the level of the minor axis.
    pub fn filtered(&self, st: Vec2, a: Vec2, b: Vec2, wrap: [Wrap; 2]) -> Vec4 {
        if !st.is_finite() {
            super::count_lookups(1, 0);
            return Vec4::ZERO;
        }
        let (w, h) = self.size();
        let texels = Vec2::new(w as f32, h as f32);
        let (ta, tb) = (a * texels, b * texels);
        let (major, major_len, minor_len) = if ta.length_squared() >= tb.length_squared() {
            (a, ta.length(), tb.length())
        } else {
            (b, tb.length(), ta.length())
        };
        if !(major_len.is_finite() && minor_len.is_finite()) {
            super::count_lookups(1, 1);
            return self.trilinear(st, f32::INFINITY, wrap);
        }
        let minor_len = minor_len.max(major_len / MAX_ANISOTROPY);
        let probes = if minor_len > 0.0 {
            (major_len / minor_len).ceil().clamp(1.0, MAX_ANISOTROPY) as usize
        } else {
            1
        };
        let lod = minor_len.max(1e-6).log2();
        super::count_lookups(1, probes as u64);
        if probes == 1 {
            return self.trilinear(st, lod, wrap);
        }
        let mut sum = Vec4::ZERO;
        for k in 0..probes {
            let x = (k as f32 + 0.5) / probes as f32 - 0.5;
            sum += self.trilinear_associated(st + major * x, lod, wrap);
        }
        self.straight(sum / probes as f32)
    }
}

/// Texel index `i` of a row (or column) of `n` wrapped into `0..n`.
#[inline]
fn wrap_index(i: i64, n: usize, wrap: Wrap) -> usize {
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

/// The next coarser level: each texel the average of the (up to) 2 × 2 below it, in linear
/// values (colour weighted by alpha when `associated`), re-encoded as the level below is.
fn downsample(level: &Level, srgb: bool, associated: bool) -> Level {
    let (w, h) = ((level.width / 2).max(1), (level.height / 2).max(1));
    // Bytes decode through a table (one `powf` per byte value, not per texel).
    let decode: [f32; 256] = std::array::from_fn(|c| {
        let v = c as f32 / 255.0;
        if srgb {
            srgb_to_linear(v)
        } else {
            v
        }
    });
    let linear = |i: usize| -> Vec4 {
        match &level.texels {
            Texels::Floats(t) => Vec4::from_array(t[i]),
            Texels::Bytes(t) => {
                let [r, g, b, a] = t[i];
                Vec4::new(
                    decode[r as usize],
                    decode[g as usize],
                    decode[b as usize],
                    a as f32 / 255.0,
                )
            }
        }
    };
    // The mean of each 2 × 2 block, in linear values, computed straight into the level's own
    // texels (no full-size buffer of sums beside them).
    let mean = |x: usize, y: usize| {
        let xs = [
            (2 * x).min(level.width - 1),
            (2 * x + 1).min(level.width - 1),
        ];
        let ys = [
            (2 * y).min(level.height - 1),
            (2 * y + 1).min(level.height - 1),
        ];
        let mut sum = Vec4::ZERO;
        for yy in ys {
            for xx in xs {
                let v = linear(yy * level.width + xx);
                sum += if associated {
                    (v.truncate() * v.w).extend(v.w)
                } else {
                    v
                };
            }
        }
        if !associated {
            return sum * 0.25;
        }
        if sum.w > 0.0 {
            // Stored straight: the premultiplied mean over the mean alpha.
            sum = (sum.truncate() / sum.w).extend(sum.w);
        }
        sum.truncate().extend(sum.w * 0.25)
    };
    let blocks = (0..h).flat_map(|y| (0..w).map(move |x| (x, y)));
    let texels = match level.texels {
        Texels::Floats(_) => Texels::Floats(blocks.map(|(x, y)| mean(x, y).to_array()).collect()),
        Texels::Bytes(_) => Texels::Bytes(
            blocks
                .map(|(x, y)| {
                    let v = mean(x, y);
                    let encode = |c: f32| if srgb { linear_to_srgb(c) } else { c };
                    let byte = |c: f32| (c.clamp(0.0, 1.0) * 255.0).round() as u8;
                    [
                        byte(encode(v.x)),
                        byte(encode(v.y)),
                        byte(encode(v.z)),
                        byte(v.w),
                    ]
                })
                .collect(),
        ),
    };
    Level {
        width: w,
        height: h,
        texels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn checker(n: usize) -> Decoded {
        let texels = (0..n * n)
            .map(|i| {
                let (x, y) = (i % n, i / n);
                if (x + y) % 2 == 0 {
                    [255, 255, 255, 255]
                } else {
                    [0, 0, 0, 255]
                }
            })
            .collect();
        Decoded {
            width: n,
            height: n,
            texels: Texels::Bytes(texels),
            has_alpha: false,
        }
    }

    #[test]
    fn clear_texels_do_not_darken_the_colour_beside_them() {
        // White opaque columns beside black clear ones (a cut-out's texels): filtered across
        // the edge and at every coarser level, colour stays white and only alpha falls.
        let n = 8;
        let texels = (0..n * n)
            .map(|i| {
                if i % n < n / 2 {
                    [255, 255, 255, 255]
                } else {
                    [0, 0, 0, 0]
                }
            })
            .collect();
        let cut = Decoded {
            width: n,
            height: n,
            texels: Texels::Bytes(texels),
            has_alpha: true,
        };
        let colour = MipMap::new(cut, true);
        for lod in [0.0, 1.0, 1.5, 3.0] {
            let v = colour.trilinear(Vec2::new(0.5, 0.5), lod, [Wrap::Clamp; 2]);
            assert!(
                (v.truncate() - Vec3::ONE).abs().max_element() < 1e-5,
                "{lod}: {v}"
            );
            assert!(v.w > 0.0 && v.w < 1.0, "{lod}: {v}");
        }
    }

    #[test]
    fn levels_halve_down_to_one_texel_and_average_in_linear() {
        let m = MipMap::new(checker(8), true);
        assert_eq!(m.levels(), 4);
        assert_eq!(m.size(), (8, 8));
        let wrap = [Wrap::Repeat; 2];
        // The finest level is the checker itself, decoded from sRGB.
        let centre = |i: usize, j: usize| Vec2::new((i as f32 + 0.5) / 8.0, (j as f32 + 0.5) / 8.0);
        assert_eq!(m.trilinear(centre(0, 0), 0.0, wrap), Vec4::ONE);
        assert_eq!(
            m.trilinear(centre(1, 0), 0.0, wrap),
            Vec4::new(0.0, 0.0, 0.0, 1.0)
        );
        // Coarser levels average linear values: half white is linear 0.5 (sRGB byte 188),
        // not the 0.5 byte (linear 0.21) that averaging the encoded bytes would give.
        let coarse = m.trilinear(Vec2::splat(0.5), 3.0, wrap);
        assert!((coarse.x - 0.5).abs() < 0.01, "{coarse}");
        // Odd sizes: 5×3 → 2×1 → 1×1.
        let odd = Decoded {
            width: 5,
            height: 3,
            texels: Texels::Floats(vec![[1.0; 4]; 15]),
            has_alpha: true,
        };
        let m = MipMap::new(odd, false);
        assert_eq!(m.levels(), 3);
        assert_eq!(m.bytes(), (15 + 2 + 1) * 16);
    }

    #[test]
    fn srgb_decoding_matches_the_standard() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        // sRGB 0.5 is linear 0.214.
        assert!((srgb_to_linear(0.5) - 0.2140).abs() < 1e-3);
        for c in [0.001f32, 0.02, 0.3, 0.9] {
            assert!((linear_to_srgb(srgb_to_linear(c)) - c).abs() < 1e-5);
        }
        let grey = Decoded {
            width: 1,
            height: 1,
            texels: Texels::Bytes(vec![[128, 128, 128, 128]]),
            has_alpha: true,
        };
        let srgb = MipMap::new(grey.clone(), true).trilinear(Vec2::ZERO, 0.0, [Wrap::Clamp; 2]);
        let linear = MipMap::new(grey, false).trilinear(Vec2::ZERO, 0.0, [Wrap::Clamp; 2]);
        assert!((srgb.x - 0.2158).abs() < 1e-3, "{srgb}");
        assert!((linear.x - 128.0 / 255.0).abs() < 1e-6);
        // Alpha is never sRGB-decoded.
        assert!((srgb.w - 128.0 / 255.0).abs() < 1e-6);
    }

    #[test]
    fn wrap_modes() {
        assert_eq!(wrap_index(-1, 4, Wrap::Repeat), 3);
        assert_eq!(wrap_index(5, 4, Wrap::Repeat), 1);
        assert_eq!(wrap_index(-1, 4, Wrap::Clamp), 0);
        assert_eq!(wrap_index(9, 4, Wrap::Clamp), 3);
        assert_eq!(wrap_index(4, 4, Wrap::Mirror), 3);
        assert_eq!(wrap_index(-1, 4, Wrap::Mirror), 0);
        assert_eq!(wrap_index(7, 4, Wrap::Mirror), 0);
        assert_eq!(wrap_index(8, 4, Wrap::Mirror), 0);
        // A left-half-white 2×1 image read past its right edge.
        let img = Decoded {
            width: 2,
            height: 1,
            texels: Texels::Floats(vec![[1.0; 4], [0.0, 0.0, 0.0, 1.0]]),
            has_alpha: false,
        };
        let m = MipMap::new(img, false);
        let at = |s: f32, w: Wrap| m.trilinear(Vec2::new(s, 0.5), 0.0, [w; 2]).x;
        assert_eq!(at(1.25, Wrap::Repeat), 1.0);
        assert_eq!(at(1.25, Wrap::Clamp), 0.0);
        assert_eq!(at(1.25, Wrap::Mirror), 0.0);
        assert_eq!(at(1.75, Wrap::Mirror), 1.0);
    }

    #[test]
    fn footprints_pick_levels_and_anisotropic_probes_average_along_the_major_axis() {
        let m = MipMap::new(checker(64), false);
        let wrap = [Wrap::Repeat; 2];
        let st = Vec2::new(19.5 / 64.0, 38.5 / 64.0);
        // A footprint of one texel at a texel centre reads the checker sharply (0 or 1).
        let texel = 1.0 / 64.0;
        let sharp = m.filtered(st, Vec2::new(texel, 0.0), Vec2::new(0.0, texel), wrap);
        assert!(sharp.x < 0.05 || sharp.x > 0.95, "{sharp}");
        // A footprint of 8 texels averages it to grey.
        let wide = m.filtered(
            st,
            Vec2::new(8.0 * texel, 0.0),
            Vec2::new(0.0, 8.0 * texel),
            wrap,
        );
        assert!((wide.x - 0.5).abs() < 0.02, "{wide}");
        // A footprint 16 texels long and 1 wide also averages to grey (probes along the major
        // axis), where an isotropic filter at the minor axis would alias and one at the major
        // axis would blur across too.
        let thin = m.filtered(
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
        let along = m.filtered(s, Vec2::new(0.0, 16.0 * texel), Vec2::new(texel, 0.0), wrap);
        assert!(along.x > 0.9, "stripes blurred along their length: {along}");
    }
}
