//! The sample buffer of one bucket: every sample of its region, what each one sees, and the
//! micropolygon sampler that fills it.

use glam::{Vec2, Vec3, Vec4};

use super::abuffer::{VisibleLists, OPACITY_THRESHOLD};
use super::grid::{ShadedGrid, TileBound, TILE};
use super::lanes::{self, mul_add, Block, Corners, Hits, Outlines, Samples, LANES};
use super::pattern::{Sample, SamplePattern};
use crate::math::Rect;
use wide::f32x8;

/// What to do with colour inside a micropolygon.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Interpolate the vertices' colours.
    Smooth,
    /// Use the colour of the micropolygon's first vertex.
    Constant,
}

/// The samples of one bucket's sample region and what each one sees. Positions are made from
/// the pattern with the buffer; times and lens positions only when asked for
/// ([`SampleBuffer::times_and_lenses`]), as only grids that move or pass through a lens need
/// them.
///
/// Samples are stored by strata across the whole region: row after row of strata (a pixel row
/// holds `ny` of them), each row the strata of every pixel left to right (`nx` per pixel). The
/// samples that can fall in a raster rectangle are then those of the strata it overlaps, one
/// contiguous run per stratum row, which the still sampler tests [`LANES`] at a time; a
/// pixel's samples are `ny` runs of `nx` ([`SampleBuffer::pixel_runs`]).
#[derive(Debug)]
pub struct SampleBuffer<'p> {
    /// Where the samples' coordinates come from.
    pub(super) pattern: &'p SamplePattern,
    /// First pixel column of the region (may be left of the image).
    pub(super) x0: i32,
    /// First pixel row of the region (may be above the image).
    pub(super) y0: i32,
    /// Region width in pixels.
    pub(super) width: usize,
    /// Region height in pixels.
    pub(super) height: usize,
    /// Strata per pixel in x and y.
    pub(super) strata: [usize; 2],
    /// Samples per pixel.
    pub(super) spp: usize,
    /// Strata per row of the region: `width · nx`.
    pub(super) columns: usize,
    /// Raster x of every sample.
    pub(super) x: Vec<f32>,
    /// Raster y of every sample.
    pub(super) y: Vec<f32>,
    /// Every sample's index in its pixel's pattern, from which its time and lens position are
    /// made.
    points: Vec<u16>,
    /// Depth past which the sample sees nothing: its nearest opaque hit, or where the
    /// transparent points in front reach the opacity threshold (infinity when neither).
    /// Transparent points never move it otherwise, so it is what occlusion culling may read.
    pub(super) depth: Vec<f32>,
    /// What the nearest opaque hit carries, laid out for the film: radiance (r, g, b),
    /// coverage (1), up to three AOV values, and a constant 1 (so weighting a sample's values
    /// also sums its weight). Once composited ([`SampleBuffer::composite`]), what the sample's
    /// transparent points and that hit make together. Where `depth` is infinite (nothing
    /// seen) a sample's values are `missed` over a background that is not black, and over a
    /// black one whatever an earlier bucket left: the film weighs a missed sample's values
    /// only when the background is not black (`film::resolve`) and every other reader goes
    /// through [`SampleBuffer::value`], so a bucket over black fills no 32 bytes per sample it
    /// may never hit.
    pub(super) values: Vec<[Vec4; 2]>,
    /// The transparent points in front of each sample's depth (`None` until the first one).
    pub(super) lists: Option<VisibleLists>,
    /// AOV values per sample in `values` (0 to 3).
    pub(super) aov_stride: usize,
    /// Accumulated opacity at which a sample counts as opaque (RenderMan's `othreshold`;
    /// [`OPACITY_THRESHOLD`] unless [`SampleBuffer::set_opacity_threshold`] says otherwise).
    pub(super) opacity_threshold: f32,
    /// What a sample that hits nothing sees.
    pub(super) background: Vec3,
    /// What a sample that hits nothing carries, laid out as `values`: the background with
    /// coverage 0, AOVs 0 and the constant 1.
    missed: [Vec4; 2],
    /// Which of a still grid's blocks of micropolygons reach the region, for the grid being
    /// sampled (see [`SampleBuffer::insert_grid`]).
    live_tiles: Vec<bool>,
    /// Nearest depth seen (hither).
    pub(super) near: f32,
    /// Farthest depth seen (yon).
    pub(super) far: f32,
}

/// A sample buffer's arrays kept between buckets on the thread (as the lists' storage is, see
/// `abuffer.rs`), so a bucket neither allocates them nor clears what it overwrites anyway.
#[derive(Debug, Default)]
pub(super) struct Storage {
    x: Vec<f32>,
    y: Vec<f32>,
    points: Vec<u16>,
    depth: Vec<f32>,
    values: Vec<[Vec4; 2]>,
}

thread_local! {
    /// The thread's sample storage between buckets.
    static STORAGE: std::cell::Cell<Storage> = std::cell::Cell::new(Storage::default());
}

impl Storage {
    /// The thread's kept storage (empty the first time).
    fn take() -> Storage {
        STORAGE.with(std::cell::Cell::take)
    }

    /// The arrays of `buf`, handed back to the thread for its next bucket.
    pub(super) fn give_back(buf: &mut SampleBuffer) {
        let storage = Storage {
            x: std::mem::take(&mut buf.x),
            y: std::mem::take(&mut buf.y),
            points: std::mem::take(&mut buf.points),
            depth: std::mem::take(&mut buf.depth),
            values: std::mem::take(&mut buf.values),
        };
        STORAGE.with(|kept| kept.set(storage));
    }
}

/// One stratum row of a pixel's samples (see [`SampleBuffer::pixel_runs`]): what the pixel
/// filter reads of them.
#[derive(Debug, Clone, Copy)]
pub struct SampleRun<'a> {
    /// The buffer index of the run's first sample (the others follow it).
    pub first: usize,
    /// Raster x of each sample.
    pub x: &'a [f32],
    /// Raster y of each sample.
    pub y: &'a [f32],
    /// What each sample carries, laid out for the film (radiance and coverage, then AOVs and
    /// a constant 1); for a sample that saw nothing, only over a background that is not black
    /// (see [`SampleBuffer::value`]).
    pub values: &'a [[Vec4; 2]],
    /// Each sample's depth (infinity where nothing was hit).
    pub depth: &'a [f32],
}

