//! Decoding image files (PNG through `png`, JPEG through `image`; OpenEXR through `exr`) into
//! texels, within a memory budget.
//!
//! An image file is untrusted input: a 260 KB PNG can declare 16384 × 16384 texels. So the file
//! is read only if it is a regular file of at most [`MAX_IMAGE_FILE_BYTES`], its dimensions are
//! checked against [`MAX_TEXELS`] (and the `image` crate's `Limits`) before any texel is
//! allocated, and an image too large for the texture memory left is reduced while it is
//! decoded, by a box filter of 2^k × 2^k texels, k the fewest halvings that fit:
//! - a PNG's rows stream through the filter, so only the reduced image is ever held;
//! - an OpenEXR file's texels (scan lines or tiles, in any order) are summed into the reduced
//!   image as they are read, so only it is held;
//! - a JPEG is decoded at a half, a quarter or an eighth of its size by `jpeg-decoder`'s DCT
//!   scaling where the budget asks for that much, and the rest through the box filter;
//! - the other formats of the `image` crate (CMYK and 16-bit JPEG, interlaced PNG, HDR) are decoded whole
//!   in the file's own channels, once, and reduced from there without a further full-size
//!   copy; HDR (Radiance) files keep their floating-point texels.

use std::io::Cursor;

use reyes_scene::limits::read_regular_file;
use reyes_scene::ImageSource;

/// Most texels one image may have (16384 × 16384); larger images are refused before their
/// pixels are allocated.
pub const MAX_TEXELS: u64 = 1 << 28;

/// Largest image file read, in bytes (compressed).
pub const MAX_IMAGE_FILE_BYTES: u64 = 1 << 30;

/// A decoded image and the size the file declares (larger than the image's when it was
/// reduced while decoding to fit the memory budget).
#[derive(Debug, Clone, PartialEq)]
pub struct DecodedFile {
    /// The texels, possibly reduced.
    pub image: Decoded,
    /// Width and height in the file.
    pub file_size: (usize, usize),
}

/// The texels of a decoded image, row by row from the top, RGBA.
#[derive(Debug, Clone, PartialEq)]
pub enum Texels {
    /// 8 bits per channel as stored in the file (sRGB-encoded or linear: the colour space of
    /// the texture says which).
    Bytes(Vec<[u8; 4]>),
    /// Linear floating-point values (EXR).
    Floats(Vec<[f32; 4]>),
}

/// A decoded image.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    /// Width in texels.
    pub width: usize,
    /// Height in texels.
    pub height: usize,
    /// The texels.
    pub texels: Texels,
    /// Whether the file has an alpha channel (otherwise alpha is 1).
    pub has_alpha: bool,
}

/// Reads and decodes `source`, reduced while decoding so that its mip pyramid takes at most
/// `max_bytes`; the error says why, in words (the caller names the file).
pub fn decode(source: &ImageSource, max_bytes: usize) -> Result<DecodedFile, String> {
    decode_fitting(source, &|w, h, texel_bytes| {
        halvings(w, h, texel_bytes, max_bytes)
    })
}

/// As [`decode`], reduced while decoding to at most `max_texels` texels (a dome light's
/// image, which is not a mip pyramid).
pub fn decode_texels(source: &ImageSource, max_texels: u64) -> Result<DecodedFile, String> {
    decode_fitting(source, &|w, h, _| {
        let mut k = 0;
        while k < 31 && (w >> k).max(1) * (h >> k).max(1) > max_texels {
            k += 1;
        }
        k
    })
}

/// The halvings a `w` × `h` image of texels of the given bytes needs to fit.
type Fit<'a> = &'a dyn Fn(u64, u64, u64) -> u32;

fn decode_fitting(source: &ImageSource, fit: Fit) -> Result<DecodedFile, String> {
    let bytes: std::borrow::Cow<[u8]> = match source {
        ImageSource::File(path) => read_regular_file(path, MAX_IMAGE_FILE_BYTES)
            .map_err(|e| format!("cannot read it: {e}"))?
            .into(),
        ImageSource::Embedded { bytes, .. } => bytes.as_ref().into(),
    };
    if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        decode_exr(&bytes, fit)
    } else if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        decode_png(&bytes, fit)
    } else if bytes.starts_with(&[0xff, 0xd8, 0xff]) {
        decode_jpeg(&bytes, fit)
    } else {
        decode_other(&bytes, fit)
    }
}

