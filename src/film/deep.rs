//! Deep output: every pixel's visible points, filtered, as deep samples for a deep scanline EXR.
//!
//! How a pixel's deep samples come from its samples (as RenderMan's deep output does it): each
//! sample the pixel filter reaches gives what every point it sees adds to its composite (its
//! transparent points front to back, then its opaque hit; [`SampleBuffer::seen_points`]),
//! weighted by the filter and divided by the pixel's total weight, exactly as the flat pixel
//! weighs the sample's composite. The pixel's points are sorted by depth, and points closer than
//! [`MERGE_DEPTH`] of their depth to the previous one merge (the samples of one surface, which
//! hit it at slightly different depths across the pixel): one deep sample per surface per
//! pixel, `Z` its nearest point and `ZBack` its farthest, so samples never overlap in depth.
//! A merged sample adds colour `C` and coverage `A` to the flat pixel; deep compositing
//! multiplies a sample by the transmittance `T` of those in front (1 − the coverage added
//! before it), so the sample stores `C / T` and `A / T`: compositing the samples front to back
//! ("over", which OpenEXR's flattening does) gives the flat pixel back. The background is not
//! a sample: over a black background (the default) the flattened deep file is the flat image.
//!
//! Memory: a bucket's deep pixels are kept in the frame ([`DeepFrame`]) until the frame is
//! written, 24 bytes per deep sample and 4 per pixel (an opaque 1920×1080 frame about 60 MB;
//! ten transparent layers about ten times the samples).

use std::path::Path;

use reyes_deep_exr::{DeepExrError, DeepImage, DeepSample, DeepWriter, Window};

use super::Filter;
use crate::hiding::{SampleBuffer, SampleRun};

/// Points of one pixel closer in depth than this fraction of their depth to the point before
/// them are one surface and merge into one deep sample (a slanted surface's samples spread
/// over its depth range across the pixel; distinct surfaces closer than this merge too, as
/// flattening still gives the same pixel).
pub const MERGE_DEPTH: f32 = 1e-2;

/// Transmittance below which nothing behind can show (points there are dropped).
const OPAQUE_TRANSMITTANCE: f32 = 1e-6;

/// Rows handed to the EXR writer at once.
const BAND_ROWS: usize = 16;

/// Whether `path` names a deep EXR output (`*.deep.exr`, any case).
pub fn is_deep_path(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.to_ascii_lowercase().ends_with(".deep.exr"))
}

/// One point of a pixel: what it adds to the flat pixel, weighted.
#[derive(Debug, Clone, Copy)]
struct PixelPoint {
    depth: f32,
    rgba: [f32; 4],
}

/// The deep pixels `x0..x0+width`, `y0..y0+height` of `buf` under `filter` (the same reach and
/// weights as [`super::resolve`]), a block whose window is those pixels. Call before the buffer
/// is composited.
pub fn resolve_deep(
    buf: &SampleBuffer,
    filter: &Filter,
    x0: i32,
    y0: i32,
    width: usize,
    height: usize,
) -> DeepImage {
    let [mx, my] = filter.margin();
    // A pixel whose filter reaches no sample that sees a point (an opaque hit or a transparent
    // one) has no deep samples: its samples are not weighed at all.
    let sees = |run: &SampleRun| {
        (0..run.depth.len()).any(|k| {
            let mut seen = run.depth[k].is_finite();
            if !seen {
                buf.seen_points(run.first + k, |_| seen = true);
            }
            seen
        })
    };
    let reached = super::reached_by(buf, sees, [mx, my], x0, y0, width, height);
    let mut counts = Vec::with_capacity(width * height);
    let mut samples = Vec::new();
    let mut points: Vec<PixelPoint> = Vec::new();
    for (ty, reached) in (y0..y0 + height as i32).zip(reached.chunks_exact(width)) {
        for (tx, &reached) in (x0..x0 + width as i32).zip(reached) {
            if !reached {
                counts.push(0);
                continue;
            }
            points.clear();
            let mut total = 0.0;
            for spy in ty - my..=ty + my {
                for spx in tx - mx..=tx + mx {
                    let (kx, ky) = ((tx - spx + mx) as usize, (ty - spy + my) as usize);
                    for run in buf.pixel_runs(spx, spy) {
                        for (k, (&x, &y)) in run.x.iter().zip(run.y).enumerate() {
                            let w = filter.taps(x - spx as f32, 0)[kx]
                                * filter.taps(y - spy as f32, 1)[ky];
                            if w == 0.0 {
                                continue;
                            }
                            total += w;
                            buf.seen_points(run.first + k, |s| {
                                let c = s.color * w;
                                points.push(PixelPoint {
                                    depth: s.depth,
                                    rgba: [c.x, c.y, c.z, s.alpha * w],
                                });
                            });
                        }
                    }
                }
            }
            let before = samples.len();
            if total != 0.0 {
                deep_samples(&mut points, 1.0 / total, &mut samples);
            }
            counts.push((samples.len() - before) as u32);
        }
    }
    DeepImage {
        window: Window {
            origin: [x0, y0],
            size: [width, height],
            display: [width, height],
        },
        counts,
        samples,
    }
}