/// A micropolygon's values at its corners, channel by channel (radiance r, g, b, then up to
/// three AOV values): each channel's value at corner a, then its differences b − a, c − a and
/// d − a, each in every lane; made at a micropolygon's first block of opaque hits for all the
/// blocks that interpolate them (see [`SampleBuffer::keep_opaque_run`]).
pub(super) type CornerValues = [[f32x8; 4]; 6];

/// A lane's record ([`SampleBuffer::opaque_records`]) as a sample's values: radiance and
/// coverage, then the AOVs and the constant 1.
#[inline(always)]
fn record_values(record: &f32x8) -> [Vec4; 2] {
    let record = record.as_array_ref();
    [
        Vec4::from_slice(&record[..4]),
        Vec4::from_slice(&record[4..]),
    ]
}

/// How far below its corners' nearest depth a micropolygon's interpolated depth may round,
/// relative to the sum of the magnitudes of its corners' nearest and farthest depths: four
/// times the rounding of the block test's barycentrics and fused depth interpolation (about
/// 2^-20), see [`SampleBuffer::hidden_under`].
const HIDDEN_MARGIN: f32 = 1.0 / (1 << 18) as f32;

/// A still micropolygon as its hits are kept: the grid vertices of its corners (a, b, c, d),
/// whether its grid's hits are kept as they are found (opaque, no alpha test), and the vertex
/// whose values it carries under constant interpolation.
#[derive(Debug, Clone, Copy)]
struct Quad {
    /// Grid vertices a, b, c, d.
    corners: [usize; 4],
    /// Whether hits are opaque without an alpha test.
    opaque: bool,
    /// Corner a under constant interpolation, else `None`.
    flat: Option<usize>,
}

/// Counts from sampling one grid.
#[derive(Debug, Default, Clone, Copy)]
pub struct SampleCounts {
    /// Micropolygons that touched the region.
    pub micropolygons: u64,
    /// Point-in-micropolygon tests.
    pub tests: u64,
}

