//! Film: samples filtered into pixels, and the finished image written out.
//!
//! Interface: [`resolve`] filters a bucket's [`SampleBuffer`] into the bucket's own pixels (the
//! buffer reaches past the bucket by the filter's [`Filter::margin`], so a pixel's value does not
//! depend on the bucket it falls in); [`Frame::put`] stores the block; [`output::write`] writes
//! EXR (linear RGBA, Z and AOVs) or PNG (sRGB) by the file extension.

pub mod filter;
pub mod output;

use glam::Vec3;

pub use filter::Filter;

use crate::hiding::SampleBuffer;

/// Filtered pixels of one bucket (or a whole frame), row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Linear RGB radiance and coverage alpha.
    pub rgba: Vec<[f32; 4]>,
    /// Camera depth of the nearest surface seen by the pixel's own samples (infinity if none).
    pub depth: Vec<f32>,
    /// Filtered AOV values, `aov_stride` per pixel.
    pub aov: Vec<f32>,
    /// Values per pixel in `aov`.
    pub aov_stride: usize,
}

impl Frame {
    /// An empty (transparent black, infinitely deep) frame.
    pub fn new(width: usize, height: usize, aov_stride: usize) -> Frame {
        Frame {
            width,
            height,
            rgba: vec![[0.0; 4]; width * height],
            depth: vec![f32::INFINITY; width * height],
            aov: vec![0.0; width * height * aov_stride],
            aov_stride,
        }
    }

    /// Copies `block` into this frame with its top-left pixel at (`x0`, `y0`).
    pub fn put(&mut self, x0: usize, y0: usize, block: &Frame) {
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
    }
}

/// Filters the samples of `buf` into the pixels `x0..x0+width`, `y0..y0+height`, which must lie
/// inside `buf` shrunk by the filter's margin. Each pixel sums its samples in a fixed order, so
/// the result is the same whichever bucket computes it.
pub fn resolve(
    buf: &SampleBuffer,
    filter: &Filter,
    x0: i32,
    y0: i32,
    width: usize,
    height: usize,
) -> Frame {
    let mut out = Frame::new(width, height, buf.aov_stride);
    let [mx, my] = filter.margin();
    let stride = buf.aov_stride;
    let mut aov = vec![0.0f32; stride];
    for y in 0..height {
        for x in 0..width {
            let (px, py) = (x0 + x as i32, y0 + y as i32);
            let centre = glam::Vec2::new(px as f32 + 0.5, py as f32 + 0.5);
            let mut sum_w = 0.0f32;
            let mut color = Vec3::ZERO;
            let mut alpha = 0.0f32;
            aov.fill(0.0);
            for sy in (py - my)..=(py + my) {
                for sx in (px - mx)..=(px + mx) {
                    let bx = (sx - buf.x0) as usize;
                    let by = (sy - buf.y0) as usize;
                    let base = (by * buf.width + bx) * buf.spp;
                    for s in base..base + buf.spp {
                        let d = buf.position[s] - centre;
                        let w = filter.weight(d.x, d.y);
                        if w == 0.0 {
                            continue;
                        }
                        sum_w += w;
                        color += buf.color[s] * w;
                        if buf.depth[s].is_finite() {
                            alpha += w;
                        }
                        for (c, a) in aov.iter_mut().enumerate() {
                            *a += buf.aov[s * stride + c] * w;
                        }
                    }
                }
            }
            let own = ((py - buf.y0) as usize * buf.width + (px - buf.x0) as usize) * buf.spp;
            let depth = buf.depth[own..own + buf.spp]
                .iter()
                .fold(f32::INFINITY, |m, &z| m.min(z));
            let k = y * width + x;
            let inv = if sum_w != 0.0 { 1.0 / sum_w } else { 0.0 };
            let c = color * inv;
            out.rgba[k] = [c.x, c.y, c.z, alpha * inv];
            out.depth[k] = depth;
            for (c, a) in aov.iter().enumerate() {
                out.aov[k * stride + c] = a * inv;
            }
        }
    }
    out
}
