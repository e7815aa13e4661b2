//! Film: samples filtered into pixels, and the finished image written out.
//!
//! Interface: [`resolve`] filters a bucket's [`SampleBuffer`] into the bucket's own pixels (the
//! buffer reaches past the bucket by the filter's [`Filter::margin`], so a pixel's value does not
//! depend on the bucket it falls in); [`Image::put`] stores the block; [`output::write`] writes
//! EXR (linear RGBA, Z and AOVs) or PNG (sRGB) by the file extension. For deep output
//! (`*.deep.exr`) [`deep::resolve_deep`] filters a bucket's visible points into deep pixels,
//! kept in the frame's [`deep::DeepFrame`] until it is written.

pub mod deep;
pub mod filter;
pub mod output;

pub use filter::Filter;
use filter::{TAP_LANES, THREE_TAPS};

use glam::{Vec3, Vec4};
use wide::f32x8;

use crate::hiding::{SampleBuffer, SampleRun};

/// Filtered pixels of one bucket (or a whole frame), row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Linear RGB radiance and coverage alpha.
    pub rgba: Vec<[f32; 4]>,
    /// Camera depth of the nearest surface seen by the samples the pixel's filter weighs
    /// (infinity if none), so every pixel with coverage has a depth.
    pub depth: Vec<f32>,
    /// Filtered AOV values, `aov_stride` per pixel.
    pub aov: Vec<f32>,
    /// Values per pixel in `aov`.
    pub aov_stride: usize,
    /// Where the image's first pixel lies in the whole frame (a crop window's corner; 0, 0
    /// for a whole frame): an EXR's data window.
    pub origin: [usize; 2],
    /// The whole frame's width and height: an EXR's display window.
    pub full_size: [usize; 2],
    /// Every pixel's visible points, when a deep output asked for them (for a bucket, its
    /// own block; for a frame, all its buckets' blocks).
    pub deep: Option<deep::DeepFrame>,
}

impl Image {
    /// An empty (transparent black, infinitely deep) frame.
    pub fn new(width: usize, height: usize, aov_stride: usize) -> Image {
        Image::background(width, height, aov_stride, Vec3::ZERO)
    }

    /// A frame where nothing was hit: every pixel sees `background`, with zero coverage.
    pub fn background(width: usize, height: usize, aov_stride: usize, background: Vec3) -> Image {
        Image {
            width,
            height,
            rgba: vec![background.extend(0.0).to_array(); width * height],
            depth: vec![f32::INFINITY; width * height],
            aov: vec![0.0; width * height * aov_stride],
            aov_stride,
            origin: [0, 0],
            full_size: [width, height],
            deep: None,
        }
    }

    /// Copies `block` into this frame with its top-left pixel at (`x0`, `y0`).
    pub fn put(&mut self, x0: usize, y0: usize, block: &Image) {
        for y in 0..block.height {
            let src = y * block.width;
            let dst = (y0 + y) * self.width + x0;
            self.rgba[dst..dst + block.width].copy_from_slice(&block.rgba[src..src + block.width]);
            self.depth[dst..dst + block.width]
                .copy_from_slice(&block.depth[src..src + block.width]);
            let s = self.aov_stride;
            self.aov[dst * s..(dst + block.width) * s]
                .copy_from_slice(&block.aov[src * s..(src + block.width) * s]);
        }
        if let (Some(frame), Some(block)) = (&mut self.deep, &block.deep) {
            frame.put_frame(x0, y0, block);
        }
    }
}