impl<'p> SampleBuffer<'p> {
    /// The samples of the pixels `x0..x0+width`, `y0..y0+height`, taken from `pattern`; missed
    /// samples see `background`; hits are kept between depths `near` and `far`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        x0: i32,
        y0: i32,
        width: usize,
        height: usize,
        pattern: &'p SamplePattern,
        background: Vec3,
        aov_stride: usize,
        near: f32,
        far: f32,
    ) -> SampleBuffer<'p> {
        assert!(aov_stride <= 3, "a sample carries at most three AOV values");
        let [nx, ny] = pattern.strata().map(|n| n as usize);
        let spp = pattern.samples_per_pixel();
        let n = width * height * spp;
        let columns = width * nx;
        let mut storage = Storage::take();
        let (mut xs, mut ys, mut points) = (storage.x, storage.y, storage.points);
        // Every slot is written below (each stratum of each pixel once), so kept storage of
        // the same size is not cleared first.
        xs.resize(n, 0.0);
        ys.resize(n, 0.0);
        points.resize(n, 0);
        storage.depth.clear();
        storage.depth.resize(n, f32::INFINITY);
        // Over black, values are read only where a hit made the depth finite, which writes
        // them too (see the `values` field).
        let missed = [background.extend(0.0), Vec4::W];
        if background != Vec3::ZERO {
            storage.values.clear();
        }
        storage.values.resize(n, missed);
        // A pixel's samples lie in a window of its stratum rows: from its first sample to its
        // last, `columns` apart. Cut to that window, the three arrays take one check per sample.
        let window = (ny - 1) * columns + nx;
        // A window's slots are sample indices in the region, which fit in `u32` (as the
        // moving sampler's indices do).
        let slot_columns = columns as u32;
        for py in 0..height {
            for px in 0..width {
                let (x, y) = (x0 + px as i32, y0 + py as i32);
                let first = py * ny * columns + px * nx;
                let (wx, wy) = (&mut xs[first..][..window], &mut ys[first..][..window]);
                let wp = &mut points[first..][..window];
                // Each sample straight to its place in the region's rows of strata.
                pattern.positions(x, y, slot_columns, |at, p, point| {
                    (wx[at], wy[at], wp[at]) = (p.x, p.y, point);
                });
            }
        }
        SampleBuffer {
            x0,
            y0,
            width,
            height,
            strata: [nx, ny],
            spp,
            columns,
            x: xs,
            y: ys,
            points,
            pattern,
            depth: storage.depth,
            values: storage.values,
            lists: None,
            aov_stride,
            opacity_threshold: OPACITY_THRESHOLD,
            background,
            missed,
            live_tiles: Vec::new(),
            near,
            far,
        }
    }

    /// Sample `s` with its time and lens position (its position as a raster position).
    pub fn sample(&self, s: usize) -> Sample {
        let [nx, ny] = self.strata;
        let (row, column) = (s / self.columns, s % self.columns);
        let (px, py) = (column / nx, row / ny);
        let mut samples = Vec::with_capacity(self.spp);
        self.pattern
            .pixel(self.x0 + px as i32, self.y0 + py as i32, &mut samples);
        samples[(row % ny) * nx + column % nx]
    }

    /// The buffer index of the first sample of stratum row `sy` of the region's pixel
    /// (`px`, `py`) (counted from the region's corner); the row's `nx` samples follow it.
    #[inline]
    fn run_start(&self, px: usize, py: usize, sy: usize) -> usize {
        let [nx, ny] = self.strata;
        (py * ny + sy) * self.columns + px * nx
    }

    /// Every sample's time and lens position (0 unless `lens`), in buffer order, from the
    /// pattern.
    pub(super) fn times_and_lenses(&self, lens: bool) -> Vec<(f32, Vec2)> {
        let [nx, ny] = self.strata;
        let mut out = vec![(0.0, Vec2::ZERO); self.x.len()];
        let (mut points, mut made) = (Vec::with_capacity(self.spp), Vec::with_capacity(self.spp));
        for py in 0..self.height {
            for px in 0..self.width {
                let runs = (0..ny).map(|sy| self.run_start(px, py, sy));
                points.clear();
                for at in runs.clone() {
                    points.extend_from_slice(&self.points[at..at + nx]);
                }
                made.clear();
                let (x, y) = (self.x0 + px as i32, self.y0 + py as i32);
                self.pattern
                    .times_and_lenses(x, y, &points, lens, &mut made);
                for (at, made) in runs.zip(made.chunks_exact(nx)) {
                    out[at..at + nx].copy_from_slice(made);
                }
            }
        }
        out
    }

    /// Every sample's time, in buffer order, the same as [`SampleBuffer::times_and_lenses`]
    /// makes them and cheaper: several at once, straight into place (what the moving sampler
    /// needs through a pinhole).
    pub(super) fn times(&self) -> Vec<f32> {
        let [nx, ny] = self.strata;
        let mut out = vec![0.0; self.x.len()];
        // Pixel row by pixel row: a pixel's stratum rows are `columns` apart in each.
        let rows = self.points.chunks_exact(ny * self.columns);
        for (py, (points, out)) in rows
            .zip(out.chunks_exact_mut(ny * self.columns))
            .enumerate()
        {
            for px in 0..self.width {
                let runs = points
                    .chunks_exact(self.columns)
                    .map(|row| &row[px * nx..][..nx]);
                let outs = out
                    .chunks_exact_mut(self.columns)
                    .map(|row| &mut row[px * nx..][..nx]);
                let (x, y) = (self.x0 + px as i32, self.y0 + py as i32);
                self.pattern.times(x, y, runs.zip(outs));
            }
        }
        out
    }

    /// The samples of pixel (`x`, `y`) (raster coordinates, inside the region), stratum row by
    /// stratum row: their raster positions, what they carry, laid out for the film (see the
    /// `values` field), and their depths (infinity where nothing was hit). What the pixel
    /// filter reads.
    #[inline]
    pub fn pixel_runs(&self, x: i32, y: i32) -> impl Iterator<Item = SampleRun<'_>> + Clone {
        let (px, py) = ((x - self.x0) as usize, (y - self.y0) as usize);
        let nx = self.strata[0];
        (0..self.strata[1]).map(move |sy| {
            let first = self.run_start(px, py, sy);
            let run = first..first + nx;
            SampleRun {
                first,
                x: &self.x[run.clone()],
                y: &self.y[run.clone()],
                values: &self.values[run.clone()],
                depth: &self.depth[run],
            }
        })
    }

    /// What a sample that hits nothing sees.
    pub fn background(&self) -> Vec3 {
        self.background
    }

    /// AOV values each sample carries (0 to 3).
    pub fn aov_stride(&self) -> usize {
        self.aov_stride
    }

    /// Radiance seen by sample `s`.
    pub fn color(&self, s: usize) -> Vec3 {
        self.value(s)[0].truncate()
    }

    /// What sample `s` carries (laid out as `values`): its values if it saw something, else
    /// what a missed sample carries (the background).
    #[inline(always)]
    pub fn value(&self, s: usize) -> [Vec4; 2] {
        if self.depth[s] == f32::INFINITY {
            self.missed
        } else {
            self.values[s]
        }
    }

    /// The raster rectangle the region's samples lie in.
    pub fn region(&self) -> Rect {
        Rect {
            min: Vec2::new(self.x0 as f32, self.y0 as f32),
            max: Vec2::new(
                (self.x0 + self.width as i32) as f32,
                (self.y0 + self.height as i32) as f32,
            ),
        }
    }

    /// The range of stratum columns (or rows) a raster interval overlaps, clamped to the region
    /// (empty when `.0 > .1`); widened by a thousandth of a stratum against rounding at stratum
    /// edges.
    #[inline]
    fn strata_range(lo: f32, hi: f32, origin: i32, n: usize, pixels: usize) -> (usize, usize) {
        let k = n as f32;
        let a = ((lo - origin as f32) * k - 1e-3).floor().max(0.0);
        let b = ((hi - origin as f32) * k + 1e-3)
            .floor()
            .min((pixels * n) as f32 - 1.0);
        if b < a {
            return (1, 0);
        }
        // Both in 0..pixels · n now, so through `i32`, which converts in fewer instructions.
        (a as i32 as usize, b as i32 as usize)
    }

    /// Whether every sample in the pixels under `bound` already sees something no farther than
    /// `depth`: then nothing at `depth` or beyond there can change the image.
    pub fn occludes(&self, bound: &Rect, depth: f32) -> bool {
        let region = self.region();
        if !bound.overlaps(&region) {
            return true;
        }
        let px0 = ((bound.min.x.floor() as i32).max(self.x0) - self.x0) as usize;
        let py0 = ((bound.min.y.floor() as i32).max(self.y0) - self.y0) as usize;
        // Saturating: a bound far past the region (2^31 px) must not overflow a negative origin.
        let px1 =
            ((bound.max.x.floor() as i32).saturating_sub(self.x0) as usize).min(self.width - 1);
        let py1 =
            ((bound.max.y.floor() as i32).saturating_sub(self.y0) as usize).min(self.height - 1);
        let ny = self.strata[1];
        (py0 * ny..(py1 + 1) * ny).all(|row| {
            let first = self.run_start(px0, 0, 0) + row * self.columns;
            let last = self.run_start(px1 + 1, 0, 0) + row * self.columns;
            // Chunk by chunk without a branch inside one, so each chunk's test vectorises.
            self.depth[first..last]
                .chunks(4 * LANES)
                .all(|chunk| chunk.iter().fold(true, |all, &z| all & (z <= depth)))
        })
    }

    /// Samples every micropolygon of `grid`, keeping the nearest hit per sample: each one
    /// against the samples of the strata its raster bound overlaps, a stratum row's run
    /// [`LANES`] at a time.
    pub fn insert_grid(&mut self, grid: &ShadedGrid, interpolation: Interpolation) -> SampleCounts {
        let mut counts = SampleCounts::default();
        let region = self.region();
        if !grid.bound.overlaps(&region) {
            return counts;
        }
        let w = grid.nu + 1;
        let [nx, ny] = self.strata;
        let r = grid.still_raster();
        // Hits on an opaque grid without an alpha test are kept as they are found.
        let opaque = !grid.transparent && grid.cutoff.is_none();
        // The blocks of micropolygons that may reach the region, visited row by row as before
        // (the order decides which of two equally near hits a sample keeps).
        let (near, far) = (self.near, self.far);
        let reaches = |t: &TileBound| t.rect.overlaps(&region) && t.far >= near && t.near <= far;
        // Kept in the buffer between grids, so a grid's visit allocates nothing.
        let mut live = std::mem::take(&mut self.live_tiles);
        live.clear();
        live.extend(grid.tiles.iter().map(reaches));
        let blocks_per_row = grid.nu.div_ceil(TILE);
        // A micropolygon's tested blocks with hits, kept once all are tested (made once per
        // grid: a micropolygon rarely has more).
        let mut tested = [(0, Hits::NONE); 16];
        for j in 0..grid.nv {
            let row_blocks = &live[(j / TILE) * blocks_per_row..][..blocks_per_row];
            let columns = row_blocks
                .iter()
                .enumerate()
                .filter(|&(_, &live)| live)
                .flat_map(|(b, _)| b * TILE..((b + 1) * TILE).min(grid.nu));
            for i in columns {
                if grid.culled.get(j * grid.nu + i) == Some(&true) {
                    continue;
                }
                let a = j * w + i;
                let (b, c, d) = (a + 1, a + w, a + w + 1);
                if let Some(cutoff) = grid.cutoff {
                    let o = &grid.opacity;
                    if [a, b, c, d].iter().all(|&k| mean(o[k]) < cutoff) {
                        continue;
                    }
                }
                let lo = r[a].min(r[b]).min(r[c]).min(r[d]);
                let hi = r[a].max(r[b]).max(r[c]).max(r[d]);
                if hi.x < region.min.x
                    || lo.x > region.max.x
                    || hi.y < region.min.y
                    || lo.y > region.max.y
                    || hi.z < self.near
                    || lo.z > self.far
                {
                    continue;
                }
                let (cx0, cx1) = Self::strata_range(lo.x, hi.x, self.x0, nx, self.width);
                let (cy0, cy1) = Self::strata_range(lo.y, hi.y, self.y0, ny, self.height);
                if cx0 > cx1 || cy0 > cy1 {
                    continue;
                }
                counts.micropolygons += 1;
                if self.hidden_under((cx0, cx1), (cy0, cy1), lo.z, hi.z) {
                    continue;
                }
                counts.tests += ((cy1 - cy0 + 1) * (cx1 - cx0 + 1)) as u64;
                let outline = Outlines::<1>::new(&Corners::splat([r[a], r[b], r[c], r[d]]));
                let quad = Quad {
                    corners: [a, b, c, d],
                    opaque,
                    flat: (interpolation == Interpolation::Constant).then_some(a),
                };
                // Made at the first block of hits (many micropolygons have none: hidden).
                let mut corners = None;
                // Every block is tested before any of its hits is kept: a micropolygon's blocks
                // hold disjoint samples, so a hit kept cannot change another block's test, and
                // the tests, free of branches on one another's results, overlap. Only blocks
                // with hits are kept (the count moves without a branch).
                let mut found = 0;
                for cy in cy0..=cy1 {
                    let row = cy * self.columns;
                    let (mut start, end) = (row + cx0, row + cx1 + 1);
                    while start < end {
                        if found == tested.len() {
                            self.keep_tested(grid, &tested, quad, &mut corners);
                            found = 0;
                        }
                        let hits = self.cover_run(start, (end - start).min(LANES), &outline);
                        tested[found] = (start, hits);
                        found += usize::from(hits.mask != 0);
                        start += LANES;
                    }
                }
                self.keep_tested(grid, &tested[..found], quad, &mut corners);
            }
        }
        self.live_tiles = live;
        counts
    }

    /// Keeps the hits of the blocks `tested` (each block's first sample, a run of strata, and
    /// what its test found) on the still micropolygon `quad` of `grid`; `corners` are its
    /// corner values, made here at its first block of hits on an opaque grid.
    #[inline(always)]
    fn keep_tested(
        &mut self,
        grid: &ShadedGrid,
        tested: &[(usize, Hits)],
        quad: Quad,
        corners: &mut Option<CornerValues>,
    ) {
        let [a, b, c, d] = quad.corners;
        for (start, hits) in tested {
            let start = *start;
            if quad.opaque {
                let corners =
                    corners.get_or_insert_with(|| self.corner_values(grid, quad.corners, false));
                self.keep_opaque_block(start, hits, corners, quad.flat.is_some());
            } else {
                let triangles = [[a, b, d], [a, d, c]];
                self.keep_hits_at(grid, |l| start + l, hits, &triangles, quad.flat, 0);
            }
        }
    }

    /// Whether every sample of the strata columns `cx` and rows `cy` (inclusive ranges) already
    /// sees something no farther than any point of a micropolygon whose corners' depths lie in
    /// `lo..=hi`: then the micropolygon hides nowhere there and its samples need no test (the
    /// test would find each one hidden). Its interpolated depths may fall below `lo` by
    /// rounding (a few units in the last place of the corners' largest depth), so the
    /// comparison is made that much nearer, and the image is the same as testing every
    /// sample. Sample by sample, stopping at the first that sees farther (for a micropolygon in
    /// front, usually the first).
    #[inline(always)]
    fn hidden_under(&self, cx: (usize, usize), cy: (usize, usize), lo: f32, hi: f32) -> bool {
        let nearest = lo - (lo.abs() + hi.abs()) * HIDDEN_MARGIN;
        let depths = |row: usize| &self.depth[row * self.columns..][cx.0..=cx.1];
        (cy.0..=cy.1).all(|row| depths(row).iter().all(|&z| z <= nearest))
    }

    /// Tests the `len` samples from buffer index `start` (at most [`LANES`], one stratum row's
    /// run) against the still micropolygon `outline`.
    #[inline(always)]
    fn cover_run(&self, start: usize, len: usize, outline: &Outlines<1>) -> Hits {
        // A whole block is read even past the run (the lanes past `len` are never hits) where
        // the buffer has it; only its very end needs a partial copy. The three arrays cut to
        // one length, so that one comparison checks all three reads.
        let n = self.depth.len();
        let (x, y, depth) = (&self.x[..n], &self.y[..n], &self.depth[..n]);
        let lanes = |v: &[f32]| -> [f32; LANES] {
            if start + LANES <= n {
                v[start..start + LANES]
                    .try_into()
                    .expect("a block of LANES values")
            } else {
                std::array::from_fn(|l| v.get(start + l).copied().unwrap_or(0.0))
            }
        };
        let (x, y, depth) = (lanes(x), lanes(y), lanes(depth));
        let samples = Samples {
            x: &x,
            y: &y,
            depth: &depth,
            len,
        };
        lanes::cover_samples(&samples, self.near, self.far, outline)
    }

    /// [`SampleBuffer::keep_opaque_run`] for the block of samples from buffer index `start`
    /// (a still micropolygon's run): where no sample has a list and the block is wholly in the
    /// buffer, its depths and records are cut out once and only the stores are made hit by
    /// hit, with no check per hit.
    #[inline(always)]
    fn keep_opaque_block(&mut self, start: usize, hits: &Hits, corners: &CornerValues, flat: bool) {
        let in_buffer = start + LANES <= self.depth.len() && start + LANES <= self.values.len();
        if self.lists.is_some() || !in_buffer {
            self.keep_opaque_run(|l| start + l, hits, corners, flat);
            return;
        }
        let records = self.opaque_records(hits, corners, flat);
        let z = hits.z.as_array_ref();
        let depth = &mut self.depth[start..start + LANES];
        let values = &mut self.values[start..start + LANES];
        let mut mask = hits.mask;
        while mask != 0 {
            // Masked to a lane index, so the stores need no check.
            let l = mask.trailing_zeros() as usize & (LANES - 1);
            mask &= mask - 1;
            depth[l] = z[l];
            values[l] = record_values(&records[l]);
        }
    }

    /// Keeps the hits `hits` found among the samples `sample` gives per lane (lane to buffer
    /// index: a run of strata from a start, or a moving block's samples) on an opaque
    /// micropolygon with no alpha test whose corners hold `corners`: as
    /// [`SampleBuffer::record`] keeps them, with colour and AOVs interpolated for the whole
    /// block at once (the four corners' values selected per lane by the triangle it hit) and
    /// only the stores made hit by hit. `flat` takes every value from corner a (constant
    /// interpolation).
    #[inline(always)]
    pub(super) fn keep_opaque_run(
        &mut self,
        sample: impl Fn(usize) -> usize,
        hits: &Hits,
        corners: &CornerValues,
        flat: bool,
    ) {
        let records = self.opaque_records(hits, corners, flat);
        let z = hits.z.as_array_ref();
        let mut mask = hits.mask;
        while mask != 0 {
            let l = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            self.keep_opaque(sample(l), z[l], record_values(&records[l]));
        }
    }

    /// The records ([`SampleBuffer::values`]) of a block's lanes on an opaque micropolygon
    /// whose corners hold `corners`, lane by lane (meaningful at its hits only): colour and
    /// AOVs interpolated for the whole block at once, the four corners' values selected per
    /// lane by the triangle it hit, as `vertex_value` and `lerp3` compute them; `flat` takes
    /// every value from corner a (constant interpolation).
    #[inline(always)]
    fn opaque_records(&self, hits: &Hits, corners: &CornerValues, flat: bool) -> [f32x8; LANES] {
        let [_, b1, b2] = hits.bary;
        // A value given at corner a and by its differences to b, c, d at each lane's point,
        // as `lerp3` computes it for triangles (a, b, d) and (a, d, c).
        let channel = |c: usize| {
            let [x0, db, dc, dd] = corners[c];
            if flat {
                return x0;
            }
            let d1 = hits.first.blend(db, dd);
            let d2 = hits.first.blend(dd, dc);
            d2.mul_add(b2, d1.mul_add(b1, x0))
        };
        let stride = self.aov_stride;
        let aov = |c: usize| {
            if c < stride {
                channel(3 + c)
            } else {
                f32x8::ZERO
            }
        };
        // Lane by lane, what `values` holds: radiance and coverage 1, AOVs and 1 (the block's
        // eight channels turned into eight samples' records at once).
        f32x8::transpose([
            channel(0),
            channel(1),
            channel(2),
            f32x8::ONE,
            aov(0),
            aov(1),
            aov(2),
            f32x8::ONE,
        ])
    }

    /// The colour and AOV values (up to three, zero past the buffer's) at the grid vertices
    /// `quad` (a, b, c, d) of the grid's side `back` names ([`ShadedGrid::side`]), channel by
    /// channel, as [`CornerValues`] holds them: what [`SampleBuffer::keep_opaque_run`]
    /// interpolates.
    #[inline(always)]
    pub(super) fn corner_values(
        &self,
        grid: &ShadedGrid,
        quad: [usize; 4],
        back: bool,
    ) -> CornerValues {
        let stride = self.aov_stride;
        let (color, aov) = grid.side(back);
        // The differences from corner a, as `lerp3` takes them.
        let from_a = |x: [f32; 4]| [x[0], x[1] - x[0], x[2] - x[0], x[3] - x[0]].map(f32x8::splat);
        // `from_fn` rather than `quad.map`, which was left a call per value.
        std::array::from_fn(|c| match c {
            0..3 => from_a(std::array::from_fn(|k| color[quad[k]][c])),
            _ if c - 3 < stride => from_a(std::array::from_fn(|k| aov[quad[k] * stride + c - 3])),
            _ => [f32x8::ZERO; 4],
        })
    }

    /// Keeps the hits a block's test found (see [`SampleBuffer::record`]); `triangles` are the
    /// grid vertices of the micropolygon's two triangles (a, b, d) and (a, d, c), in the order
    /// the test names them; the lanes set in `back` see the grid's other side
    /// ([`ShadedGrid::back_color`]).
    #[inline]
    pub(super) fn keep_hits(
        &mut self,
        grid: &ShadedGrid,
        block: &Block,
        hits: &Hits,
        triangles: &[[usize; 3]; 2],
        flat: Option<usize>,
        back: u32,
    ) {
        self.keep_hits_at(
            grid,
            |l| block.sample[l] as usize,
            hits,
            triangles,
            flat,
            back,
        );
    }

    /// [`SampleBuffer::keep_hits`] for lanes whose samples `sample` gives (lane to buffer
    /// index).
    #[inline(always)]
    fn keep_hits_at(
        &mut self,
        grid: &ShadedGrid,
        sample: impl Fn(usize) -> usize,
        hits: &Hits,
        triangles: &[[usize; 3]; 2],
        flat: Option<usize>,
        back: u32,
    ) {
        let mut mask = hits.mask;
        while mask != 0 {
            let l = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let v = &triangles[(hits.second >> l & 1) as usize];
            let bary = [0, 1, 2].map(|k| hits.bary[k].as_array_ref()[l]);
            let z = hits.z.as_array_ref()[l];
            let back = back & (1 << l) != 0;
            self.record(grid, back, sample(l), z, v, bary, flat);
        }
    }

    /// Keeps a hit at depth `z`, barycentric `bary` of the triangle of grid vertices `v` (on
    /// the grid's other side when `back`: [`ShadedGrid::side`]), if it is in front of the
    /// sample's depth: as the nearest hit when opaque, in the sample's list of visible points
    /// when transparent (see `abuffer.rs`).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record(
        &mut self,
        grid: &ShadedGrid,
        back: bool,
        s: usize,
        z: f32,
        v: &[usize; 3],
        bary: [f32; 3],
        flat: Option<usize>,
    ) {
        let lerp3 = |x0: f32, x1: f32, x2: f32| lerp3(bary, [x0, x1, x2]);
        if z < self.near || z > self.far || z >= self.depth[s] {
            return;
        }
        if let Some(cutoff) = grid.cutoff {
            let o = |k: usize| mean(grid.opacity[v[k]]);
            if lerp3(o(0), o(1), o(2)) < cutoff {
                return;
            }
        }
        if grid.transparent && self.record_transparent(grid, back, s, z, v, bary, flat) {
            return;
        }
        let (colors, aov) = grid.side(back);
        let color = vertex_value(colors, v, bary, flat);
        let extra = self.aovs_at(aov, v, bary, flat);
        self.keep_opaque(s, z, [color.extend(1.0), extra]);
    }

    /// The AOV values `aov` holds per vertex (a side's: [`ShadedGrid::side`]) at barycentric
    /// `bary` of the triangle of grid vertices `v` (or at vertex `flat`), then 1.
    #[inline(always)]
    pub(super) fn aovs_at(
        &self,
        aov: &[f32],
        v: &[usize; 3],
        bary: [f32; 3],
        flat: Option<usize>,
    ) -> Vec4 {
        let stride = self.aov_stride;
        if stride == 0 {
            return Vec4::W;
        }
        // Built from values, not lane by lane in memory (which stalled the load that follows).
        let mut values = [0.0f32; 3];
        for (c, value) in values.iter_mut().enumerate().take(stride) {
            let a = |k: usize| aov[k * stride + c];
            *value = match flat {
                Some(k) => a(k),
                None => lerp3(bary, [a(v[0]), a(v[1]), a(v[2])]),
            };
        }
        Vec4::new(values[0], values[1], values[2], 1.0)
    }

    /// Makes sample `s` see an opaque point at depth `z` carrying `values` (laid out as
    /// [`SampleRun::values`] holds them): for the film's tests, which need samples that saw
    /// something without sampling grids.
    #[cfg(test)]
    pub(crate) fn see(&mut self, s: usize, z: f32, values: [Vec4; 2]) {
        self.keep_opaque(s, z, values);
    }

    /// Makes an opaque hit at depth `z` carrying `values` (radiance and coverage 1, AOVs and 1,
    /// as [`SampleBuffer::values`] holds them) sample `s`'s nearest, which hides the points of
    /// the sample's list behind it.
    #[inline(always)]
    pub(super) fn keep_opaque(&mut self, s: usize, z: f32, values: [Vec4; 2]) {
        self.depth[s] = z;
        self.values[s] = values;
        if let Some(lists) = &mut self.lists {
            lists.cut_behind(s, z);
        }
    }
}

