//! ZIP-compressed scanline blocks of a flat EXR, made here rather than by the `exr` crate:
//! its ZIP deflates with miniz_oxide at level 4 and took a quarter of a 1080p teapot render's
//! CPU time. Each block of 16 rows (ZIP; one row for ZIPS) is laid out as OpenEXR's ZIP wants
//! it (every row's channels in name order, little-endian samples, bytes split into even and odd
//! halves, each byte stored as its difference to the one before plus 128) and deflated by
//! libdeflate at level 4 (OpenEXR's own compressor and default level since 3.2), the blocks in
//! parallel; uncompressed files get one-row blocks stored as they are.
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

/// How the file's blocks are made: rows per block, and whether they are deflated (OpenEXR's
/// ZIP, `ZIPS` and uncompressed scanlines).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Blocks {
    /// Scanlines per block.
    pub rows: usize,
    /// Whether a block is deflated (ZIP) or stored as it is.
    pub deflate: bool,
}

impl Blocks {
    /// OpenEXR's `ZIP_COMPRESSION`: 16 rows a block, deflated.
    pub const ZIP: Blocks = Blocks {
        rows: ROWS,
        deflate: true,
    };
    /// OpenEXR's `ZIPS_COMPRESSION`: one row a block, deflated.
    pub const ZIPS: Blocks = Blocks {
        rows: 1,
        deflate: true,
    };
    /// OpenEXR's `NO_COMPRESSION`: one row a block, stored as it is.
    pub const NONE: Blocks = Blocks {
        rows: 1,
        deflate: false,
    };
}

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

    /// Writes row `y`'s samples (of a `width`-pixel image) as the predictor splits them: the
    /// even bytes of their little-endian bytes into `even`, the odd ones into `odd` (every
    /// sample has an even number of bytes and starts at an even offset, so a sample's bytes
    /// alternate between the halves).
    fn split_row(&self, y: usize, width: usize, even: &mut [u8], odd: &mut [u8]) {
        let row = self.values[y * width * self.stride..].chunks(self.stride);
        let n = self.bytes() / 2;
        let halves = even.chunks_exact_mut(n).zip(odd.chunks_exact_mut(n));
        for ((e, o), pixel) in halves.zip(row) {
            let v = pixel[self.offset];
            if self.half {
                [e[0], o[0]] = f16::from_f32(v).to_le_bytes();
            } else {
                [e[0], o[0], e[1], o[1]] = v.to_le_bytes();
            }
        }
    }
}

/// Writes the block of rows `rows` (every row's channels in the order of `planes`, which must
/// be sorted by name) into `out` as OpenEXR's ZIP predictor splits it: the even bytes of the
/// uncompressed block, then its odd bytes. `out` keeps its storage from block to block (every
/// byte is written, so only its growth is zeroed).
fn split_block(planes: &[Plane], width: usize, rows: std::ops::Range<usize>, out: &mut Vec<u8>) {
    let row_half: usize = planes.iter().map(|p| p.bytes() / 2 * width).sum();
    out.resize(2 * row_half * rows.len(), 0);
    let (even, odd) = out.split_at_mut(row_half * rows.len());
    let halves = even
        .chunks_exact_mut(row_half)
        .zip(odd.chunks_exact_mut(row_half));
    for (y, (mut e, mut o)) in rows.zip(halves) {
        for plane in planes {
            let n = plane.bytes() / 2 * width;
            let (e_now, e_next) = e.split_at_mut(n);
            let (o_now, o_next) = o.split_at_mut(n);
            plane.split_row(y, width, e_now, o_now);
            (e, o) = (e_next, o_next);
        }
    }
}

/// The rest of OpenEXR's ZIP predictor: each byte of the split block stored as its
/// difference to the one before it plus 128 (the first as it is), into `out`.
fn differences(split: &[u8], out: &mut Vec<u8>) {
    out.clear();
    out.extend(split.first());
    let pairs = split.iter().zip(split.iter().skip(1));
    out.extend(pairs.map(|(a, b)| b.wrapping_sub(*a).wrapping_add(128)));
}

/// The uncompressed block back from its split halves.
fn interleave(split: &[u8]) -> Vec<u8> {
    let (even, odd) = split.split_at(split.len() / 2);
    even.iter().zip(odd).flat_map(|(e, o)| [*e, *o]).collect()
}

/// What a thread compressing blocks keeps from one block to the next.
struct Scratch {
    compressor: Compressor,
    split: Vec<u8>,
    predicted: Vec<u8>,
    deflated: Vec<u8>,
}