/// Bytes a mip pyramid of `texels` RGBA texels of `texel_bytes` bytes each takes (a third more
/// than the finest level, for the coarser ones).
fn pyramid_bytes(texels: u64, texel_bytes: u64) -> u64 {
    texels.saturating_mul(texel_bytes * 4) / 3
}

/// Bytes of an 8-bit RGBA texel.
const BYTE_TEXEL: u64 = 4;
/// Bytes of a floating-point RGBA texel.
const FLOAT_TEXEL: u64 = 16;

/// The fewest halvings `k` of a `w` × `h` image of `texel_bytes`-byte texels after which its
/// pyramid fits `max_bytes`.
fn halvings(w: u64, h: u64, texel_bytes: u64, max_bytes: usize) -> u32 {
    let mut k = 0;
    while k < 31 && pyramid_bytes((w >> k).max(1) * (h >> k).max(1), texel_bytes) > max_bytes as u64
    {
        k += 1;
    }
    k
}

/// Refuses an image of `w` × `h` texels that is empty or larger than [`MAX_TEXELS`].
fn check_size(w: u64, h: u64) -> Result<(), String> {
    if w * h > MAX_TEXELS || w == 0 || h == 0 {
        return Err(format!("{w}×{h} texels is more than {MAX_TEXELS}"));
    }
    Ok(())
}

