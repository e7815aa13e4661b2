//! How the image is cut into buckets, and which buckets a raster bound touches.

use crate::math::Rect;

/// A pixel rectangle: origin and size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    /// First column.
    pub x0: i32,
    /// First row.
    pub y0: i32,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
}

/// The buckets of an image, or of a window of it (a crop window): `size`-pixel squares in
/// rows from the window's corner, each computing the samples of its pixels plus `margin`
/// pixels around them (the filter's reach). Pixel coordinates are the whole frame's, so a
/// window's pixels see the samples the whole frame's would.
#[derive(Debug, Clone, Copy)]
pub struct BucketLayout {
    /// The window's first column and row in the frame (0, 0 for the whole frame).
    pub origin: [u32; 2],
    /// Window width in pixels.
    pub width: u32,
    /// Window height in pixels.
    pub height: u32,
    /// Bucket edge in pixels.
    pub size: u32,
    /// Extra pixels of samples each side, in x and y.
    pub margin: [i32; 2],
    /// Buckets per row.
    pub columns: usize,
    /// Rows of buckets.
    pub rows: usize,
}

impl BucketLayout {
    /// The layout of a `width` × `height` image in buckets of `size` pixels.
    pub fn new(width: u32, height: u32, size: u32, margin: [i32; 2]) -> BucketLayout {
        BucketLayout::window([0, 0, width, height], size, margin)
    }

    /// The layout of the pixels `[x0, y0, x1, y1]` (x1, y1 exclusive) of a frame.
    pub fn window([x0, y0, x1, y1]: [u32; 4], size: u32, margin: [i32; 2]) -> BucketLayout {
        let size = size.max(1);
        let (width, height) = (x1.saturating_sub(x0), y1.saturating_sub(y0));
        BucketLayout {
            origin: [x0, y0],
            width,
            height,
            size,
            margin,
            columns: width.div_ceil(size) as usize,
            rows: height.div_ceil(size) as usize,
        }
    }

    /// Number of buckets.
    pub fn count(&self) -> usize {
        self.columns * self.rows
    }

    /// The pixels bucket (`bx`, `by`) outputs.
    pub fn pixels(&self, bx: usize, by: usize) -> PixelRect {
        let s = self.size as usize;
        let (x0, y0) = (bx * s, by * s);
        PixelRect {
            x0: (x0 + self.origin[0] as usize) as i32,
            y0: (y0 + self.origin[1] as usize) as i32,
            width: s.min(self.width as usize - x0),
            height: s.min(self.height as usize - y0),
        }
    }

    /// The pixels whose samples bucket (`bx`, `by`) computes.
    pub fn sample_pixels(&self, bx: usize, by: usize) -> PixelRect {
        let p = self.pixels(bx, by);
        let [mx, my] = self.margin;
        PixelRect {
            x0: p.x0 - mx,
            y0: p.y0 - my,
            width: p.width + 2 * mx as usize,
            height: p.height + 2 * my as usize,
        }
    }

    /// The raster region holding every sample of the image.
    pub fn sample_region(&self) -> Rect {
        let [mx, my] = self.margin;
        let [ox, oy] = self.origin.map(|o| o as i32);
        Rect {
            min: glam::Vec2::new((ox - mx) as f32, (oy - my) as f32),
            max: glam::Vec2::new(
                (ox + self.width as i32 + mx) as f32,
                (oy + self.height as i32 + my) as f32,
            ),
        }
    }

    /// The buckets (columns `x0..=x1`, rows `y0..=y1`) whose samples a raster bound may cover,
    /// starting no earlier than column `min_x` and row `min_y`; `None` if there are none.
    pub fn touched(&self, r: &Rect, min_x: usize, min_y: usize) -> Option<[usize; 4]> {
        if r.min.is_nan() || r.max.is_nan() {
            return None;
        }
        let s = self.size as f32;
        let [mx, my] = self.margin.map(|m| m as f32);
        let [ox, oy] = self.origin.map(|o| o as f32);
        let last = |n: usize| n as f32 - 1.0;
        let x0 = ((r.min.x - ox - mx) / s).floor().max(min_x as f32);
        let y0 = ((r.min.y - oy - my) / s).floor().max(min_y as f32);
        let x1 = ((r.max.x - ox + mx) / s).floor().min(last(self.columns));
        let y1 = ((r.max.y - oy + my) / s).floor().min(last(self.rows));
        if x0 <= x1 && y0 <= y1 {
            Some([x0 as usize, y0 as usize, x1 as usize, y1 as usize])
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn edge_buckets_are_clipped_to_the_image() {
        let l = BucketLayout::new(40, 20, 16, [1, 1]);
        assert_eq!((l.columns, l.rows), (3, 2));
        assert_eq!(
            l.pixels(2, 1),
            PixelRect {
                x0: 32,
                y0: 16,
                width: 8,
                height: 4
            }
        );
        assert_eq!(
            l.sample_pixels(0, 0),
            PixelRect {
                x0: -1,
                y0: -1,
                width: 18,
                height: 18
            }
        );
    }

    #[test]
    fn bounds_touch_the_buckets_whose_samples_they_cover() {
        let l = BucketLayout::new(64, 64, 16, [1, 1]);
        let r = |a: f32, b: f32, c: f32, d: f32| Rect {
            min: Vec2::new(a, b),
            max: Vec2::new(c, d),
        };
        assert_eq!(
            l.touched(&r(20.0, 20.0, 25.0, 25.0), 0, 0),
            Some([1, 1, 1, 1])
        );
        // Within the margin of the bucket to the left.
        assert_eq!(
            l.touched(&r(16.5, 20.0, 17.0, 21.0), 0, 0),
            Some([0, 1, 1, 1])
        );
        // Clamped to the current bucket's quadrant.
        assert_eq!(
            l.touched(&r(16.5, 20.0, 17.0, 21.0), 1, 1),
            Some([1, 1, 1, 1])
        );
        assert_eq!(l.touched(&r(-100.0, -100.0, -50.0, -50.0), 0, 0), None);
        assert_eq!(l.touched(&r(f32::NAN, 0.0, 1.0, 1.0), 0, 0), None);
        assert_eq!(
            l.touched(&r(-1e30, -1e30, 1e30, 1e30), 0, 0),
            Some([0, 0, 3, 3])
        );
    }
}