impl Scratch {
    /// Empty buffers and a compressor at [`LEVEL`].
    fn new() -> Scratch {
        Scratch {
            compressor: Compressor::new(
                CompressionLvl::new(LEVEL).expect("libdeflate has level 4"),
            ),
            split: Vec::new(),
            predicted: Vec::new(),
            deflated: Vec::new(),
        }
    }

    /// The bytes of the block of rows `rows` as stored: deflated when `deflate` asks and that
    /// makes them smaller, else raw (as OpenEXR reads a chunk as raw exactly when its size is
    /// the uncompressed one).
    fn block(
        &mut self,
        planes: &[Plane],
        width: usize,
        rows: std::ops::Range<usize>,
        deflate: bool,
    ) -> Vec<u8> {
        split_block(planes, width, rows, &mut self.split);
        if !deflate {
            return interleave(&self.split);
        }
        differences(&self.split, &mut self.predicted);
        let bound = self.compressor.zlib_compress_bound(self.predicted.len());
        self.deflated.resize(bound, 0);
        let deflated = self
            .compressor
            .zlib_compress(&self.predicted, &mut self.deflated);
        match deflated {
            Ok(n) if n < self.split.len() => self.deflated[..n].to_vec(),
            _ => interleave(&self.split),
        }
    }
}

/// Lays out the `height` rows of `planes` (sorted by name) in blocks as `blocks` says, in
/// parallel, and hands them, top to bottom, to `writer` as the chunks of the file's only layer,
/// whose data window starts at row `first_row` of the frame. Blocks are made a batch of a few
/// per thread at a time and written before the next batch, so the compressed file is never held
/// whole (an image of incompressible blocks would hold its size again).
pub fn write_blocks(
    planes: &[Plane],
    (width, height): (usize, usize),
    first_row: i32,
    blocks: Blocks,
    writer: &mut impl ChunksWriter,
) -> UnitResult {
    let rows = blocks.rows.max(1);
    let count = height.div_ceil(rows);
    let batch = 4 * rayon::current_num_threads().max(1);
    for first in (0..count).step_by(batch) {
        let made: Vec<Vec<u8>> = (first..(first + batch).min(count))
            .into_par_iter()
            .map_init(Scratch::new, |scratch, b| {
                let span = b * rows..((b + 1) * rows).min(height);
                scratch.block(planes, width, span, blocks.deflate)
            })
            .collect();
        for (b, pixels) in (first..).zip(made) {
            let chunk = Chunk {
                layer_index: 0,
                compressed_block: CompressedBlock::ScanLine(CompressedScanLineBlock {
                    y_coordinate: first_row + (b * rows) as i32,
                    compressed_pixels_le: pixels,
                }),
            };
            writer.write_chunk(b, chunk)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn predictor_matches_openexr() {
        // One pixel of two channels, "A" a half (bytes 0x00 0x3c) and "B" a float 1.0
        // (bytes 00 00 80 3f): uncompressed 00 3c 00 00 80 3f, even bytes 00 00 80, odd 3c 00 3f.
        let (a, b) = ([1.0], [1.0]);
        let plane = |name, half, values| Plane {
            name,
            half,
            values,
            stride: 1,
            offset: 0,
        };
        let mut split = Vec::new();
        split_block(
            &[plane("A", true, &a), plane("B", false, &b)],
            1,
            0..1,
            &mut split,
        );
        assert_eq!(split, [0x00, 0x00, 0x80, 0x3c, 0x00, 0x3f]);
        assert_eq!(interleave(&split), [0x00, 0x3c, 0x00, 0x00, 0x80, 0x3f]);
        // 0 as it is, then 0 - 0, 0x80 - 0, 0x3c - 0x80, 0 - 0x3c and 0x3f - 0, each plus 128
        // modulo 256.
        let mut predicted = vec![7];
        differences(&split, &mut predicted);
        assert_eq!(predicted, [0x00, 0x80, 0x00, 0x3c, 0x44, 0xbf]);
        differences(&[], &mut predicted);
        assert!(predicted.is_empty());
    }

    #[test]
    fn blocks_that_deflate_to_more_are_stored_raw() {
        // Random bits (exponents below 128, so no NaN) do not deflate; a constant does.
        let mut state = 0x2545_f491_u32;
        let noise: Vec<f32> = (0..64 * ROWS)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                f32::from_bits(state & 0xbfff_ffff)
            })
            .collect();
        let flat = vec![0.5f32; 64 * ROWS];
        let mut scratch = Scratch::new();
        for (values, raw) in [(&noise, true), (&flat, false)] {
            let plane = Plane {
                name: "R",
                half: false,
                values,
                stride: 1,
                offset: 0,
            };
            let stored = scratch.block(&[plane], 64, 0..ROWS, true);
            let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
            assert_eq!(stored == bytes, raw);
            assert!(stored.len() <= bytes.len());
        }
    }
}
