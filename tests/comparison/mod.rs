//! Image comparison for the reference tests (`tests/reference.rs`): our linear render against a
//! Blender (Cycles) reference EXR, by mean LDR FLIP and PSNR as the case format's `tolerance`
//! defines them (../shared/cases/README.md), and the report written when cases are compared.
//!
//! FLIP is NVIDIA's (the `nv-flip` crate wraps their C++ implementation), on the sRGB-encoded,
//! 8-bit RGB of both images at 67 pixels per degree; PSNR is on linear RGB clamped to [0, 1].
#![allow(dead_code)]

pub mod report;

use std::path::Path;

use reyes::film::output::srgb_encode;
use reyes::film::Image as Rendered;

/// A linear RGB image (alpha dropped: the comparison ignores it), row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Linear Rec.709 RGB per pixel.
    pub rgb: Vec<[f32; 3]>,
}

impl Image {
    /// The RGB of a rendered frame.
    pub fn from_frame(frame: &Rendered) -> Image {
        Image {
            width: frame.width,
            height: frame.height,
            rgb: frame.rgba.iter().map(|p| [p[0], p[1], p[2]]).collect(),
        }
    }

    /// Reads the first RGBA layer of an EXR file (a Blender render: R, G, B, A channels).
    pub fn read_exr(path: &Path) -> Result<Image, String> {
        let image = exr::prelude::read_first_rgba_layer_from_file(
            path,
            |resolution: exr::math::Vec2<usize>, _| Image {
                width: resolution.width(),
                height: resolution.height(),
                rgb: vec![[0.0; 3]; resolution.width() * resolution.height()],
            },
            |image: &mut Image, position, (r, g, b, _a): (f32, f32, f32, f32)| {
                let i = position.y() * image.width + position.x();
                image.rgb[i] = [r, g, b];
            },
        )
        .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(image.layer_data.channel_data.pixels)
    }

    /// The image as 8-bit sRGB, clamped to [0, 1]: what FLIP's LDR mode and the report see.
    pub fn srgb8(&self) -> Vec<u8> {
        self.rgb
            .iter()
            .flat_map(|p| p.map(|c| (srgb_encode(c.clamp(0.0, 1.0)) * 255.0).round() as u8))
            .collect()
    }

    /// Applies `f` to every channel value.
    pub fn map(&self, f: impl Fn(f32) -> f32) -> Image {
        Image {
            width: self.width,
            height: self.height,
            rgb: self.rgb.iter().map(|p| p.map(&f)).collect(),
        }
    }

    /// The image mirrored left to right.
    pub fn mirrored(&self) -> Image {
        let mut rgb = Vec::with_capacity(self.rgb.len());
        for row in self.rgb.chunks(self.width) {
            rgb.extend(row.iter().rev());
        }
        Image { rgb, ..*self }
    }
}

/// How two images differ.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// Mean LDR FLIP error (0: the same, 1: as different as can be).
    pub flip_mean: f32,
    /// PSNR in dB of linear RGB clamped to [0, 1] (infinite for identical images).
    pub psnr_db: f32,
    /// Per-pixel FLIP error, row-major, for the error map.
    pub flip_map: Vec<f32>,
}

/// Pixels per degree of visual angle FLIP assumes (NVIDIA's default: a 0.7 m viewing distance
/// from a 0.7 m wide 4K monitor).
pub const PIXELS_PER_DEGREE: f32 = 67.0;

/// Compares `test` with `reference`. Sizes must match.
pub fn compare(reference: &Image, test: &Image) -> Result<Comparison, String> {
    if (reference.width, reference.height) != (test.width, test.height) {
        return Err(format!(
            "size {}x{} differs from the reference's {}x{}",
            test.width, test.height, reference.width, reference.height
        ));
    }
    let (w, h) = (reference.width as u32, reference.height as u32);
    let flip_ref = nv_flip::FlipImageRgb8::with_data(w, h, &reference.srgb8());
    let flip_test = nv_flip::FlipImageRgb8::with_data(w, h, &test.srgb8());
    let error = nv_flip::flip(flip_ref, flip_test, PIXELS_PER_DEGREE);
    let flip_mean = nv_flip::FlipPool::from_image(&error).mean();
    let flip_map = error.to_vec();
    let mut squared = 0.0f64;
    for (a, b) in reference.rgb.iter().zip(&test.rgb) {
        for c in 0..3 {
            let d = (a[c].clamp(0.0, 1.0) - b[c].clamp(0.0, 1.0)) as f64;
            squared += d * d;
        }
    }
    let mse = squared / (3 * reference.rgb.len()).max(1) as f64;
    let psnr_db = if mse > 0.0 {
        (10.0 * (1.0 / mse).log10()) as f32
    } else {
        f32::INFINITY
    };
    Ok(Comparison {
        flip_mean,
        psnr_db,
        flip_map,
    })
}

/// The thresholds of a case that `c` misses, in words (empty when it meets them all).
pub fn misses(c: &Comparison, tolerance: &reyes_importers::case::Tolerance) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(max) = tolerance.flip_mean {
        if c.flip_mean.is_nan() || c.flip_mean > max {
            out.push(format!("mean FLIP {:.4} > {max}", c.flip_mean));
        }
    }
    if let Some(min) = tolerance.psnr_db {
        if c.psnr_db.is_nan() || c.psnr_db < min {
            out.push(format!("PSNR {:.2} dB < {min} dB", c.psnr_db));
        }
    }
    out
}

/// The FLIP error map coloured with FLIP's magma map, as 8-bit RGB.
pub fn error_map_rgb8(c: &Comparison, width: usize, height: usize) -> Vec<u8> {
    let map = nv_flip::FlipImageFloat::with_data(width as u32, height as u32, &c.flip_map);
    map.apply_color_lut(&nv_flip::magma_lut()).to_vec()
}
