//! ZIP-compressed scanline blocks of a flat EXR, made here rather than by the `exr` crate:
//! its ZIP deflates with miniz_oxide at level 4 and took a quarter of a 1080p teapot render's
//! CPU time. Each block of 16 rows is laid out as OpenEXR's ZIP wants it (every row's
//! channels in name order, little-endian samples, bytes split into even and odd halves, each
//! byte stored as its difference to the one before plus 128) and deflated by libdeflate at
//! level 4 (OpenEXR's own compressor and default level since 3.2), the blocks in parallel.
//! The `exr` crate still writes the header, the offset table and the chunks, so the file is
//! the one it would write but for the deflate stream inside each chunk.

use exr::block::chunk::{Chunk, CompressedBlock, CompressedScanLineBlock};
use exr::block::writer::ChunksWriter;
use exr::error::UnitResult;
use exr::prelude::f16;
use libdeflater::{CompressionLvl, Compressor};
use rayon::prelude::*;

/// Rows per ZIP block (OpenEXR's `ZIP_COMPRESSION`; `ZIPS` has one).
pub const ROWS: usize = 16;

/// libdeflate's level: OpenEXR's default ZIP level, which libdeflate compresses about twice
/// as fast as miniz_oxide does at the same level, for files 0.3 % larger on the teapot.
const LEVEL: i32 = 4;

/// One channel of the file, read from the frame where it lies: pixel `p`'s value is
/// `values[p * stride + offset]`.
#[derive(Debug, Clone, Copy)]
pub struct Plane<'a> {
    /// The channel's name (the file lists channels in name order).
    pub name: &'a str,
    /// Stored as 16-bit halves rather than 32-bit floats.
    pub half: bool,
    /// The frame's values this channel is read from.
    pub values: &'a [f32],
    /// Values per pixel in `values`.
    pub stride: usize,
    /// Index of this channel's value within a pixel's.
    pub offset: usize,
}

impl Plane<'_> {
    /// Bytes per sample.
    fn bytes(&self) -> usize {
        if self.half {
            2
        } else {
            4
        }
    }

    /// Writes row `y`'s samples (of a `width`-pixel image) into `out` as little-endian bytes.
    fn fill_row(&self, y: usize, width: usize, out: &mut [u8]) {
        let row = self.values[y * width * self.stride..].chunks(self.stride);
        for (sample, pixel) in out.chunks_exact_mut(self.bytes()).zip(row) {
            let v = pixel[self.offset];
            if self.half {
                sample.copy_from_slice(&f16::from_f32(v).to_le_bytes());
            } else {
                sample.copy_from_slice(&v.to_le_bytes());
            }
        }
    }
}

/// The uncompressed bytes of the block of rows `rows` (every row's channels in the order of
/// `planes`, which must be sorted by name).
fn block_bytes(planes: &[Plane], width: usize, rows: std::ops::Range<usize>) -> Vec<u8> {
    let row_bytes: usize = planes.iter().map(|p| p.bytes() * width).sum();
    let mut out = vec![0; row_bytes * rows.len()];
    for (y, row) in rows.zip(out.chunks_exact_mut(row_bytes)) {
        let mut rest = row;
        for plane in planes {
            let (this, next) = rest.split_at_mut(plane.bytes() * width);
            plane.fill_row(y, width, this);
            rest = next;
        }
    }
    out
}

/// OpenEXR's ZIP predictor: the even bytes, then the odd ones, each stored as its
/// difference to the byte before it plus 128.
fn predict(raw: &[u8]) -> Vec<u8> {
    let mut split = vec![0; raw.len()];
    let (even, odd) = split.split_at_mut(raw.len().div_ceil(2));
    for (i, pair) in raw.chunks(2).enumerate() {
        even[i] = pair[0];
        if let Some(&b) = pair.get(1) {
            odd[i] = b;
        }
    }
    let mut out = Vec::with_capacity(split.len());
    out.extend(split.first());
    out.extend(
        split
            .windows(2)
            .map(|w| w[1].wrapping_sub(w[0]).wrapping_add(128)),
    );
    out
}

/// A block's bytes as stored: deflated, or raw when deflating does not make them smaller (as
/// OpenEXR reads a chunk as raw exactly when its size is the uncompressed one).
fn compress(compressor: &mut Compressor, raw: Vec<u8>) -> Vec<u8> {
    let predicted = predict(&raw);
    let mut out = vec![0; compressor.zlib_compress_bound(predicted.len())];
    match compressor.zlib_compress(&predicted, &mut out) {
        Ok(n) if n < raw.len() => {
            out.truncate(n);
            out
        }
        _ => raw,
    }
}

/// Compresses the `height` rows of `planes` (sorted by name) into ZIP blocks in parallel and
/// hands them, top to bottom, to `writer` as the chunks of the file's only layer, whose data
/// window starts at row `first_row` of the frame.
pub fn write_blocks(
    planes: &[Plane],
    width: usize,
    height: usize,
    first_row: i32,
    writer: &mut impl ChunksWriter,
) -> UnitResult {
    let level = CompressionLvl::new(LEVEL).expect("level 4 is one of libdeflate's");
    let blocks: Vec<Vec<u8>> = (0..height.div_ceil(ROWS))
        .into_par_iter()
        .map_init(
            || Compressor::new(level),
            |compressor, b| {
                let rows = b * ROWS..((b + 1) * ROWS).min(height);
                compress(compressor, block_bytes(planes, width, rows))
            },
        )
        .collect();
    for (b, pixels) in blocks.into_iter().enumerate() {
        let chunk = Chunk {
            layer_index: 0,
            compressed_block: CompressedBlock::ScanLine(CompressedScanLineBlock {
                y_coordinate: first_row + (b * ROWS) as i32,
                compressed_pixels_le: pixels,
            }),
        };
        writer.write_chunk(b, chunk)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn predictor_matches_openexr_on_an_odd_length() {
        // Even bytes 10, 30, 50 then odd 20, 40; differences plus 128, the first kept.
        assert_eq!(predict(&[10, 20, 30, 40, 50]), [10, 148, 148, 98, 148]);
        assert!(predict(&[]).is_empty());
    }
}