/// Filters the samples of `buf` into the pixels `x0..x0+width`, `y0..y0+height`, which must lie
/// inside `buf` shrunk by the filter's margin. Every sample is splatted onto the pixels it
/// reaches, with separable weights; a pixel receives its samples in raster order whichever
/// bucket computes it, so the result does not depend on the bucket size. A pixel that no hit
/// reaches is exactly the background with zero coverage, as [`Image::background`] makes it; the
/// samples of pixels that reach only such pixels are not weighed at all (most of a frame
/// around a small subject). Over a black background a sample that saw nothing adds only its
/// weight (weights are summed apart from values): most of a motion streak's samples cost
/// little more than that.
pub fn resolve(
    buf: &SampleBuffer,
    filter: &Filter,
    x0: i32,
    y0: i32,
    width: usize,
    height: usize,
) -> Image {
    let stride = buf.aov_stride();
    let [mx, my] = filter.margin();
    let hit = |run: &SampleRun| run.depth.iter().any(|&z| z != f32::INFINITY);
    let reached = reached_by(buf, hit, [mx, my], x0, y0, width, height);
    // Per pixel of the block grown by twice the margin on every side (every pixel a sample of
    // the block's reach weighs, so a splat needs no clipping).
    let (gx, gy) = (2 * mx as usize, 2 * my as usize);
    let pitch = width + 2 * gx;
    let mut sums = Sums::new(pitch * (height + 2 * gy));
    // Samples that saw nothing carry zeros but for their weight (and the background).
    let empty_weighs_only = buf.background() == Vec3::ZERO;
    let pairs = filter.in_pairs();
    let (x1, y1) = (x0 + width as i32, y0 + height as i32);
    for spy in (y0 - my)..(y1 + my) {
        // The output rows and columns this pixel's samples reach.
        let (ty0, ty1) = ((spy - my).max(y0), (spy + my).min(y1 - 1));
        let rows = (ty1 - ty0 + 1) as usize;
        let row0 = (ty0 - y0) as usize;
        for spx in (x0 - mx)..(x1 + mx) {
            let (tx0, tx1) = ((spx - mx).max(x0), (spx + mx).min(x1 - 1));
            let cols = (tx1 - tx0 + 1) as usize;
            let col0 = (tx0 - x0) as usize;
            let reaches = (row0..row0 + rows)
                .any(|row| reached[row * width + col0..][..cols].contains(&true));
            if !reaches {
                continue;
            }
            // The pixel −margin, −margin from this one, in the grown block.
            let first =
                (spy - my - y0 + gy as i32) as usize * pitch + (spx - mx - x0 + gx as i32) as usize;
            let corner = (spx as f32, spy as f32);
            let runs = buf.pixel_runs(spx, spy);
            if pairs {
                let mut window = Window::load(&sums, pitch, first);
                for run in runs {
                    window.add(filter, &run, corner, empty_weighs_only);
                }
                window.store(&mut sums, pitch, first);
                continue;
            }
            for run in runs {
                each_sample(&run, corner, empty_weighs_only, |sx, sy, seen, z| {
                    let (wx, wy) = (filter.tap_row(sx, 0), filter.tap_row(sy, 1));
                    let targets = (&mut sums.acc[..], &mut sums.weight[..], &mut sums.depth[..]);
                    splat(targets, pitch, first, wx, wy, seen, z);
                });
            }
        }
    }
    let mut out = Image::new(width, height, stride);
    let background = buf.background().extend(0.0).to_array();
    for y in 0..height {
        let grown = (y + gy) * pitch + gx;
        for x in 0..width {
            let (t, g) = (y * width + x, grown + x);
            if sums.depth[g] == f32::INFINITY {
                // No hit reached this pixel: exactly the background, as an empty bucket gives.
                out.rgba[t] = background;
                continue;
            }
            let w = sums.weight[g];
            let inv = if w != 0.0 { 1.0 / w } else { 0.0 };
            let v = (sums.acc[g] * f32x8::splat(inv)).to_array();
            out.rgba[t].copy_from_slice(&v[..4]);
            out.aov[t * stride..(t + 1) * stride].copy_from_slice(&v[4..4 + stride]);
            out.depth[t] = sums.depth[g];
        }
    }
    out
}

/// What the pixels of a block gather from the samples they weigh: each one's weighted values
/// (radiance, coverage, AOVs; the last lane is not read), total weight and nearest depth among
/// its samples of non-zero weight.
///
/// Weights are summed apart from values, so that a sample whose values are all zeros (one that
/// saw nothing, over a black background) adds only its weight: every value's sum is what it
/// would be with it, bit for bit (a sum starts at +0, so it is never −0, and adding a zero of
/// either sign leaves it as it is), and its depth (infinite) is nobody's nearest.
struct Sums {
    acc: Vec<f32x8>,
    weight: Vec<f32>,
    depth: Vec<f32>,
}

impl Sums {
    /// Nothing gathered yet by `n` pixels.
    fn new(n: usize) -> Sums {
        Sums {
            acc: vec![f32x8::ZERO; n],
            weight: vec![0.0; n],
            depth: vec![f32::INFINITY; n],
        }
    }
}