/// Sorts a pixel's weighted points by depth, merges those of one surface, scales them by
/// `scale` (1 / the pixel's filter weight) and appends them to `out` as deep samples.
fn deep_samples(points: &mut [PixelPoint], scale: f32, out: &mut Vec<DeepSample>) {
    points.sort_unstable_by(|a, b| a.depth.total_cmp(&b.depth));
    let mut transmittance = 1.0f32;
    let mut at = 0;
    while at < points.len() && transmittance > OPAQUE_TRANSMITTANCE {
        let z = points[at].depth;
        let mut z_back = z;
        let mut sum = [0.0f32; 4];
        while at < points.len() && points[at].depth - z_back <= MERGE_DEPTH * points[at].depth {
            z_back = points[at].depth;
            for (s, v) in sum.iter_mut().zip(points[at].rgba) {
                *s += v * scale;
            }
            at += 1;
        }
        let inv = 1.0 / transmittance;
        out.push(DeepSample {
            rgba: sum.map(|v| v * inv),
            z,
            z_back,
        });
        transmittance -= sum[3];
    }
}

/// A frame's deep pixels as its buckets made them, until the frame is written.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DeepFrame {
    /// Each bucket's block, its window's origin in the frame's pixels (from the data window's
    /// corner).
    blocks: Vec<DeepImage>,
}

impl DeepFrame {
    /// A bucket's deep pixels, its top-left pixel at 0, 0.
    pub fn bucket(mut block: DeepImage) -> DeepFrame {
        block.window.origin = [0, 0];
        DeepFrame {
            blocks: vec![block],
        }
    }

    /// Keeps the blocks of `part` (a bucket's, or any part of the frame) with its top-left
    /// pixel at (`x0`, `y0`) of this frame.
    pub fn put_frame(&mut self, x0: usize, y0: usize, part: &DeepFrame) {
        for b in &part.blocks {
            let mut b = b.clone();
            b.window.origin[0] += x0 as i32;
            b.window.origin[1] += y0 as i32;
            self.blocks.push(b);
        }
    }

    /// Deep samples held.
    pub fn samples(&self) -> usize {
        self.blocks.iter().map(|b| b.samples.len()).sum()
    }