/// An 8-bit (or 16-bit, stripped to 8) PNG streamed row by row through a 2^k box filter, `k`
/// the halvings `fit` asks for. Interlaced files go through [`decode_8bit`]
/// whole (their rows arrive in passes).
fn decode_png(bytes: &[u8], fit: Fit) -> Result<DecodedFile, String> {
    let mut decoder = png::Decoder::new(Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder
        .read_info()
        .map_err(|e| format!("not a readable PNG image ({e})"))?;
    let info = reader.info();
    let (w, h) = (u64::from(info.width), u64::from(info.height));
    check_size(w, h)?;
    if info.interlaced {
        return decode_other(bytes, fit);
    }
    let (color, _) = reader.output_color_type();
    let has_alpha = matches!(color, png::ColorType::GrayscaleAlpha | png::ColorType::Rgba);
    let channels = color.samples();
    let k = fit(w, h, BYTE_TEXEL);
    let mut box_filter = BoxFilter::new(w as usize, h as usize, k);
    while let Some(row) = reader
        .next_row()
        .map_err(|e| format!("not a readable PNG image ({e})"))?
    {
        box_filter.push(row.data().chunks_exact(channels).map(rgba8));
    }
    let (width, height, texels) = box_filter.finish()?;
    Ok(DecodedFile {
        image: Decoded {
            width,
            height,
            texels: Texels::Bytes(texels),
            has_alpha,
        },
        file_size: (w as usize, h as usize),
    })
}

/// An 8-bit texel of 1 to 4 channels (grey, grey and alpha, RGB, RGBA) as RGBA.
fn rgba8(p: &[u8]) -> [u8; 4] {
    match *p {
        [g] => [g, g, g, 255],
        [g, a] => [g, g, g, a],
        [r, g, b] => [r, g, b, 255],
        [r, g, b, a] => [r, g, b, a],
        _ => [0, 0, 0, 255],
    }
}

/// Averages an image's rows, as they arrive, over blocks of 2^k × 2^k texels (the blocks at the
/// right and bottom edges may be narrower), holding one row of sums.
struct BoxFilter {
    width: usize,
    height: usize,
    k: u32,
    sums: Vec<[u32; 4]>,
    counts: Vec<u32>,
    rows_in: usize,
    out: Vec<[u8; 4]>,
}

impl BoxFilter {
    fn new(width: usize, height: usize, k: u32) -> BoxFilter {
        let out_w = (width >> k).max(1);
        let out_h = (height >> k).max(1);
        BoxFilter {
            width,
            height,
            k,
            sums: vec![[0; 4]; out_w],
            counts: vec![0; out_w],
            rows_in: 0,
            out: Vec::with_capacity(out_w * out_h),
        }
    }

    fn out_size(&self) -> (usize, usize) {
        (
            (self.width >> self.k).max(1),
            (self.height >> self.k).max(1),
        )
    }

    /// Adds the next row of texels (extra texels past the width are ignored).
    fn push(&mut self, row: impl Iterator<Item = [u8; 4]>) {
        let (out_w, out_h) = self.out_size();
        if self.rows_in >= self.height {
            return;
        }
        for (x, texel) in row.take(self.width).enumerate() {
            let o = (x >> self.k).min(out_w - 1);
            for (s, &c) in self.sums[o].iter_mut().zip(&texel) {
                *s += u32::from(c);
            }
            self.counts[o] += 1;
        }
        self.rows_in += 1;
        let block_done = self.rows_in % (1 << self.k) == 0;
        let last_block = (self.rows_in >> self.k) >= out_h;
        if (block_done && !last_block) || self.rows_in == self.height {
            for (s, c) in self.sums.iter_mut().zip(&mut self.counts) {
                let n = (*c).max(1);
                self.out.push(s.map(|v| ((v + n / 2) / n) as u8));
                *s = [0; 4];
                *c = 0;
            }
        }
    }

    /// The reduced image, or an error when the file held fewer rows than it declared.
    fn finish(self) -> Result<(usize, usize, Vec<[u8; 4]>), String> {
        let (out_w, out_h) = self.out_size();
        if self.rows_in < self.height || self.out.len() != out_w * out_h {
            return Err(format!(
                "the image ends after {} of its {} rows",
                self.rows_in, self.height
            ));
        }
        Ok((out_w, out_h, self.out))
    }
}

/// A JPEG, scaled by the decoder's DCT scaling (by 2, 4 or 8) towards the size `fit` asks for
/// while it decodes, so a large image is never held whole; the halvings left go through the box
/// filter. CMYK and 16-bit files go through [`decode_other`].
fn decode_jpeg(bytes: &[u8], fit: Fit) -> Result<DecodedFile, String> {
    use jpeg_decoder::PixelFormat;
    let mut decoder = jpeg_decoder::Decoder::new(Cursor::new(bytes));
    decoder
        .read_info()
        .map_err(|e| format!("not a readable JPEG image ({e})"))?;
    let info = decoder.info().ok_or("not a readable JPEG image")?;
    let (w, h) = (usize::from(info.width), usize::from(info.height));
    check_size(w as u64, h as u64)?;
    if info.pixel_format != PixelFormat::RGB24 && info.pixel_format != PixelFormat::L8 {
        return decode_other(bytes, fit);
    }
    let k = fit(w as u64, h as u64, BYTE_TEXEL);
    let want = |side: usize| ((side >> k).max(1)).min(usize::from(u16::MAX)) as u16;
    let (sw, sh) = decoder
        .scale(want(w), want(h))
        .map_err(|e| format!("not a readable JPEG image ({e})"))?;
    let (sw, sh) = (usize::from(sw), usize::from(sh));
    // The decoder scaled by 2^s; the box filter does the rest.
    let s = (0..=3).find(|&s| w.div_ceil(1 << s) == sw).unwrap_or(0);
    let pixels = decoder
        .decode()
        .map_err(|e| format!("not a readable JPEG image ({e})"))?;
    let channels = if info.pixel_format == PixelFormat::L8 {
        1
    } else {
        3
    };
    if pixels.len() < sw * sh * channels {
        return Err("the JPEG image ends before its last row".into());
    }
    let mut box_filter = BoxFilter::new(sw, sh, k.saturating_sub(s));
    for row in pixels.chunks_exact(sw * channels).take(sh) {
        box_filter.push(row.chunks_exact(channels).map(rgba8));
    }
    let (width, height, texels) = box_filter.finish()?;
    Ok(DecodedFile {
        image: Decoded {
            width,
            height,
            texels: Texels::Bytes(texels),
            has_alpha: false,
        },
        file_size: (w, h),
    })
}

/// A JPEG or another format of the `image` crate (an interlaced PNG too): decoded whole in
/// its own channels (within the crate's allocation limit), then reduced row by row to fit
/// `fit`. Floating-point images (Radiance HDR) stay floating point.
fn decode_other(bytes: &[u8], fit: Fit) -> Result<DecodedFile, String> {
    use image::{DynamicImage, GenericImageView, ImageDecoder};
    let mut reader = image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_TEXELS * 8);
    limits.max_image_width = Some(1 << 16);
    limits.max_image_height = Some(1 << 16);
    reader.limits(limits);
    let decoder = reader
        .into_decoder()
        .map_err(|e| format!("not a PNG, JPEG, HDR or EXR image ({e})"))?;
    let (w, h) = decoder.dimensions();
    check_size(u64::from(w), u64::from(h))?;
    let image = DynamicImage::from_decoder(decoder).map_err(|e| e.to_string())?;
    let has_alpha = image.color().has_alpha();
    let file_size = (w as usize, h as usize);
    // Floating-point texels are summed as they are, without a converted copy of the image.
    let sum_floats = |texels: &mut dyn Iterator<Item = (u32, u32, [f32; 4])>| {
        let k = fit(w.into(), h.into(), FLOAT_TEXEL);
        let mut sums = FloatSums::new(file_size.0, file_size.1, k);
        for (x, y, texel) in texels {
            sums.add(x as usize, y as usize, texel);
        }
        sums.finish(has_alpha)
    };
    let image = if let DynamicImage::ImageRgb32F(rgb) = &image {
        sum_floats(
            &mut rgb
                .enumerate_pixels()
                .map(|(x, y, p)| (x, y, [p[0], p[1], p[2], 1.0])),
        )?
    } else if let DynamicImage::ImageRgba32F(rgba) = &image {
        sum_floats(&mut rgba.enumerate_pixels().map(|(x, y, p)| (x, y, p.0)))?
    } else {
        let k = fit(w.into(), h.into(), BYTE_TEXEL);
        let mut box_filter = BoxFilter::new(file_size.0, file_size.1, k);
        for y in 0..h {
            box_filter.push((0..w).map(|x| image.get_pixel(x, y).0));
        }
        let (width, height, texels) = box_filter.finish()?;
        Decoded {
            width,
            height,
            texels: Texels::Bytes(texels),
            has_alpha,
        }
    };
    Ok(DecodedFile { image, file_size })
}