/// The 3 × 3 pixels a sample weighs under a filter reaching one pixel either way
/// ([`Filter::in_pairs`]): the [`Sums`] of the block's pixels around one pixel of samples,
/// copied out before its samples are splatted and back after. The same sums in the same order
/// as splatting into the block, with no bounds to check or rows to step per sample.
struct Window {
    acc: [f32x8; 9],
    weight: [f32; 9],
    depth: [f32; 9],
}

impl Window {
    /// The 3 × 3 pixels of `sums` (rows `pitch` apart) from `first` on.
    #[inline(always)]
    fn load(sums: &Sums, pitch: usize, first: usize) -> Window {
        let mut window = Window {
            acc: [f32x8::ZERO; 9],
            weight: [0.0; 9],
            depth: [0.0; 9],
        };
        for r in 0..3 {
            let (row, own) = (first + r * pitch, 3 * r..3 * r + 3);
            window.acc[own.clone()].copy_from_slice(&sums.acc[row..row + 3]);
            window.weight[own.clone()].copy_from_slice(&sums.weight[row..row + 3]);
            window.depth[own].copy_from_slice(&sums.depth[row..row + 3]);
        }
        window
    }

    /// Puts the window back where [`Window::load`] took it from.
    #[inline(always)]
    fn store(&self, sums: &mut Sums, pitch: usize, first: usize) {
        for r in 0..3 {
            let (row, own) = (first + r * pitch, 3 * r..3 * r + 3);
            sums.acc[row..row + 3].copy_from_slice(&self.acc[own.clone()]);
            sums.weight[row..row + 3].copy_from_slice(&self.weight[own.clone()]);
            sums.depth[row..row + 3].copy_from_slice(&self.depth[own]);
        }
    }

    /// Splats the samples of `run` (in the pixel whose corner is `corner`) in order, each onto
    /// its pair of taps along x and y (2 × 2 pixels) or its rows of three: its weight, and its
    /// values if it saw something (always unless `empty_weighs_only`).
    #[inline(always)]
    fn add(
        &mut self,
        filter: &Filter,
        run: &SampleRun,
        corner: (f32, f32),
        empty_weighs_only: bool,
    ) {
        each_sample(run, corner, empty_weighs_only, |sx, sy, seen, z| {
            let (px, py) = (filter.pair(sx, 0), filter.pair(sy, 1));
            let targets = (&mut self.acc[..], &mut self.weight[..], &mut self.depth[..]);
            if px.shift == THREE_TAPS || py.shift == THREE_TAPS {
                // Rows of three (a filter reaching one pixel either way), as arrays so the
                // loops over them unroll.
                let three = |step, axis| -> [f32; 3] {
                    let row = filter.tap_row(step, axis);
                    std::array::from_fn(|k| row[k])
                };
                splat(targets, 3, 0, &three(sx, 0), &three(sy, 1), seen, z);
                return;
            }
            // Masked to 0 or 1 (what a pair's shift is), so the window's bounds hold.
            let first = (py.shift & 1) as usize * 3 + (px.shift & 1) as usize;
            splat(targets, 3, first, &px.weights, &py.weights, seen, z);
        });
    }
}

/// Calls `visit` with each sample of `run` (in the pixel whose corner is `corner`) in order:
/// its tap steps along x and y ([`Filter::steps`], found for up to [`TAP_LANES`] samples at
/// once), its values if it saw something (always unless `empty_weighs_only`) and its depth.
#[inline(always)]
fn each_sample(
    run: &SampleRun,
    corner: (f32, f32),
    empty_weighs_only: bool,
    mut visit: impl FnMut(usize, usize, Option<f32x8>, f32),
) {
    for at in (0..run.x.len()).step_by(TAP_LANES) {
        let end = (at + TAP_LANES).min(run.x.len());
        let sx = Filter::steps(&run.x[at..end], corner.0);
        let sy = Filter::steps(&run.y[at..end], corner.1);
        let values = run.values[at..end].iter().zip(&run.depth[at..end]);
        for ((&sx, &sy), (value, &z)) in sx.iter().zip(&sy).zip(values) {
            let seen = (z != f32::INFINITY || !empty_weighs_only).then(|| lanes(value));
            visit(sx, sy, seen, z);
        }
    }
}