    /// Writes the frame as a deep scanline EXR over `window` (the data window in the frame),
    /// band by band from the top; pixels no block holds have no samples.
    pub fn write(&self, path: &Path, window: Window) -> Result<(), DeepExrError> {
        let mut blocks: Vec<(&DeepImage, Vec<usize>)> =
            self.blocks.iter().map(|b| (b, b.offsets())).collect();
        blocks.sort_by_key(|(b, _)| (b.window.origin[1], b.window.origin[0]));
        let width = window.size[0];
        let mut writer = DeepWriter::create(path, window)?;
        let mut counts = Vec::with_capacity(width * BAND_ROWS);
        let mut samples = Vec::new();
        for y in 0..window.size[1] {
            let row_start = counts.len();
            for (b, offsets) in &blocks {
                let [bx, by] = b.window.origin.map(|o| o as usize);
                let [bw, bh] = b.window.size;
                if y < by || y >= by + bh || bx >= width {
                    continue;
                }
                // Pixels no block covered stay empty.
                counts.resize(row_start + bx, 0);
                let first = (y - by) * bw;
                let last = first + bw.min(width - bx);
                counts.extend_from_slice(&b.counts[first..last]);
                samples.extend_from_slice(&b.samples[offsets[first]..offsets[last]]);
            }
            counts.resize(row_start + width, 0);
            if (y + 1) % BAND_ROWS == 0 || y + 1 == window.size[1] {
                writer.write_rows(&counts, &samples)?;
                counts.clear();
                samples.clear();
            }
        }
        writer.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(depth: f32, rgb: f32, alpha: f32) -> PixelPoint {
        PixelPoint {
            depth,
            rgba: [rgb, rgb, rgb, alpha],
        }
    }

    /// Front-to-back "over" of deep samples, as OpenEXR flattens them.
    fn flatten(samples: &[DeepSample]) -> [f32; 4] {
        let mut out = [0.0f32; 4];
        for s in samples {
            let t = 1.0 - out[3];
            for (o, v) in out.iter_mut().zip(s.rgba) {
                *o += t * v;
            }
        }
        out
    }

    #[test]
    fn merged_samples_flatten_to_the_sum_of_what_the_points_add() {
        // Four samples of weight 1: two see a half-transparent red-ish surface (at depths
        // 2.0 and 2.001) over an opaque one at 5, two see only the opaque one (5.002).
        let mut points = vec![
            point(5.0, 0.1, 0.5),
            point(2.0, 0.3, 0.5),
            point(2.001, 0.3, 0.5),
            point(5.0, 0.1, 0.5),
            point(5.002, 0.4, 1.0),
            point(5.002, 0.4, 1.0),
        ];
        let mut out = Vec::new();
        deep_samples(&mut points, 0.25, &mut out);
        assert_eq!(out.len(), 2, "{out:?}");
        assert_eq!((out[0].z, out[0].z_back), (2.0, 2.001));
        assert_eq!((out[1].z, out[1].z_back), (5.0, 5.002));
        // The front surface covers a quarter of the pixel; the back one what is left, fully.
        assert!((out[0].rgba[3] - 0.25).abs() < 1e-6);
        assert!((out[1].rgba[3] - 1.0).abs() < 1e-6);
        let flat = flatten(&out);
        let want = (0.3 * 2.0 + 0.1 * 2.0 + 0.4 * 2.0) / 4.0;
        assert!((flat[0] - want).abs() < 1e-6, "{flat:?}");
        assert!((flat[3] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn points_behind_full_coverage_are_dropped_and_far_surfaces_stay_apart() {
        let mut points = vec![point(1.0, 1.0, 1.0), point(3.0, 1.0, 1.0)];
        let mut out = Vec::new();
        deep_samples(&mut points, 1.0, &mut out);
        assert_eq!(out.len(), 1);
        let mut points = vec![point(1.0, 0.5, 0.5), point(1.1, 0.5, 0.5)];
        out.clear();
        deep_samples(&mut points, 1.0, &mut out);
        assert_eq!(
            out.len(),
            2,
            "a tenth of the depth apart is another surface"
        );
        assert!((out[1].rgba[3] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn frames_write_their_blocks_in_place_and_empty_pixels_between() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.deep.exr");
        let block = |counts: Vec<u32>, z: f32| DeepImage {
            window: Window {
                origin: [0, 0],
                size: [2, 2],
                display: [2, 2],
            },
            samples: (0..counts.iter().sum::<u32>())
                .map(|k| DeepSample {
                    rgba: [1.0, 0.0, 0.0, 1.0],
                    z: z + k as f32,
                    z_back: z + k as f32,
                })
                .collect(),
            counts,
        };
        let mut frame = DeepFrame::default();
        // A 5×2 frame: blocks at columns 2 and 0 (given out of order), column 4 empty.
        frame.put_frame(2, 0, &DeepFrame::bucket(block(vec![1, 0, 2, 1], 10.0)));
        frame.put_frame(0, 0, &DeepFrame::bucket(block(vec![0, 1, 0, 0], 20.0)));
        assert_eq!(frame.samples(), 5);
        let window = Window {
            origin: [3, 4],
            size: [5, 2],
            display: [10, 10],
        };
        frame.write(&path, window).unwrap();
        let back = reyes_deep_exr::read(&path, 100).unwrap();
        assert_eq!(back.window, window);
        assert_eq!(back.counts, [0, 1, 1, 0, 0, 0, 0, 2, 1, 0]);
        let z: Vec<f32> = back.samples.iter().map(|s| s.z).collect();
        assert_eq!(z, [20.0, 10.0, 11.0, 12.0, 13.0]);
    }

    #[test]
    fn deep_paths_are_named_so() {
        assert!(is_deep_path(Path::new("a/out.deep.exr")));
        assert!(is_deep_path(Path::new("OUT.0001.DEEP.EXR")));
        assert!(!is_deep_path(Path::new("out.exr")));
        assert!(!is_deep_path(Path::new("deep.exr")));
    }
}
