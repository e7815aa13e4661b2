//! Decoding image files (PNG, JPEG through `image`; OpenEXR through `exr`) into texels.

use std::io::Cursor;

use reyes_scene::ImageSource;

/// Most texels one image may have (16384 × 16384); larger images are refused before their
/// pixels are allocated.
pub const MAX_TEXELS: u64 = 1 << 28;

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

/// Reads and decodes `source`; the error says why, in words (the caller names the file).
pub fn decode(source: &ImageSource) -> Result<Decoded, String> {
    let bytes: std::borrow::Cow<[u8]> = match source {
        ImageSource::File(path) => std::fs::read(path)
            .map_err(|e| format!("cannot read it: {e}"))?
            .into(),
        ImageSource::Embedded { bytes, .. } => bytes.as_ref().into(),
    };
    if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        decode_exr(&bytes)
    } else {
        decode_8bit(&bytes)
    }
}

fn decode_8bit(bytes: &[u8]) -> Result<Decoded, String> {
    use image::ImageDecoder;
    let mut reader = image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_TEXELS * 8);
    reader.limits(limits);
    let decoder = reader
        .into_decoder()
        .map_err(|e| format!("not a PNG, JPEG or EXR image ({e})"))?;
    let (w, h) = decoder.dimensions();
    if u64::from(w) * u64::from(h) > MAX_TEXELS || w == 0 || h == 0 {
        return Err(format!("{w}×{h} texels is more than {MAX_TEXELS}"));
    }
    let image = image::DynamicImage::from_decoder(decoder).map_err(|e| e.to_string())?;
    let has_alpha = image.color().has_alpha();
    let rgba = image.into_rgba8();
    Ok(Decoded {
        width: w as usize,
        height: h as usize,
        texels: Texels::Bytes(rgba.pixels().map(|p| p.0).collect()),
        has_alpha,
    })
}

fn decode_exr(bytes: &[u8]) -> Result<Decoded, String> {
    use exr::prelude::*;
    struct Pixels {
        width: usize,
        texels: Vec<[f32; 4]>,
        too_big: bool,
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size, _| {
                let n = size.width() as u64 * size.height() as u64;
                let too_big = n > MAX_TEXELS;
                Pixels {
                    width: size.width(),
                    texels: if too_big {
                        Vec::new()
                    } else {
                        vec![[0.0; 4]; n as usize]
                    },
                    too_big,
                }
            },
            |p: &mut Pixels, pos, (r, g, b, a): (f32, f32, f32, f32)| {
                if let Some(t) = p.texels.get_mut(pos.y() * p.width + pos.x()) {
                    *t = [r, g, b, a];
                }
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| format!("not a readable EXR image ({e})"))?;
    let channels = &image.layer_data.channel_data;
    let has_alpha = channels.channels.3.is_some();
    let size = image.layer_data.size;
    let pixels = image.layer_data.channel_data.pixels;
    if pixels.too_big || size.area() == 0 {
        return Err(format!(
            "{}×{} texels is more than {MAX_TEXELS}",
            size.width(),
            size.height()
        ));
    }
    if pixels.texels.iter().flatten().any(|x| !x.is_finite()) {
        return Err("the image holds values that are not finite".into());
    }
    Ok(Decoded {
        width: size.width(),
        height: size.height(),
        texels: Texels::Floats(pixels.texels),
        has_alpha,
    })
}