/// Floating-point texels summed into an image 2^k times smaller each way as they arrive, in
/// any order (an EXR's tiles); each reduced texel is the mean of the texels of its block.
struct FloatSums {
    width: usize,
    height: usize,
    k: u32,
    sums: Vec<[f32; 4]>,
    finite: bool,
}

impl FloatSums {
    fn new(width: usize, height: usize, k: u32) -> FloatSums {
        let (out_w, out_h) = ((width >> k).max(1), (height >> k).max(1));
        FloatSums {
            width,
            height,
            k,
            sums: vec![[0.0; 4]; out_w * out_h],
            finite: true,
        }
    }

    fn out_size(&self) -> (usize, usize) {
        (
            (self.width >> self.k).max(1),
            (self.height >> self.k).max(1),
        )
    }

    /// Adds the texel at (`x`, `y`) of the full image (outside it: ignored).
    fn add(&mut self, x: usize, y: usize, texel: [f32; 4]) {
        if x >= self.width || y >= self.height {
            return;
        }
        self.finite &= texel.iter().all(|c| c.is_finite());
        let (out_w, out_h) = self.out_size();
        let o = (y >> self.k).min(out_h - 1) * out_w + (x >> self.k).min(out_w - 1);
        for (s, c) in self.sums[o].iter_mut().zip(texel) {
            *s += c;
        }
    }

    /// The reduced image: each sum over the texels its block holds (blocks at the right and
    /// bottom edges take the rest of the image).
    fn finish(self, has_alpha: bool) -> Result<Decoded, String> {
        if !self.finite {
            return Err("the image holds values that are not finite".into());
        }
        let (out_w, out_h) = self.out_size();
        let side = 1usize << self.k;
        let span = |o: usize, out: usize, full: usize| {
            if o + 1 == out {
                full - o * side
            } else {
                side
            }
        };
        let mut texels = self.sums;
        for (i, t) in texels.iter_mut().enumerate() {
            let n = span(i % out_w, out_w, self.width) * span(i / out_w, out_h, self.height);
            *t = t.map(|c| c / n as f32);
        }
        Ok(Decoded {
            width: out_w,
            height: out_h,
            texels: Texels::Floats(texels),
            has_alpha,
        })
    }
}

