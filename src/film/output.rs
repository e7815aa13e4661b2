//! Writing finished frames: OpenEXR (linear, RGBA + Z + AOVs), deep OpenEXR (`*.deep.exr`:
//! every pixel's visible points, see [`super::deep`]) and PNG (sRGB preview).

use std::path::Path;

use exr::math::Vec2;
use exr::meta::attribute::{ChannelDescription, SampleType, Text};
use exr::meta::header::Header;
use exr::meta::BlockDescription;
use exr::prelude::{Compression, ImageAttributes, LayerAttributes, LineOrder, SmallVec};

use super::Image;
use reyes_scene::ExrCompression;

mod zip;

/// A frame could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The extension names no format we write.
    #[error("{0}: unknown image format (use .exr or .png)")]
    UnknownFormat(String),
    /// The EXR writer failed.
    #[error("{path}: cannot write EXR: {message}")]
    Exr {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The deep EXR could not be written (or the render kept no deep pixels).
    #[error("{path}: cannot write deep EXR: {message}")]
    DeepExr {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The PNG writer failed.
    #[error("{path}: cannot write PNG: {message}")]
    Png {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// Which channels an EXR file gets besides RGBA, their names, and how they are stored.
#[derive(Debug, Clone, Default)]
pub struct ExrChannels {
    /// Write the `Z` channel (camera depth).
    pub z: bool,
    /// Names of the frame's AOV channels, one per value in `Image::aov` (e.g. `N.X`).
    pub aov_names: Vec<String>,
    /// Store RGBA and the AOVs as 16-bit halves (`Z` stays 32-bit).
    pub half: bool,
    /// How the scanline blocks are compressed.
    pub compression: ExrCompression,
}

/// Writes `frame` to `path`, choosing the format by the extension (`.deep.exr` is deep). PNG
/// is sRGB-encoded; its alpha is straight when the background is black and opaque otherwise
/// (the background is then part of the picture).
pub fn write(
    frame: &Image,
    path: &Path,
    channels: &ExrChannels,
    background_is_black: bool,
) -> Result<(), OutputError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("exr") if super::deep::is_deep_path(path) => write_deep_exr(frame, path),
        Some("exr") => write_exr(frame, path, channels),
        Some("png") => write_png(frame, path, background_is_black),
        _ => Err(OutputError::UnknownFormat(path.display().to_string())),
    }
}

fn write_exr(frame: &Image, path: &Path, ch: &ExrChannels) -> Result<(), OutputError> {
    let pixels = frame.width * frame.height;
    let consistent = frame.rgba.len() == pixels
        && frame.depth.len() == pixels
        && frame.aov.len() == pixels * frame.aov_stride
        && ch.aov_names.len() <= frame.aov_stride;
    if !consistent {
        return Err(OutputError::Exr {
            path: path.display().to_string(),
            message: format!(
                "the frame's buffers do not match its {}×{} pixels and {} AOV channel names",
                frame.width,
                frame.height,
                ch.aov_names.len()
            ),
        });
    }
    let rgba = frame.rgba.as_flattened();
    let plane = |name, half, values, stride, offset| zip::Plane {
        name,
        half,
        values,
        stride,
        offset,
    };
    let mut planes: Vec<zip::Plane> = ["R", "G", "B", "A"]
        .into_iter()
        .enumerate()
        .map(|(c, name)| plane(name, ch.half, rgba, 4, c))
        .collect();
    if ch.z {
        // Depth stays 32-bit: halves lose too much of it.
        planes.push(plane("Z", false, &frame.depth, 1, 0));
    }
    for (c, name) in ch.aov_names.iter().enumerate() {
        planes.push(plane(name, ch.half, &frame.aov, frame.aov_stride, c));
    }
    planes.sort_by_key(|p| p.name);
    let error = |message: String| OutputError::Exr {
        path: path.display().to_string(),
        message,
    };
    let mut names = SmallVec::new();
    for p in &planes {
        let name = Text::new_or_none(p.name)
            .ok_or_else(|| error(format!("channel name {:?} is not Latin-1", p.name)))?;
        let sample = if p.half {
            SampleType::F16
        } else {
            SampleType::F32
        };
        names.push(ChannelDescription::named(name, sample));
    }
    // A crop window's pixels are the data window, placed in the whole frame's display window.
    let (compression, blocks) = match ch.compression {
        ExrCompression::Zip => (Compression::ZIP16, zip::Blocks::ZIP),
        ExrCompression::Zips => (Compression::ZIP1, zip::Blocks::ZIPS),
        ExrCompression::None => (Compression::Uncompressed, zip::Blocks::NONE),
    };
    let header = Header::new(Text::default(), (frame.width, frame.height), names)
        // Scanline blocks stored in order.
        .with_encoding(
            compression,
            BlockDescription::ScanLines,
            LineOrder::Increasing,
        )
        .with_attributes(LayerAttributes {
            layer_position: Vec2(frame.origin[0] as i32, frame.origin[1] as i32),
            ..LayerAttributes::default()
        })
        .with_shared_attributes(ImageAttributes::with_size((
            frame.full_size[0],
            frame.full_size[1],
        )));
    let file = std::fs::File::create(path).map_err(|e| error(e.to_string()))?;
    let first_row = frame.origin[1] as i32;
    exr::block::write(
        std::io::BufWriter::new(file),
        std::iter::once(header).collect(),
        true,
        |_, writer| {
            let size = (frame.width, frame.height);
            zip::write_blocks(&planes, size, first_row, blocks, writer)
        },
    )
    .map_err(|e| {
        // Leave no file that only looks like an EXR.
        let _ = std::fs::remove_file(path);
        error(e.to_string())
    })
}

/// Writes the frame's deep pixels (float R, G, B, A, Z, ZBack) over its data window.
fn write_deep_exr(frame: &Image, path: &Path) -> Result<(), OutputError> {
    let error = |message: String| OutputError::DeepExr {
        path: path.display().to_string(),
        message,
    };
    let Some(deep) = &frame.deep else {
        return Err(error(
            "this frame kept no deep pixels (only a render whose outputs name a .deep.exr \
             file keeps them)"
                .into(),
        ));
    };
    let window = reyes_deep_exr::Window {
        origin: frame.origin.map(|o| o as i32),
        size: [frame.width, frame.height],
        display: frame.full_size,
    };
    deep.write(path, window).map_err(|e| error(e.message))
}

/// The sRGB transfer function, linear [0, 1] in.
pub fn srgb_encode(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

fn write_png(frame: &Image, path: &Path, straight_alpha: bool) -> Result<(), OutputError> {
    let to8 = |x: f32| (x * 255.0 + 0.5) as u8;
    let mut bytes = Vec::with_capacity(frame.width * frame.height * 4);
    for p in &frame.rgba {
        let a = p[3].clamp(0.0, 1.0);
        let (un, alpha) = if straight_alpha {
            (if a > 0.0 { 1.0 / a } else { 0.0 }, a)
        } else {
            (1.0, 1.0)
        };
        for c in &p[..3] {
            bytes.push(to8(srgb_encode(c * un)));
        }
        bytes.push(to8(alpha));
    }
    image::save_buffer(
        path,
        &bytes,
        frame.width as u32,
        frame.height as u32,
        image::ColorType::Rgba8,
    )
    .map_err(|e| OutputError::Png {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve_endpoints_and_midtone() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_encode(0.214) - 0.5).abs() < 2e-3);
    }

    #[test]
    fn exr_and_png_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let mut f = Image::new(3, 2, 3);
        f.rgba[4] = [0.25, 0.5, 2.0, 1.0];
        f.depth[4] = 7.5;
        f.aov[4 * 3 + 1] = -1.0;
        let ch = ExrChannels {
            z: true,
            aov_names: vec!["N.X".into(), "N.Y".into(), "N.Z".into()],
            half: false,
            compression: ExrCompression::Zip,
        };
        let exr_path = dir.path().join("a.exr");
        write(&f, &exr_path, &ch, true).unwrap();
        let img = exr::prelude::read_all_flat_layers_from_file(&exr_path).unwrap();
        let layer = &img.layer_data[0];
        let get = |name: &str| {
            let c = layer
                .channel_data
                .list
                .iter()
                .find(|c| c.name.to_string() == name)
                .unwrap_or_else(|| panic!("no channel {name}"));
            c.sample_data.value_by_flat_index(4).to_f32()
        };
        assert_eq!(get("B"), 2.0);
        assert_eq!(get("Z"), 7.5);
        assert_eq!(get("N.Y"), -1.0);
        let png_path = dir.path().join("a.png");
        write(&f, &png_path, &ch, true).unwrap();
        let png = image::open(&png_path).unwrap().to_rgba8();
        assert_eq!(png.get_pixel(1, 1).0, [137, 188, 255, 255]);
        assert_eq!(png.get_pixel(0, 0).0[3], 0);
        assert!(write(&f, &dir.path().join("a.tif"), &ch, true).is_err());
    }

    /// Every channel's samples in the EXR at `path` (name, f32 bits), and the data window's
    /// position.
    fn read_back(path: &Path) -> (Vec2<i32>, Vec<(String, Vec<u32>)>) {
        let img = exr::prelude::read_all_flat_layers_from_file(path).unwrap();
        let layer = &img.layer_data[0];
        let channels = layer.channel_data.list.iter();
        let bits = channels
            .map(|c| {
                let values = c.sample_data.values_as_f32().map(f32::to_bits).collect();
                (c.name.to_string(), values)
            })
            .collect();
        (layer.attributes.layer_position, bits)
    }

    #[test]
    fn exr_keeps_every_bit_across_blocks_crops_and_halves() {
        // 37 rows: two whole ZIP blocks and a short one; noise on the left (which deflates to
        // more than it is, so some blocks are stored raw) and flat colour on the right.
        let (w, h) = (23, 37);
        let mut f = Image::new(w, h, 3);
        f.origin = [5, 11];
        f.full_size = [40, 60];
        let mut state = 0x9e37_79b9_u32;
        let mut noise = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            (state % 20_000) as f32 / 10.0 - 1000.0
        };
        for y in 0..h {
            for x in 0..w {
                let p = y * w + x;
                let top = y < 16;
                f.rgba[p] = if x < 12 && top {
                    [noise(), noise(), noise(), noise()]
                } else {
                    [0.5, 0.25, 0.125, 1.0]
                };
                f.depth[p] = if top { noise() } else { 3.0 };
                for c in 0..3 {
                    f.aov[p * 3 + c] = noise();
                }
            }
        }
        let dir = tempfile::tempdir().unwrap();
        let choices = [false, true]
            .into_iter()
            .flat_map(|half| ExrCompression::ALL.map(|(_, c)| (half, c)));
        for (half, compression) in choices {
            let ch = ExrChannels {
                z: true,
                aov_names: vec!["N.X".into(), "N.Y".into(), "N.Z".into()],
                half,
                compression,
            };
            let path = dir.path().join(format!("half-{half}-{compression:?}.exr"));
            write(&f, &path, &ch, true).unwrap();
            let (origin, channels) = read_back(&path);
            assert_eq!(origin, Vec2(5, 11));
            let names: Vec<&str> = channels.iter().map(|(n, _)| n.as_str()).collect();
            assert_eq!(names, ["A", "B", "G", "N.X", "N.Y", "N.Z", "R", "Z"]);
            let stored = |v: f32, is_half: bool| {
                if is_half {
                    exr::prelude::f16::from_f32(v).to_f32().to_bits()
                } else {
                    v.to_bits()
                }
            };
            for (name, bits) in &channels {
                let expected: Vec<u32> = (0..w * h)
                    .map(|p| match name.as_str() {
                        "R" => stored(f.rgba[p][0], half),
                        "G" => stored(f.rgba[p][1], half),
                        "B" => stored(f.rgba[p][2], half),
                        "A" => stored(f.rgba[p][3], half),
                        "Z" => stored(f.depth[p], false),
                        n => {
                            let c = ["N.X", "N.Y", "N.Z"].iter().position(|a| a == &n).unwrap();
                            stored(f.aov[p * 3 + c], half)
                        }
                    })
                    .collect();
                assert_eq!(bits, &expected, "{name}, half {half}, {compression:?}");
            }
        }
    }

    #[test]
    fn an_exr_asked_for_more_aov_channels_than_the_frame_holds_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let f = Image::new(4, 3, 1);
        let ch = ExrChannels {
            z: true,
            aov_names: vec!["N.X".into(), "N.Y".into()],
            half: false,
            compression: ExrCompression::Zip,
        };
        let path = dir.path().join("a.exr");
        let err = write(&f, &path, &ch, true).unwrap_err().to_string();
        assert!(err.contains("a.exr") && err.contains("AOV"), "{err}");
        assert!(!path.exists());
    }

    #[test]
    fn exr_of_a_flat_frame_is_compressed() {
        // 8 float channels of 64 x 64 pixels hold 128 KiB; one colour deflates to far less.
        let mut f = Image::new(64, 64, 3);
        f.rgba.fill([0.5, 0.25, 0.125, 1.0]);
        let ch = ExrChannels {
            z: true,
            aov_names: vec!["N.X".into(), "N.Y".into(), "N.Z".into()],
            half: false,
            compression: ExrCompression::Zip,
        };
        let dir = tempfile::tempdir().unwrap();
        let size = |compression| {
            let path = dir.path().join(format!("flat-{compression:?}.exr"));
            let ch = ExrChannels {
                compression,
                ..ch.clone()
            };
            write(&f, &path, &ch, true).unwrap();
            let (_, channels) = read_back(&path);
            let (_, r) = channels.iter().find(|(n, _)| n == "R").unwrap();
            assert!(r.iter().all(|&b| b == 0.5f32.to_bits()));
            std::fs::metadata(&path).unwrap().len()
        };
        let (zip, zips, none) = (
            size(ExrCompression::Zip),
            size(ExrCompression::Zips),
            size(ExrCompression::None),
        );
        assert!(zip < 4096, "{zip} bytes");
        // One row a block deflates less well; stored, the 128 KiB are all there.
        assert!(
            zip < zips && zips < none && none > 128 * 1024,
            "{zip} {zips} {none}"
        );
    }
}