/// Adds a sample's weight, `wx` (along the row) times `wy` (down the column), to the pixels
/// from `first` on of `weight` (rows `pitch` apart), and, if it saw something (`seen`, its
/// values), those values so weighted to `acc`, making its depth `z` their nearest in `depth`
/// if it is; pixels of weight 0 are left alone (a tap of weight 0 adds a zero weight, which
/// changes no sum). Two taps a row (a [`filter::Pair`]) make the loops short enough to unroll,
/// with no test a pixel that mispredicts.
#[inline(always)]
fn splat(
    (acc, weight, depth): (&mut [f32x8], &mut [f32], &mut [f32]),
    pitch: usize,
    first: usize,
    wx: &[f32],
    wy: &[f32],
    seen: Option<f32x8>,
    z: f32,
) {
    for (i, &wy) in wy.iter().enumerate() {
        // A wide filter's row of weight 0 is passed over whole; the short rows of pairs and
        // threes (unrolled) cost less added than tested.
        if wy == 0.0 && wx.len() > 3 {
            continue;
        }
        let row = first + i * pitch;
        let sums = weight[row..row + wx.len()].iter_mut();
        let targets = acc[row..row + wx.len()].iter_mut();
        let depths = depth[row..row + wx.len()].iter_mut();
        for (((sum, target), nearest), &wx) in sums.zip(targets).zip(depths).zip(wx) {
            *sum += wx * wy;
            let Some(value) = seen.filter(|_| wx != 0.0 && wy != 0.0) else {
                continue;
            };
            // What `min` gives (`nearest` starts infinite and is never NaN, and a NaN `z` is
            // passed over either way) as one `minss`, stored without a branch.
            *nearest = if z < *nearest { z } else { *nearest };
            *target += value * f32x8::splat(wx * wy);
        }
    }
}

/// A sample's values (radiance and coverage, AOVs and 1) as one eight-wide vector, so weighing
/// them is one multiply and one add (lane by lane the same arithmetic as two `Vec4`s).
#[inline(always)]
fn lanes(value: &[Vec4; 2]) -> f32x8 {
    let [a, b] = value.map(|v| v.to_array());
    f32x8::new([a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]])
}