/// An OpenEXR file's first valid RGBA layer at its largest resolution level, its texels summed
/// into the reduced image as they are read so that only it is held ([`FloatSums`]).
fn decode_exr(bytes: &[u8], fit: Fit) -> Result<DecodedFile, String> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size, _| {
                let (w, h) = (size.width() as u64, size.height() as u64);
                check_size(w, h)
                    .map(|()| FloatSums::new(size.width(), size.height(), fit(w, h, FLOAT_TEXEL)))
            },
            |sums: &mut std::result::Result<FloatSums, String>,
             pos,
             (r, g, b, a): (f32, f32, f32, f32)| {
                if let Ok(sums) = sums {
                    sums.add(pos.x(), pos.y(), [r, g, b, a]);
                }
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| format!("not a readable EXR image ({e})"))?;
    let has_alpha = image.layer_data.channel_data.channels.3.is_some();
    let size = image.layer_data.size;
    let sums = image.layer_data.channel_data.pixels?;
    Ok(DecodedFile {
        image: sums.finish(has_alpha)?,
        file_size: (size.width(), size.height()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    /// A PNG of `w` × `h` RGB texels, red rising along x.
    fn png(w: u32, h: u32) -> Vec<u8> {
        let mut bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut bytes, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().unwrap();
        let data: Vec<u8> = (0..h)
            .flat_map(|_| (0..w).flat_map(|x| [(x * 255 / (w - 1)) as u8, 10, 20]))
            .collect();
        writer.write_image_data(&data).unwrap();
        writer.finish().unwrap();
        bytes
    }

    /// The CRC-32 of a PNG chunk (type and data).
    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = !0u32;
        for &b in bytes {
            crc ^= u32::from(b);
            for _ in 0..8 {
                crc = if crc & 1 == 1 {
                    (crc >> 1) ^ 0xEDB8_8320
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }

    fn embedded(bytes: Vec<u8>) -> ImageSource {
        ImageSource::Embedded {
            name: "test".into(),
            bytes: Arc::from(bytes),
        }
    }

    #[test]
    fn a_png_past_the_budget_is_reduced_while_decoding() {
        let source = embedded(png(64, 32));
        let whole = decode(&source, usize::MAX).unwrap();
        assert_eq!((whole.image.width, whole.image.height), (64, 32));
        assert!(!whole.image.has_alpha);
        // Room for a 16 × 8 pyramid only: two halvings, each texel the mean of a 4 × 4 block.
        let budget = pyramid_bytes(16 * 8, BYTE_TEXEL) as usize;
        let reduced = decode(&source, budget).unwrap();
        assert_eq!(reduced.file_size, (64, 32));
        assert_eq!((reduced.image.width, reduced.image.height), (16, 8));
        let t = bytes_of(&reduced);
        assert_red_ramp_means(t, 16, 0.5);
        for texel in &t[..16] {
            assert_eq!(&texel[1..], &[10, 20, 255]);
        }
    }

    /// The 8-bit texels of a decoded image.
    fn bytes_of(decoded: &DecodedFile) -> &[[u8; 4]] {
        match &decoded.image.texels {
            Texels::Bytes(t) => t,
            Texels::Floats(_) => panic!("8-bit texels expected"),
        }
    }

    /// The first row of `t`, `width` texels wide, reduced from the 64-texel red ramp of [`png`]
    /// and [`encoded`]: each texel within `tolerance` of the mean of its block of the ramp.
    fn assert_red_ramp_means(t: &[[u8; 4]], width: u32, tolerance: f32) {
        let block = 64 / width;
        for (i, texel) in t[..width as usize].iter().enumerate() {
            let x0 = block * i as u32;
            let mean = (x0..x0 + block).map(|x| x * 255 / 63).sum::<u32>() as f32 / block as f32;
            assert!(
                (f32::from(texel[0]) - mean).abs() <= tolerance,
                "{i}: {texel:?}"
            );
        }
    }

    /// An image of `w` × `h` RGB texels, red rising along x, in `format`.
    fn encoded(w: u32, h: u32, format: image::ImageFormat) -> Vec<u8> {
        let img =
            image::RgbImage::from_fn(w, h, |x, _| image::Rgb([(x * 255 / (w - 1)) as u8, 10, 20]));
        let mut bytes = Cursor::new(Vec::new());
        image::DynamicImage::ImageRgb8(img)
            .write_to(&mut bytes, format)
            .unwrap();
        bytes.into_inner()
    }

    #[test]
    fn jpeg_and_exr_past_the_budget_are_reduced_while_decoding() {
        // JPEG: scaled by 4 while decoding (its DCT scaling); texels near the ramp's (lossy).
        let jpeg = embedded(encoded(64, 32, image::ImageFormat::Jpeg));
        let budget = pyramid_bytes(16 * 8, BYTE_TEXEL) as usize;
        let reduced = decode(&jpeg, budget).unwrap();
        assert_eq!(reduced.file_size, (64, 32));
        assert_eq!((reduced.image.width, reduced.image.height), (16, 8));
        assert_red_ramp_means(bytes_of(&reduced), 16, 6.0);
        // Past the decoder's eighth: 1/8 while decoding, then one halving by the box filter.
        let budget = pyramid_bytes(4 * 2, BYTE_TEXEL) as usize;
        let tiny = decode(&jpeg, budget).unwrap();
        assert_eq!((tiny.image.width, tiny.image.height), (4, 2));
        assert_red_ramp_means(bytes_of(&tiny), 4, 8.0);
        // EXR: floating point, summed as read; each texel the exact mean of its 4 × 4 block.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ramp.exr");
        exr::prelude::write_rgba_file(&path, 64, 32, |x, y| {
            (x as f32 / 255.0, y as f32 / 255.0, 7.0 / 255.0, 1.0)
        })
        .unwrap();
        let exr_bytes = std::fs::read(&path).unwrap();
        let source = embedded(exr_bytes);
        let whole = decode(&source, usize::MAX).unwrap();
        assert_eq!((whole.image.width, whole.image.height), (64, 32));
        let budget = pyramid_bytes(16 * 8, FLOAT_TEXEL) as usize;
        let reduced = decode(&source, budget).unwrap();
        assert_eq!((reduced.image.width, reduced.image.height), (16, 8));
        let Texels::Floats(t) = &reduced.image.texels else {
            panic!("float texels expected")
        };
        // Texel (3, 2) averages x 12..16 and y 8..12 of x / 255 and y / 255.
        let texel = t[2 * 16 + 3];
        assert!((texel[0] - 13.5 / 255.0).abs() < 1e-6, "{texel:?}");
        assert!((texel[1] - 9.5 / 255.0).abs() < 1e-6, "{texel:?}");
        // A texel count instead of a byte budget (a dome's image).
        let few = decode_texels(&source, 200).unwrap();
        assert_eq!((few.image.width, few.image.height), (16, 8));
    }

    #[test]
    fn hdr_images_keep_their_range() {
        let img = image::Rgb32FImage::from_pixel(8, 4, image::Rgb([5.0, 0.5, 0.25]));
        let mut bytes = Cursor::new(Vec::new());
        image::DynamicImage::ImageRgb32F(img)
            .write_to(&mut bytes, image::ImageFormat::Hdr)
            .unwrap();
        let decoded = decode(&embedded(bytes.into_inner()), usize::MAX).unwrap();
        let Texels::Floats(t) = &decoded.image.texels else {
            panic!("float texels expected")
        };
        assert!(
            (t[0][0] - 5.0).abs() < 0.05 && (t[0][2] - 0.25).abs() < 0.01,
            "{:?}",
            t[0]
        );
    }

    #[test]
    fn a_png_declaring_too_many_texels_is_refused_before_decoding() {
        // A header of 65536 × 65536 texels (its checksum mended) with 2 × 2 texels of data:
        // refused from the header alone, before anything is allocated for the texels.
        let mut bytes = png(2, 2);
        bytes[16..20].copy_from_slice(&65536u32.to_be_bytes());
        bytes[20..24].copy_from_slice(&65536u32.to_be_bytes());
        let crc = crc32(&bytes[12..29]);
        bytes[29..33].copy_from_slice(&crc.to_be_bytes());
        let e = decode(&embedded(bytes), usize::MAX).unwrap_err();
        assert!(e.contains("65536×65536 texels is more than"), "{e}");
        let e = decode(&ImageSource::File("/dev/zero".into()), usize::MAX).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
    }
}
