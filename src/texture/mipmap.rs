//! Mip-map pyramids and their filtered lookups.
//!
//! Coordinates are glTF's: s runs 0 → 1 left to right across the image and t 0 → 1 from the
//! top row down; texel (i, j) has its centre at ((i + ½)/width, (j + ½)/height). Levels halve
//! (rounding down, at least 1) until 1 × 1, each texel the box average of the 2 × 2 (edge:
//! clamped) texels below it, averaged in linear values. Lookups are in [`super::filter`].
//!
//! Colour images with alpha are filtered with associated (premultiplied) colour, as Cycles
//! filters them, and lookups give the colour back straight: the colour of clear texels (often
//! black in cut-out textures) does not bleed into the opaque ones beside them.

use glam::Vec4;

use super::decode::{Decoded, Texels};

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

/// One level of a pyramid.
#[derive(Debug)]
pub(super) struct Level {
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) texels: Texels,
}

/// A texture's pyramid of levels, finest first, shared between threads.
#[derive(Debug)]
pub struct MipMap {
    pub(super) levels: Vec<Level>,
    /// Bytes are sRGB-encoded in R, G and B (alpha is always linear).
    pub(super) srgb: bool,
    /// Whether the image had an alpha channel.
    pub has_alpha: bool,
    /// Colour with alpha: filtered premultiplied, levels stored straight.
    pub(super) associated: bool,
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

    /// A filtered value made straight again (colour divided by alpha where associated).
    #[inline]
    pub(super) fn straight(&self, v: Vec4) -> Vec4 {
        if self.associated && v.w > 0.0 {
            (v.truncate() / v.w).extend(v.w)
        } else {
            v
        }
    }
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

/// An `n` × `n` checker of single black and white texels, for the tests.
#[cfg(test)]
pub(super) fn checker(n: usize) -> Decoded {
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

#[cfg(test)]
mod tests {
    use super::super::filter::wrap_index;
    use super::*;
    use glam::{Vec2, Vec3};
    use reyes_scene::Wrap;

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
}