/// The per-vertex value `x` at barycentric `bary` of the triangle of grid vertices `v`, or at
/// vertex `flat` (constant interpolation), channel by channel as [`lerp3`].
#[inline(always)]
pub(super) fn vertex_value(
    x: &[Vec3],
    v: &[usize; 3],
    bary: [f32; 3],
    flat: Option<usize>,
) -> Vec3 {
    match flat {
        Some(k) => x[k],
        None => {
            let [p, q, r] = v.map(|k| x[k].to_array());
            Vec3::from_array(std::array::from_fn(|c| lerp3(bary, [p[c], q[c], r[c]])))
        }
    }
}

/// The value at barycentric `bary` of a triangle whose vertices hold `x`, written as a vertex
/// plus weighted differences, so a constant is reproduced exactly; the products fused with the
/// sums as the block test and the opaque blocks compute them (one rounding each).
#[inline]
pub(super) fn lerp3(bary: [f32; 3], x: [f32; 3]) -> f32 {
    let [_, b1, b2] = bary;
    mul_add(x[2] - x[0], b2, mul_add(x[1] - x[0], b1, x[0]))
}

/// The mean of an opacity's channels, what the alpha test compares.
#[inline]
pub(super) fn mean(o: Vec3) -> f32 {
    (o.x + o.y + o.z) / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hiding::GridKey;

    fn quad_grid(corners: [Vec3; 4], color: Vec3) -> ShadedGrid {
        let bound = corners
            .iter()
            .fold(Rect::EMPTY, |r, p| r.include(p.truncate()));
        ShadedGrid {
            nu: 1,
            nv: 1,
            keys: vec![GridKey {
                time: 0.0,
                raster: corners.to_vec(),
            }],
            color: vec![color; 4],
            back_color: Vec::new(),
            back_aov: Vec::new(),
            outside_winding: 0.0,
            opacity: vec![Vec3::ONE; 4],
            cutoff: None,
            transparent: false,
            object: 0,
            culled: Vec::new(),
            aov: Vec::new(),
            aov_stride: 0,
            bound,
            lens_bound: bound,
            needs_5d: false,
            tiles: crate::hiding::grid::tile_bounds(&corners, 1, 1),
            track: None,
            depth_min: corners.iter().fold(f32::INFINITY, |m, p| m.min(p.z)),
        }
    }

    /// An `nu` × `nv` grid over raster (0.3, 0.4) to (`size`, `size`), sheared and at depths
    /// between 2 and 3, each vertex with its own colour and three AOV values.
    fn mesh_grid(nu: usize, nv: usize, size: f32) -> ShadedGrid {
        let raster: Vec<Vec3> = (0..=nv)
            .flat_map(|j| {
                (0..=nu).map(move |i| {
                    let (u, v) = (i as f32 / nu as f32, j as f32 / nv as f32);
                    Vec3::new(0.3 + u * size + 0.7 * v, 0.4 + v * size, 2.0 + u * v)
                })
            })
            .collect();
        let n = raster.len();
        let mut g = quad_grid([Vec3::ZERO; 4], Vec3::ZERO);
        g.nu = nu;
        g.nv = nv;
        g.bound = raster
            .iter()
            .fold(Rect::EMPTY, |r, p| r.include(p.truncate()));
        g.lens_bound = g.bound;
        g.depth_min = 2.0;
        g.tiles = crate::hiding::grid::tile_bounds(&raster, nu, nv);
        g.color = (0..n)
            .map(|k| Vec3::new(k as f32 * 0.01, 1.0 - k as f32 * 0.007, 0.5))
            .collect();
        g.opacity = vec![Vec3::ONE; n];
        g.aov = (0..3 * n).map(|k| (k as f32 * 0.37).sin()).collect();
        g.aov_stride = 3;
        g.keys[0].raster = raster;
        g
    }

    /// The depths and values of every sample of `buf`, as bits.
    fn seen(buf: &SampleBuffer) -> Vec<[u32; 9]> {
        (0..buf.depth.len())
            .map(|s| {
                let ([a, b], z) = (buf.value(s), buf.depth[s]);
                let v = [z, a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w];
                v.map(f32::to_bits)
            })
            .collect()
    }

    #[test]
    fn opaque_blocks_keep_what_record_keeps_bit_for_bit() {
        // An opaque grid's hits are kept a block at a time; the same grid marked transparent
        // (but opaque everywhere) goes through `record` hit by hit.
        let pattern = SamplePattern::new([8, 8], 2);
        for interpolation in [Interpolation::Smooth, Interpolation::Constant] {
            let opaque = mesh_grid(7, 5, 9.0);
            let mut through_record = mesh_grid(7, 5, 9.0);
            through_record.transparent = true;
            let mut fast = SampleBuffer::new(0, 0, 11, 11, &pattern, Vec3::ZERO, 3, 0.01, 100.0);
            let mut slow = SampleBuffer::new(0, 0, 11, 11, &pattern, Vec3::ZERO, 3, 0.01, 100.0);
            fast.insert_grid(&opaque, interpolation);
            slow.insert_grid(&through_record, interpolation);
            assert!(slow.lists.is_none(), "no sample kept a transparent point");
            let (fast, slow) = (seen(&fast), seen(&slow));
            let hit = fast
                .iter()
                .filter(|v| v[0] != f32::INFINITY.to_bits())
                .count();
            assert!(hit > 4000, "{hit} samples hit");
            let colours: std::collections::HashSet<u32> = fast.iter().map(|v| v[1]).collect();
            assert!(
                colours.len() > 30,
                "{} colours: not interpolated",
                colours.len()
            );
            assert!(
                fast == slow,
                "{interpolation:?}: the block path kept other values"
            );
        }
    }

    #[test]
    fn blocks_outside_the_region_are_skipped_without_changing_a_sample() {
        // A 10 × 9 grid over 20 pixels, sampled by a region of 6 × 5 pixels inside it: its
        // blocks' bounds skip most micropolygons, and every sample sees what it saw without.
        let pattern = SamplePattern::new([4, 4], 7);
        let grid = mesh_grid(10, 9, 20.0);
        let region = Rect {
            min: Vec2::new(7.0, 9.0),
            max: Vec2::new(13.0, 14.0),
        };
        let skipped = grid
            .tiles
            .iter()
            .filter(|t| !t.rect.overlaps(&region))
            .count();
        assert!(
            skipped >= 3 && skipped < grid.tiles.len(),
            "{skipped} blocks skipped"
        );
        let mut every_block = mesh_grid(10, 9, 20.0);
        for t in &mut every_block.tiles {
            t.rect = every_block.bound;
        }
        let sample = |g: &ShadedGrid| {
            let mut buf = SampleBuffer::new(7, 9, 6, 5, &pattern, Vec3::ZERO, 3, 0.01, 100.0);
            let counts = buf.insert_grid(g, Interpolation::Smooth);
            (seen(&buf), counts.micropolygons)
        };
        let ((culled, visited), (all, _)) = (sample(&grid), sample(&every_block));
        assert!(visited > 10, "{visited} micropolygons visited");
        assert!(
            culled.iter().all(|v| v[0] != f32::INFINITY.to_bits()),
            "a sample missed"
        );
        assert!(culled == all, "skipping blocks changed what a sample sees");
    }

    /// Every sample's raster position, in buffer order.
    fn positions(buf: &SampleBuffer) -> Vec<Vec2> {
        buf.x
            .iter()
            .zip(&buf.y)
            .map(|(&x, &y)| Vec2::new(x, y))
            .collect()
    }

    fn buffer(pattern: &SamplePattern, w: usize, h: usize) -> SampleBuffer<'_> {
        SampleBuffer::new(0, 0, w, h, pattern, Vec3::ZERO, 0, 0.01, 100.0)
    }

    #[test]
    fn shared_edges_leave_no_sample_uncovered_or_covered_twice_in_depth() {
        // Two triangles of a skewed quad cover every sample inside it: no holes on the diagonal.
        let pattern = SamplePattern::new([4, 4], 0);
        let mut buf = buffer(&pattern, 8, 8);
        let g = quad_grid(
            [
                Vec3::new(0.3, 0.2, 1.0),
                Vec3::new(7.9, 0.7, 1.0),
                Vec3::new(0.1, 7.7, 1.0),
                Vec3::new(7.6, 7.95, 1.0),
            ],
            Vec3::ONE,
        );
        buf.insert_grid(&g, Interpolation::Smooth);
        let inside = |p: Vec2| {
            let e = |a: Vec3, b: Vec3| (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
            let r = g.still_raster();
            e(r[0], r[1]) > 1e-3
                && e(r[1], r[3]) > 1e-3
                && e(r[3], r[2]) > 1e-3
                && e(r[2], r[0]) > 1e-3
        };
        let mut checked = 0;
        for (s, z) in positions(&buf).into_iter().zip(&buf.depth) {
            if inside(s) {
                checked += 1;
                assert!((z - 1.0).abs() < 1e-5, "sample {s:?} missed");
            }
        }
        assert!(checked > 700);
    }

    #[test]
    fn alpha_test_and_culled_micropolygons_let_samples_through() {
        let pattern = SamplePattern::new([4, 4], 0);
        let square = [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(4.0, 0.0, 1.0),
            Vec3::new(0.0, 4.0, 1.0),
            Vec3::new(4.0, 4.0, 1.0),
        ];
        // Opacity 1 on the left edge, 0 on the right: the 0.25 cutoff is crossed at x = 3.
        let mut g = quad_grid(square, Vec3::ONE);
        g.opacity = vec![Vec3::ONE, Vec3::ZERO, Vec3::ONE, Vec3::ZERO];
        g.cutoff = Some(0.25);
        let mut buf = buffer(&pattern, 4, 4);
        buf.insert_grid(&g, Interpolation::Smooth);
        for (p, z) in positions(&buf).into_iter().zip(&buf.depth) {
            if p.x < 2.95 {
                assert_eq!(*z, 1.0, "{p} should be hit");
            } else if p.x > 3.05 {
                assert!(z.is_infinite(), "{p} should be cut away");
            }
        }
        // Without the cutoff, opacity does not change coverage yet.
        g.cutoff = None;
        let mut buf = buffer(&pattern, 4, 4);
        buf.insert_grid(&g, Interpolation::Smooth);
        assert!(buf.depth.iter().all(|&z| z == 1.0));
        // A culled micropolygon is not hit.
        g.culled = vec![true];
        let mut buf = buffer(&pattern, 4, 4);
        buf.insert_grid(&g, Interpolation::Smooth);
        assert!(buf.depth.iter().all(|z| z.is_infinite()));
    }

    #[test]
    fn samples_carry_the_pattern_time_and_lens() {
        for strata in [[2, 2], [3, 2]] {
            let pattern = SamplePattern::new(strata, 5);
            let buf = SampleBuffer::new(-3, 2, 4, 3, &pattern, Vec3::ZERO, 0, 0.01, 100.0);
            let mut want = Vec::new();
            pattern.pixel(-2, 3, &mut want); // pixel (1, 1) of the region
            for (k, want) in want.iter().enumerate() {
                let (sx, sy) = (k % strata[0] as usize, k / strata[0] as usize);
                let run = buf.pixel_runs(-2, 3).nth(sy).expect("a stratum row");
                assert_eq!(buf.sample(run.first + sx), *want, "{strata:?}, sample {k}");
                assert_eq!(Vec2::new(run.x[sx], run.y[sx]), want.position);
            }
        }
    }

    #[test]
    fn a_micropolygon_behind_every_sample_under_it_is_not_tested_and_changes_nothing() {
        // A square at depth 1 over the whole 4 × 4 region, then a grid just behind it: the
        // second grid's micropolygons are all hidden, found so without a block test, and every
        // sample keeps what the first made it see.
        let pattern = SamplePattern::new([4, 4], 3);
        let square = |z: f32, color: Vec3| {
            let corners = [[0.0, 0.0], [4.0, 0.0], [0.0, 4.0], [4.0, 4.0]];
            quad_grid(corners.map(|[x, y]| Vec3::new(x, y, z)), color)
        };
        let mut buf = buffer(&pattern, 4, 4);
        buf.insert_grid(&square(1.0, Vec3::X), Interpolation::Smooth);
        let before = seen(&buf);
        let (all_x, all_y) = ((0, 15), (0, 15));
        // Just behind: hidden everywhere. At the same depth, within rounding: tested.
        assert!(buf.hidden_under(all_x, all_y, 1.001, 1.002));
        assert!(!buf.hidden_under(all_x, all_y, 1.0, 1.0));
        assert!(!buf.hidden_under(all_x, all_y, 0.999, 1.002));
        let mut behind = mesh_grid(3, 3, 3.0);
        behind.keys[0].raster.iter_mut().for_each(|p| p.z += 0.5);
        behind.depth_min = 2.5;
        let counts = buf.insert_grid(&behind, Interpolation::Smooth);
        assert!(
            counts.micropolygons == 9 && counts.tests == 0,
            "visited, and none of its samples tested: {counts:?}"
        );
        assert!(
            seen(&buf) == before,
            "a hidden micropolygon changed a sample"
        );
        // A sample (stratum row 8, column 8: near (2.1, 2.1), under the grid) that sees
        // nothing makes the micropolygon over it tested, and seen there.
        let s = 8 * buf.columns + 8;
        buf.depth[s] = f32::INFINITY;
        assert!(!buf.hidden_under(all_x, all_y, 1.001, 1.002));
        buf.insert_grid(&behind, Interpolation::Smooth);
        assert!(buf.depth[s] > 2.4 && buf.depth[s] < 4.0, "{}", buf.depth[s]);
        let changed = seen(&buf)
            .iter()
            .zip(&before)
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(changed, 1, "only the sample that saw nothing changes");
    }

    #[test]
    fn a_missed_sample_carries_the_background_whatever_an_earlier_bucket_left() {
        // An earlier bucket on this thread hits most of its samples, and its storage is kept
        // for the next: a sample that then sees nothing still reads as the background, and
        // over a background that is not black (where the film weighs missed samples' values
        // as they are stored) its stored values are the background too.
        let pattern = SamplePattern::new([4, 4], 1);
        for background in [Vec3::ZERO, Vec3::new(0.2, 0.3, 0.4)] {
            let mut earlier = SampleBuffer::new(0, 0, 6, 6, &pattern, background, 3, 0.01, 100.0);
            earlier.insert_grid(&mesh_grid(4, 4, 5.0), Interpolation::Smooth);
            let hit = earlier.depth.iter().filter(|z| z.is_finite()).count();
            assert!(hit > 300, "{hit} samples hit");
            drop(earlier);
            let buf = SampleBuffer::new(0, 0, 6, 6, &pattern, background, 3, 0.01, 100.0);
            let missed = [background.extend(0.0), Vec4::W];
            let n = buf.depth.len();
            assert!((0..n).all(|s| buf.depth[s] == f32::INFINITY && buf.value(s) == missed));
            assert!((0..n).all(|s| buf.color(s) == background));
            let left = buf.values.iter().filter(|v| **v != missed).count();
            if background == Vec3::ZERO {
                assert!(
                    left >= hit,
                    "only {left} values left over: the test shows nothing"
                );
            } else {
                assert_eq!(left, 0, "a stored value is not the background");
            }
        }
    }

    #[test]
    fn nearest_hit_wins_and_depth_is_interpolated() {
        let pattern = SamplePattern::new([4, 4], 0);
        let mut buf = buffer(&pattern, 4, 4);
        let far = quad_grid(
            [
                Vec3::new(0.0, 0.0, 5.0),
                Vec3::new(4.0, 0.0, 5.0),
                Vec3::new(0.0, 4.0, 5.0),
                Vec3::new(4.0, 4.0, 5.0),
            ],
            Vec3::X,
        );
        let near = quad_grid(
            [
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(2.0, 0.0, 3.0),
                Vec3::new(0.0, 4.0, 1.0),
                Vec3::new(2.0, 4.0, 3.0),
            ],
            Vec3::Y,
        );
        buf.insert_grid(&near, Interpolation::Smooth);
        buf.insert_grid(&far, Interpolation::Smooth);
        let colors: Vec<Vec3> = (0..buf.depth.len()).map(|s| buf.color(s)).collect();
        for ((s, z), c) in positions(&buf).into_iter().zip(&buf.depth).zip(&colors) {
            if s.x < 2.0 {
                assert!((z - (1.0 + s.x)).abs() < 1e-4);
                assert_eq!(*c, Vec3::Y);
            } else {
                assert!((z - 5.0).abs() < 1e-5);
                assert_eq!(*c, Vec3::X);
            }
        }
    }
}