/// For each pixel of the block `x0..x0+width`, `y0..y0+height`: whether a pixel of samples within
/// its filter's `margin` has a run of samples that `seen` says saw something (for the flat
/// film, an opaque hit). Where none does, every sample the pixel's filter weighs missed and the
/// pixel is the background.
pub(super) fn reached_by(
    buf: &SampleBuffer,
    seen: impl Fn(&SampleRun) -> bool,
    [mx, my]: [i32; 2],
    x0: i32,
    y0: i32,
    width: usize,
    height: usize,
) -> Vec<bool> {
    // Whether each pixel of samples under the block and its margin saw anything, then that
    // spread over the margin along x and then y (separable, as the filter's reach is a box).
    let (sw, sh) = (width + 2 * mx as usize, height + 2 * my as usize);
    let mut hit = Vec::with_capacity(sw * sh);
    for spy in y0 - my..y0 - my + sh as i32 {
        for spx in x0 - mx..x0 - mx + sw as i32 {
            hit.push(buf.pixel_runs(spx, spy).any(|run| seen(&run)));
        }
    }
    let (mx, my) = (mx as usize, my as usize);
    let across: Vec<bool> = (0..sh)
        .flat_map(|r| (0..width).map(move |c| (r, c)))
        .map(|(r, c)| hit[r * sw + c..][..2 * mx + 1].contains(&true))
        .collect();
    (0..height)
        .flat_map(|r| (0..width).map(move |c| (r, c)))
        .map(|(r, c)| (r..=r + 2 * my).any(|k| across[k * width + c]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hiding::pattern::SamplePattern;
    use reyes_scene::{FilterKind, PixelFilter};

    /// The pixels `x0..x0+width`, `y0..y0+height` of `buf` filtered the plain way: per pixel,
    /// every sample within the filter's reach, pixel of samples by pixel in raster order and
    /// each in its run's order, weighed by its taps ([`Filter::taps`]) when neither is 0, and
    /// the sums divided by the weight; the background where no hit is weighed.
    fn plainly(buf: &SampleBuffer, filter: &Filter, x0: i32, y0: i32, w: usize, h: usize) -> Image {
        let ([mx, my], stride) = (filter.margin(), buf.aov_stride());
        let mut out = Image::new(w, h, stride);
        for (t, (py, px)) in (y0..y0 + h as i32)
            .flat_map(|py| (x0..x0 + w as i32).map(move |px| (py, px)))
            .enumerate()
        {
            let (mut sums, mut nearest) = ([0.0f32; 8], f32::INFINITY);
            for spy in py - my..=py + my {
                for spx in px - mx..=px + mx {
                    for run in buf.pixel_runs(spx, spy) {
                        for k in 0..run.x.len() {
                            let wx =
                                filter.taps(run.x[k] - spx as f32, 0)[(px - spx + mx) as usize];
                            let wy =
                                filter.taps(run.y[k] - spy as f32, 1)[(py - spy + my) as usize];
                            if wx == 0.0 || wy == 0.0 {
                                continue;
                            }
                            let v = lanes(&buf.value(run.first + k)).to_array();
                            for (sum, v) in sums.iter_mut().zip(v) {
                                *sum += v * (wx * wy);
                            }
                            nearest = nearest.min(run.depth[k]);
                        }
                    }
                }
            }
            if nearest == f32::INFINITY {
                out.rgba[t] = buf.background().extend(0.0).to_array();
                continue;
            }
            let inv = if sums[7] != 0.0 { 1.0 / sums[7] } else { 0.0 };
            let v = sums.map(|s| s * inv);
            out.rgba[t].copy_from_slice(&v[..4]);
            out.aov[t * stride..(t + 1) * stride].copy_from_slice(&v[4..4 + stride]);
            out.depth[t] = nearest;
        }
        out
    }

    /// Every value of `image` as bits (so NaNs and signed zeros compare too).
    fn bits(image: &Image) -> Vec<u32> {
        let rgba = image.rgba.iter().flatten();
        rgba.chain(&image.depth)
            .chain(&image.aov)
            .map(|v| v.to_bits())
            .collect()
    }

    #[test]
    fn samples_that_saw_nothing_weigh_as_plain_filtering_weighs_them_bit_for_bit() {
        // Pairs of taps (gaussian 2, and triangle 2, whose pairs hold zeros), rows of three
        // (blackman-harris 3) and wide rows (catmull-rom 4, negative lobes), over black and
        // over a coloured background, with about half the samples seeing something (a streak's
        // pixels) and some pixels none.
        let pattern = SamplePattern::new([8, 8], 3);
        let filters = [
            (FilterKind::Gaussian, 2.0),
            (FilterKind::Triangle, 2.0),
            (FilterKind::BlackmanHarris, 3.0),
            (FilterKind::CatmullRom, 4.0),
        ];
        for (kind, width) in filters {
            let filter = Filter::new(&PixelFilter {
                kind,
                width: [width, width],
            });
            assert_eq!(filter.in_pairs(), width < 4.0, "{kind:?}");
            let [mx, my] = filter.margin();
            for background in [Vec3::ZERO, Vec3::new(0.2, 0.1, 0.05)] {
                let (w, h) = (9, 7);
                let (bw, bh) = (w + 2 * mx as usize, h + 2 * my as usize);
                let mut buf =
                    SampleBuffer::new(-5, 11, bw, bh, &pattern, background, 2, 0.01, 100.0);
                let mut seen = 0;
                for s in 0..bw * bh * 64 {
                    let x = (s as u32).wrapping_mul(0x9e37_79b9) >> 8;
                    // The five left pixels of samples (8 of each stratum row of bw · 8) see nothing.
                    if x % 2 == 0 || s % (bw * 8) < 40 {
                        continue;
                    }
                    let f = (x % 1000) as f32 / 1000.0;
                    let values = [
                        Vec4::new(f, 1.0 - f, 0.5 * f, 1.0),
                        Vec4::new(-f, f, 0.0, 1.0),
                    ];
                    buf.see(s, 1.0 + f, values);
                    seen += 1;
                }
                assert!(seen > bw * bh * 10, "{seen} samples saw something");
                let (x0, y0) = (-5 + mx, 11 + my);
                let fast = resolve(&buf, &filter, x0, y0, w, h);
                let plain = plainly(&buf, &filter, x0, y0, w, h);
                let covered = fast.rgba.iter().filter(|p| p[3] > 0.0).count();
                assert!(covered > w * h / 2, "{kind:?}: {covered} pixels covered");
                assert!(
                    fast.depth.iter().any(|z| z.is_infinite()),
                    "{kind:?}: none empty"
                );
                assert!(
                    bits(&fast) == bits(&plain),
                    "{kind:?} over {background}: not plain filtering's values"
                );
            }
        }
    }
}
