//! The hider in five dimensions: micropolygons that move over the shutter or are seen through a
//! lens, sampled at each sample's time and lens position.
//!
//! A vertex's raster position at a sample's time is interpolated between the grid's motion keys
//! (piecewise linear over several segments); through a thin lens it moves by the lens sample (a
//! point on the unit disc) times its signed circle of confusion. To test only the samples a
//! micropolygon can reach, the shutter is cut into time intervals sized by how far the grid
//! moves (Fatahalian et al. 2009, "interval"): a micropolygon is bounded over each interval
//! (its corners at the interval's ends and at keys inside, grown by the largest circle of
//! confusion) and tested against the samples of the pixels under that bound whose time falls in
//! the interval. Samples are binned by time once per bucket ([`TimeBins`]), so those are found
//! without scanning the rest.
//!
//! Most of a moving grid's micropolygons are hidden behind nearer ones sampled before them
//! (grids come nearest first), so per square tile of pixels and time bin the farthest depth its
//! samples already see is kept ([`TimeBins`] again): a grid's time interval, or one
//! micropolygon's, whose nearest depth is no nearer than that of every tile and bin under its
//! bound is skipped before its samples are scanned. Only samples that see something nearer are
//! skipped, so the image is the same.

use glam::{Vec2, Vec3};
use wide::{f32x8, i32x8, CmpGe, CmpLe};

use super::buffer::{mean, CornerValues, Interpolation, SampleBuffer, SampleCounts};
use super::grid::{self, GridKey, ShadedGrid};
use super::lanes::{self, Block, Corners, Outlines, LANES};
use crate::camera::{thin_lens_shift, Camera, Projection};
use crate::math::Rect;

/// Most time intervals a grid's shutter is cut into (and the bins samples are sorted into).
pub const MAX_TIME_INTERVALS: usize = reyes_scene::limits::MAX_TIME_INTERVALS as usize;

/// Candidates screened at once by [`Sweep::cover_mask`] (the bits of its mask).
const MASK_CHUNK: usize = 64;

/// Candidates [`Sweep::cover_mask`] screens in one step (one AVX vector of eight). The sorted
/// arrays of [`TimeBins`] it reads hold this many entries more than there are samples, so a
/// step that starts at a sample may read past the last one.
const MASK_STEP: usize = 8;

/// Raster motion, in pixels, a micropolygon may make within one time interval: finer intervals
/// give tighter bounds but more of them to visit.
const PIXELS_PER_INTERVAL: f32 = 2.0;

/// Bits of a sample time's fraction of the shutter that [`Sorted::place_stratified`] reads: the
/// pattern's times are multiples of 2^−24, and scaling by 2^24 keeps any `f32` time in [0, 1)
/// exact, so its floor's top bits are its stratum and bin exactly.
const FRACTION_BITS: u32 = 24;

/// Pixels on a side of the square tiles whose farthest depth per time bin [`TimeBins`] keeps:
/// smaller tiles cull more tightly but cost more to look up and to keep current.
const TILE: usize = 4;

/// What the hider needs of the camera to place a sample in time and on the lens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Shutter open and close, in seconds.
    pub shutter: [f32; 2],
    /// Through a thin lens: the raster shift per unit of lens offset is
    /// `scale · (1/focus − 1/depth)`; `None` for a pinhole.
    pub lens: Option<LensShift>,
    /// Most time intervals a grid's shutter is cut into (a power of two up to
    /// [`MAX_TIME_INTERVALS`]; the options' `time_intervals`).
    pub max_intervals: usize,
}

/// A thin lens as the hider applies it (see [`Camera::coc_radius_px`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LensShift {
    /// Focal length in pixels times the aperture radius in metres.
    pub scale: f32,
    /// 1 / the focus distance.
    pub inv_focus: f32,
}

impl View {
    /// The view of `camera`, cutting shutters into at most `max_intervals` time intervals
    /// (rounded down to a power of two, at most [`MAX_TIME_INTERVALS`]).
    pub fn new(camera: &Camera, max_intervals: u32) -> View {
        let lens = match (camera.lens, camera.projection) {
            (Some(lens), Projection::Perspective { focal_px }) => Some(LensShift {
                scale: focal_px * lens.aperture_radius,
                inv_focus: 1.0 / lens.focus_distance,
            }),
            _ => None,
        };
        let most = (max_intervals as usize).clamp(1, MAX_TIME_INTERVALS);
        View {
            shutter: camera.shutter,
            lens,
            // The largest power of two not above it.
            max_intervals: 1 << most.ilog2(),
        }
    }

    /// The signed raster shift per unit of lens offset of a point at `depth`.
    #[inline]
    fn coc(&self, depth: f32) -> f32 {
        match self.lens {
            Some(l) => thin_lens_shift(l.scale, l.inv_focus, depth.max(1e-6)),
            None => 0.0,
        }
    }

    /// A grid key's time as a fraction of the shutter (0 when the shutter is closed), put on
    /// the boundary of the finest time intervals it lies a rounding error from
    /// ([`ON_BOUNDARY`]).
    fn fraction(&self, time: f32) -> f32 {
        let [open, close] = self.shutter;
        if close > open {
            on_boundary(((time - open) / (close - open)).clamp(0.0, 1.0))
        } else {
            0.0
        }
    }
}

/// How near a key's shutter fraction may be to a boundary of the finest time intervals to be
/// taken as on it. Keys placed on boundaries (a turntable's orbit, sampled in eighths or finer)
/// come out up to 6e-8 off once their times in seconds are made fractions of the shutter, and
/// a key strictly inside an interval bends it: no linear sweep, every candidate tested (the
/// 1080p turntable frame at 8×8 with 33 keys: 98 M sample tests, 41 M with keys put on it).
const ON_BOUNDARY: f32 = 1e-5;

/// `f`, or the boundary `m / MAX_TIME_INTERVALS` it is within [`ON_BOUNDARY`] of.
fn on_boundary(f: f32) -> f32 {
    let n = MAX_TIME_INTERVALS as f32;
    let boundary = (f * n).round() / n;
    if (f - boundary).abs() < ON_BOUNDARY {
        boundary
    } else {
        f
    }
}

/// A bucket's samples sorted for the hider: by which of [`MAX_TIME_INTERVALS`] equal parts of
/// the shutter their time falls in (their bin), then row by row, then column by column, so the
/// samples of one bin under a run of pixels in a row are one contiguous run, and those under
/// the same columns of the next row follow after the row's other columns (a bound nearly as
/// wide as the region covers its rows in one run). Each sorted sample keeps its buffer index,
/// position (x and y apart, eight of them screened at once), time, depth tile and (through a
/// lens) position on the unit disc, side by side for the tests that read them.
///
/// Per tile of [`TILE`] × [`TILE`] pixels and bin it also keeps the farthest depth its samples
/// see (their buffer `depth`), for the occlusion tests: a sample's depth only falls, so a value
/// computed before some hits is still a bound, only looser; the cells where hits fell are listed
/// and computed again before the next grid is sampled.
#[derive(Debug)]
pub struct TimeBins {
    /// Pixels per row of the region.
    width: usize,
    /// Pixel rows of the region.
    height: usize,
    /// The samples in order, and where each (bin, row, column)'s start.
    sorted: Sorted,
    /// Each sorted sample's lens position on the unit disc (empty for a pinhole).
    disc: Vec<Vec2>,
    /// Tiles per row of the region.
    tile_columns: usize,
    /// Per (tile row, bin, tile column) cell, the farthest depth its samples see, as of its last
    /// computation: a bound on what they see now.
    far: Vec<f32>,
    /// Per cell, whether hits may have brought its samples nearer since `far` was computed.
    stale: Vec<bool>,
    /// The cells flagged in `stale`, each once.
    stale_cells: Vec<u32>,
}

/// A bucket's samples in the order of [`TimeBins`]: where each (bin, row, column)'s run starts
/// (one more entry at the end), and each sorted sample's buffer index, position, time (the
/// three padded by [`MASK_STEP`] entries) and depth tile. Kept on the thread between buckets
/// ([`Sorted::take`]), as the sample buffer's arrays are, so a bucket neither allocates them nor
/// clears what it overwrites anyway.
#[derive(Debug, Default)]
struct Sorted {
    /// Per (bin, row, column), where its samples start (one more entry at the end).
    start: Vec<u32>,
    /// Each sorted sample's index in the sample buffer.
    index: Vec<u32>,
    /// Each sorted sample's raster x, then [`MASK_STEP`] entries of padding.
    x: Vec<f32>,
    /// Each sorted sample's raster y, then padding as `x`.
    y: Vec<f32>,
    /// Each sorted sample's time as a fraction of the shutter, then padding as `x`.
    time: Vec<f32>,
    /// Each sorted sample's depth tile: its cell in [`TimeBins`]' `far`.
    cell: Vec<u32>,
}

thread_local! {
    /// The thread's sorted arrays between buckets.
    static KEPT: std::cell::Cell<Sorted> = std::cell::Cell::new(Sorted::default());
}

impl Sorted {
    /// The thread's kept arrays (empty the first time), with `buf`'s samples sorted into them
    /// by [`Sorted::place_stratified`] where it can, else by [`Sorted::place_counted`].
    fn take(buf: &SampleBuffer, times: &[f32]) -> Sorted {
        let mut sorted = KEPT.with(std::cell::Cell::take);
        if !sorted.place_stratified(buf, times) {
            sorted.place_counted(buf, times);
        }
        sorted
    }

    /// Hands the arrays back to the thread for its next bucket.
    fn give_back(self) {
        KEPT.with(|kept| kept.set(self));
    }

    /// Sizes the arrays for `n` samples and `keys` sort keys; what they held before is left
    /// where it will be overwritten (or, past the samples, is padding that is never used).
    fn resize(&mut self, n: usize, keys: usize) {
        self.start.resize(keys + 1, 0);
        self.index.resize(n, 0);
        self.x.resize(n + MASK_STEP, 0.0);
        self.y.resize(n + MASK_STEP, 0.0);
        self.time.resize(n + MASK_STEP, 0.0);
        self.cell.resize(n, 0);
    }

    /// The samples of `buf`, whose times are `times`, placed straight from their times when
    /// `spp` is a power of two no less than the bins and each pixel's times hold exactly one
    /// sample in every `1/spp` of the shutter: every (pixel, bin) then holds `spp / bins`
    /// samples, so a sample's place follows from its pixel and the `1/spp` stratum its time is
    /// in, with nothing to count. The power-of-two nets' times are stratified so; it is
    /// checked here, not assumed: `false` when some pixel's are not (or `spp` is not such a
    /// power: 4×4 samples leave half the bins of a pixel empty).
    fn place_stratified(&mut self, buf: &SampleBuffer, times: &[f32]) -> bool {
        let (n, spp) = (buf.x.len(), buf.spp);
        if !spp.is_power_of_two()
            || !(MAX_TIME_INTERVALS..=1 << FRACTION_BITS).contains(&spp)
            || n > i32::MAX as usize
        {
            return false;
        }
        let per = spp / MAX_TIME_INTERVALS;
        self.resize(n, buf.height * MAX_TIME_INTERVALS * buf.width);
        for (k, start) in self.start.iter_mut().enumerate() {
            *start = (k * per) as u32;
        }
        // As slices, so their bounds stay in registers (not read again after each store).
        let (index, cells) = (&mut self.index[..n], &mut self.cell[..n]);
        let (x, y, time) = (&mut self.x[..n], &mut self.y[..n], &mut self.time[..n]);
        let (buf_x, buf_y) = (&buf.x[..n], &buf.y[..n]);
        // Each sample put in a slot none took before it: the slots (each below `n`) are then
        // a permutation.
        const FREE: u32 = u32::MAX;
        index.fill(FREE);
        let mut placed = true;
        stratified_slots(buf, times, |s, slot, cell| {
            placed &= index[slot] == FREE;
            index[slot] = s as u32;
            x[slot] = buf_x[s];
            y[slot] = buf_y[s];
            time[slot] = times[s];
            cells[slot] = cell;
        });
        placed
    }

    /// The samples of `buf`, whose times are `times`, by a counting sort on (bin, row, column):
    /// for any pattern.
    fn place_counted(&mut self, buf: &SampleBuffer, times: &[f32]) {
        let n = buf.x.len();
        let (width, height) = (buf.width, buf.height);
        let keys = height * MAX_TIME_INTERVALS * width;
        let [nx, ny] = buf.strata;
        let tile_columns = width.div_ceil(TILE);
        self.resize(n, keys);
        // Each sample's key and depth tile, walking the buffer stratum row by row and each row
        // pixel by pixel (no division per sample). Each key is counted two entries on, so that
        // after the running sum `start[k + 1]` is where key k's samples go, and placing them
        // moves it to where key k + 1's begin: `start[..=keys]` is then the sorted runs'
        // starts, with no copy of the counts to place by.
        let start = &mut self.start;
        start.clear();
        start.resize(keys + 2, 0);
        let (mut key, mut cell) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for (r, row) in times.chunks_exact(buf.columns).enumerate() {
            let py = r / ny;
            for (column, run) in row.chunks_exact(nx).enumerate() {
                for &t in run {
                    let bin = ((t * MAX_TIME_INTERVALS as f32) as u32)
                        .min(MAX_TIME_INTERVALS as u32 - 1) as usize;
                    key.push(((bin * height + py) * width + column) as u32);
                    let tile = (py / TILE * MAX_TIME_INTERVALS + bin) * tile_columns;
                    cell.push((tile + column / TILE) as u32);
                }
            }
        }
        for &k in &key {
            start[k as usize + 2] += 1;
        }
        for k in 2..keys + 2 {
            start[k] += start[k - 1];
        }
        for (s, (&k, &cell)) in key.iter().zip(&cell).enumerate() {
            let slot = &mut start[k as usize + 1];
            let i = *slot as usize;
            *slot += 1;
            self.index[i] = s as u32;
            self.cell[i] = cell;
        }
        start.pop();
        // Each sorted sample's values gathered from the buffer's (the padding left as it is).
        let index = &self.index;
        for (out, v) in [
            (&mut self.x, &buf.x[..]),
            (&mut self.y, &buf.y),
            (&mut self.time, times),
        ] {
            for (out, &s) in out.iter_mut().zip(index) {
                *out = v[s as usize];
            }
        }
    }
}

/// Calls `visit` with each sample of `buf` (whose times are `times`; a power of two samples per
/// pixel, at least the bins), its slot in the order of [`TimeBins`] if placed by the `1/spp`
/// stratum its time is in ([`Sorted::place_stratified`]), and its depth tile (its cell in
/// [`TimeBins`]' `far`). Eight samples' slots are made at once, and a whole stratum row's are
/// stored before any is visited: read back lane by lane straight after their vector's store,
/// the first lane's load waited for the store to finish (a fifth of the bins' `perf` samples).
#[inline(always)]
fn stratified_slots(buf: &SampleBuffer, times: &[f32], mut visit: impl FnMut(usize, usize, u32)) {
    let (width, height, [nx, ny]) = (buf.width, buf.height, buf.strata);
    let tile_columns = i32x8::splat(width.div_ceil(TILE) as i32);
    let per = buf.spp / MAX_TIME_INTERVALS;
    // A time's stratum and bin are the top bits of its `FRACTION_BITS`-bit fraction: scaling
    // by a power of two is exact, then the floor (saturated, NaN to 0, kept in the shutter).
    let (to_stratum, to_bin) = (
        FRACTION_BITS - buf.spp.trailing_zeros(),
        FRACTION_BITS - MAX_TIME_INTERVALS.trailing_zeros(),
    );
    let (log_nx, log_per) = (nx.trailing_zeros(), per.trailing_zeros());
    let scale = f32x8::splat((1 << FRACTION_BITS) as f32);
    let (least, most) = (i32x8::splat(0), i32x8::splat((1 << FRACTION_BITS) - 1));
    let sub = i32x8::splat(per as i32 - 1);
    let lane = i32x8::new([0, 1, 2, 3, 4, 5, 6, 7]);
    let bin_rows = i32x8::splat((height * width) as i32);
    let tile_rows = i32x8::splat(MAX_TIME_INTERVALS as i32) * tile_columns;
    // One stratum row's slots and cells, stored a vector at a time.
    let padded = buf.columns.next_multiple_of(LANES);
    let (mut slots, mut cells) = (vec![0; padded], vec![0; padded]);
    for (r, row) in times.chunks_exact(buf.columns).enumerate() {
        let row_key = i32x8::splat((r / ny * width) as i32);
        let tile_row = i32x8::splat((r / ny / TILE) as i32) * tile_rows;
        let vectors = slots
            .chunks_exact_mut(LANES)
            .zip(cells.chunks_exact_mut(LANES));
        for (k, (chunk, (slot, cell))) in row.chunks(LANES).zip(vectors).enumerate() {
            let mut t = [0.0; LANES];
            t[..chunk.len()].copy_from_slice(chunk);
            let fraction = (f32x8::new(t) * scale).trunc_int().max(least).min(most);
            let column = (i32x8::splat((k * LANES) as i32) + lane) >> log_nx;
            let bin = fraction >> to_bin;
            let key = bin * bin_rows + row_key + column;
            slot.copy_from_slice(&((key << log_per) | ((fraction >> to_stratum) & sub)).to_array());
            let tile = tile_row + bin * tile_columns + (column >> TILE.trailing_zeros());
            cell.copy_from_slice(&tile.to_array());
        }
        let first = r * buf.columns;
        let row = slots[..buf.columns].iter().zip(&cells[..buf.columns]);
        for (l, (&slot, &cell)) in row.enumerate() {
            visit(first + l, slot as usize, cell as u32);
        }
    }
}

impl TimeBins {
    /// Sorts the samples of `buf` by row, bin and column (placed by their time strata where
    /// the pattern stratifies time finely enough, else by a counting sort); `lens` says whether
    /// their lens positions are needed.
    pub fn new(buf: &SampleBuffer, lens: bool) -> TimeBins {
        let width = buf.width;
        let times = buf.times();
        let sorted = Sorted::take(buf, &times);
        let disc = if lens {
            let lenses = buf.times_and_lenses(true);
            sorted
                .index
                .iter()
                .map(|&s| concentric_disc(lenses[s as usize].1))
                .collect()
        } else {
            Vec::new()
        };
        let tile_columns = width.div_ceil(TILE);
        let cells = buf.height.div_ceil(TILE) * MAX_TIME_INTERVALS * tile_columns;
        let mut bins = TimeBins {
            width,
            height: buf.height,
            sorted,
            disc,
            tile_columns,
            far: vec![f32::INFINITY; cells],
            stale: vec![false; cells],
            stale_cells: Vec::new(),
        };
        // Grids sampled before (still ones) may have brought samples nearer already.
        // (Whether any sample has a hit yet, as a fold over every depth: no early exit, so
        // no branch per sample.)
        let nearest = buf
            .depth
            .iter()
            .fold(f32::INFINITY, |m, &z| if z < m { z } else { m });
        if nearest < f32::INFINITY {
            bins.depths_fell();
        }
        bins
    }

    /// Sorted sample `i`'s raster position.
    #[cfg(test)]
    fn position(&self, i: usize) -> Vec2 {
        Vec2::new(self.sorted.x[i], self.sorted.y[i])
    }

    /// The cell of the tile at tile row `row`, tile column `column`, and bin `bin`.
    #[inline]
    fn cell(&self, row: usize, bin: usize, column: usize) -> usize {
        (row * MAX_TIME_INTERVALS + bin) * self.tile_columns + column
    }

    /// Notes that samples of cell `cell` may see something nearer now.
    #[inline]
    fn touch(&mut self, cell: usize) {
        touch(&mut self.stale, &mut self.stale_cells, cell);
    }

    /// Notes that any sample may see something nearer now (a grid was sampled without these
    /// bins, a still one).
    fn depths_fell(&mut self) {
        self.stale_cells.clear();
        self.stale.fill(true);
        self.stale_cells.extend(0..self.far.len() as u32);
    }

    /// Notes that the samples of `buf`'s pixels under raster bound `bound` may see something
    /// nearer now, in every bin (a still grid within `bound` was sampled without these bins):
    /// only the tiles under it are computed again, not the whole region's.
    pub fn depths_fell_under(&mut self, buf: &SampleBuffer, bound: &Rect) {
        if !bound.overlaps(&buf.region()) {
            return;
        }
        let [px0, py0, px1, py1] = buf.pixels_under(bound);
        for row in py0 / TILE..=py1 / TILE {
            for bin in 0..MAX_TIME_INTERVALS {
                let cell = self.cell(row, bin, 0);
                for c in cell + px0 / TILE..=cell + px1 / TILE {
                    self.touch(c);
                }
            }
        }
    }

    /// Computes the farthest depth again in every cell whose samples may see something nearer
    /// now; `depth` is the buffer's.
    fn refresh(&mut self, depth: &[f32], height: usize) {
        let (columns, width) = (self.tile_columns, self.width);
        for c in std::mem::take(&mut self.stale_cells) {
            let c = c as usize;
            let column = c % columns;
            let bin = c / columns % MAX_TIME_INTERVALS;
            let row = c / columns / MAX_TIME_INTERVALS;
            let (first, last) = (column * TILE, (column * TILE + TILE).min(width) - 1);
            let mut far = 0.0f32;
            for py in row * TILE..(row * TILE + TILE).min(height) {
                for &s in &self.sorted.index[self.run(py, bin, first, last)] {
                    far = far.max(depth[s as usize]);
                }
            }
            self.far[c] = far;
            self.stale[c] = false;
        }
    }

    /// Whether every sample of the region's pixels `[px0, py0, px1, py1]` (inclusive) whose
    /// time falls in bins `bins` already sees something no farther than `near` (judged by the
    /// tiles over them).
    #[inline]
    fn hidden(
        &self,
        [px0, py0, px1, py1]: [usize; 4],
        bins: std::ops::Range<usize>,
        near: f32,
    ) -> bool {
        for row in py0 / TILE..=py1 / TILE {
            for bin in bins.clone() {
                let cell = self.cell(row, bin, 0);
                if self.far[cell + px0 / TILE..=cell + px1 / TILE]
                    .iter()
                    .any(|&far| far > near)
                {
                    return false;
                }
            }
        }
        true
    }

    /// Where, in the sorted arrays, the samples of region row `row` and bin `bin` under columns
    /// `first..=last` are.
    #[inline]
    fn run(&self, row: usize, bin: usize, first: usize, last: usize) -> std::ops::Range<usize> {
        let key = (bin * self.height + row) * self.width;
        self.sorted.start[key + first] as usize..self.sorted.start[key + last + 1] as usize
    }
}

impl Drop for TimeBins {
    /// Hands the sorted arrays back to the thread for its next bucket.
    fn drop(&mut self) {
        std::mem::take(&mut self.sorted).give_back();
    }
}

/// Notes in [`TimeBins`]' `stale` and `stale_cells` that samples of cell `cell` may see
/// something nearer now ([`TimeBins::touch`]): on the two fields alone, so the sampler may
/// read the sorted samples meanwhile.
#[inline]
fn touch(stale: &mut [bool], stale_cells: &mut Vec<u32>, cell: usize) {
    if !stale[cell] {
        stale[cell] = true;
        stale_cells.push(cell as u32);
    }
}

/// [`touch`]es the cells `cells` of the lanes `hits` (bit by bit) of a block: its hits may
/// have brought their samples nearer.
#[inline]
fn touch_lanes(
    stale: &mut [bool],
    stale_cells: &mut Vec<u32>,
    mut hits: u32,
    cells: &[u32; LANES],
) {
    while hits != 0 {
        touch(
            stale,
            stale_cells,
            cells[hits.trailing_zeros() as usize] as usize,
        );
        hits &= hits - 1;
    }
}

/// The points of `points` at a micropolygon's grid vertices `corners` (a, b, c, d, where b is
/// a + 1 and d is c + 1: a vertex and the next along its row, in two rows), read as two pairs,
/// so two bounds checks where four indices took four (an array `map` here was a call per
/// micropolygon and bucket, not inlined).
#[inline(always)]
fn at_corners(points: &[Vec3], [a, b, c, d]: [usize; 4]) -> [Vec3; 4] {
    debug_assert!(b == a + 1 && d == c + 1, "corners {:?}", [a, b, c, d]);
    let (top, bottom) = (&points[a..a + 2], &points[c..c + 2]);
    [top[0], top[1], bottom[0], bottom[1]]
}

/// Shirley and Chiu's concentric map of the unit square onto the unit disc (keeps strata).
fn concentric_disc(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o == Vec2::ZERO {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, std::f32::consts::FRAC_PI_4 * (o.y / o.x))
    } else {
        (
            o.y,
            std::f32::consts::FRAC_PI_2 - std::f32::consts::FRAC_PI_4 * (o.x / o.y),
        )
    };
    r * Vec2::new(theta.cos(), theta.sin())
}

/// A moving grid's vertices over the shutter, made once per grid for every bucket that samples
/// it: the keys' times as shutter fractions, how many time intervals the shutter is cut into,
/// and every vertex's raster position at each interval boundary, so an interval's bound and a
/// sample's position inside it are a few multiply-adds.
#[derive(Debug, Clone)]
pub struct MotionTrack {
    /// The keys' times as fractions of the shutter.
    fractions: Vec<f32>,
    /// Time intervals the shutter is cut into (a power of two up to [`MAX_TIME_INTERVALS`]).
    intervals: usize,
    /// Vertices per key.
    vertices: usize,
    /// Raster position of every vertex at every interval boundary `m / intervals`, boundary
    /// after boundary.
    boundary: Vec<Vec3>,
    /// Per interval, whether a key lies strictly inside it (then positions inside it are
    /// interpolated between the keys, not the boundaries).
    kinked: Vec<bool>,
    /// Per interval, where the whole grid can be over it: what a bucket reads to skip the
    /// intervals that miss its region or are hidden there.
    spans: Vec<Reach>,
    /// Per block of [`grid::TILE`] × [`grid::TILE`] micropolygons (blocks row by row) and
    /// interval, where the block's micropolygons can be over it (`intervals` entries per
    /// block): a bucket skips the blocks and intervals that miss its region or are hidden
    /// there before bounding each micropolygon (a micropolygon crosses a bucket in a few of
    /// the intervals).
    blocks: Vec<Reach>,
    /// Blocks per row of `blocks`.
    blocks_per_row: usize,
}

impl MotionTrack {
    /// The track of a grid of `nu` × `nv` micropolygons with motion keys `keys` (time, raster
    /// positions) seen by `view`.
    pub fn new(keys: &[GridKey], nu: usize, nv: usize, view: &View) -> MotionTrack {
        let fractions: Vec<f32> = keys.iter().map(|k| view.fraction(k.time)).collect();
        let intervals = interval_count(keys, &fractions, view.max_intervals);
        let vertices = keys[0].raster.len();
        let mut boundary = Vec::with_capacity((intervals + 1) * vertices);
        for m in 0..=intervals {
            // The keys around a boundary are found once for all its vertices.
            let segment = Segment::at(&fractions, m as f32 / intervals as f32);
            boundary.extend((0..vertices).map(|k| segment.position(keys, k)));
        }
        let inside = |m: usize| {
            let (t0, t1) = (
                m as f32 / intervals as f32,
                (m + 1) as f32 / intervals as f32,
            );
            keys.iter()
                .zip(&fractions)
                .filter(move |&(_, &f)| f > t0 && f < t1)
                .map(|(key, _)| &key.raster[..])
        };
        let kinked: Vec<bool> = (0..intervals).map(|m| inside(m).next().is_some()).collect();
        // Each block's extent at each boundary (boundary after boundary), from which its
        // extent over an interval is the union of those at the interval's ends (and, in a
        // bent interval, its vertices at the keys inside).
        let (blocks_per_row, block_rows) = (nu.div_ceil(grid::TILE), nv.div_ceil(grid::TILE));
        let count = blocks_per_row * block_rows;
        let block = |b: usize| grid::block_vertices(nu, nv, b % blocks_per_row, b / blocks_per_row);
        let extent_of =
            |points: &[Vec3], b: usize| block(b).fold(Extent::EMPTY, |e, k| e.with(points[k]));
        let ends: Vec<Extent> = boundary
            .chunks_exact(vertices)
            .flat_map(|points| (0..count).map(move |b| extent_of(points, b)))
            .collect();
        let mut blocks = Vec::with_capacity(count * intervals);
        let mut whole = vec![Extent::EMPTY; intervals];
        for b in 0..count {
            for (m, whole) in whole.iter_mut().enumerate() {
                let mut extent = ends[m * count + b].union(ends[(m + 1) * count + b]);
                if kinked[m] {
                    for points in inside(m) {
                        extent = extent.union(extent_of(points, b));
                    }
                }
                *whole = whole.union(extent);
                blocks.push(extent.reach(view));
            }
        }
        MotionTrack {
            fractions,
            intervals,
            vertices,
            boundary,
            kinked,
            spans: whole.into_iter().map(|e| e.reach(view)).collect(),
            blocks,
            blocks_per_row,
        }
    }

    /// How many time intervals the shutter is cut into.
    pub fn intervals(&self) -> usize {
        self.intervals
    }

    /// Bytes held, for the memory statistics.
    pub fn bytes(&self) -> usize {
        self.boundary.len() * 12
            + self.fractions.len() * 4
            + self.kinked.len()
            + (self.spans.len() + self.blocks.len()) * std::mem::size_of::<Reach>()
    }

    /// The corners `corners` (grid vertices) at the start and the end of interval `m`.
    #[inline(always)]
    fn ends(&self, corners: [usize; 4], m: usize) -> [[Vec3; 4]; 2] {
        let v = self.vertices;
        [
            at_corners(&self.boundary[m * v..(m + 1) * v], corners),
            at_corners(&self.boundary[(m + 1) * v..(m + 2) * v], corners),
        ]
    }

    /// Where the micropolygon with grid vertices `corners`, there at the ends of interval `m`
    /// ([`MotionTrack::ends`]), can be over that interval (of a grid whose motion keys are
    /// `keys`): its corners at the interval's ends and at the keys inside it, grown by their
    /// largest circle of confusion through `view`.
    #[inline(always)]
    fn reach(
        &self,
        keys: &[GridKey],
        corners: [usize; 4],
        [start, end]: &[[Vec3; 4]; 2],
        m: usize,
        view: &View,
    ) -> Reach {
        // Straight-line code: a loop here was not unrolled.
        let mut extent = Extent::at(start[0]);
        extent.include(start[1]);
        extent.include(start[2]);
        extent.include(start[3]);
        extent.include(end[0]);
        extent.include(end[1]);
        extent.include(end[2]);
        extent.include(end[3]);
        if self.kinked[m] {
            let (t0, t1) = (
                m as f32 / self.intervals as f32,
                (m + 1) as f32 / self.intervals as f32,
            );
            for (key, &f) in keys.iter().zip(&self.fractions) {
                if f > t0 && f < t1 {
                    for p in at_corners(&key.raster, corners) {
                        extent.include(p);
                    }
                }
            }
        }
        extent.reach(view)
    }

    /// Vertex `k`'s raster position at shutter fraction `t`, inside interval `m`.
    #[inline]
    fn position(&self, keys: &[GridKey], k: usize, m: usize, t: f32) -> Vec3 {
        if self.kinked[m] {
            return position_at(keys, &self.fractions, k, t);
        }
        let a = self.boundary[m * self.vertices + k];
        let b = self.boundary[(m + 1) * self.vertices + k];
        a.lerp(b, t * self.intervals as f32 - m as f32)
    }
}

/// Where vertex `k` is on screen at shutter fraction `t`, before the lens: its keys' raster
/// positions interpolated piecewise linearly (`fractions` are the keys' times).
fn position_at(keys: &[GridKey], fractions: &[f32], k: usize, t: f32) -> Vec3 {
    Segment::at(fractions, t).position(keys, k)
}

/// Where a shutter fraction lies among a grid's motion keys: before the first or after the
/// last (that key's positions hold), or between two (interpolated by a weight), found once for
/// every vertex at that time.
#[derive(Debug, Clone, Copy)]
enum Segment {
    /// At key `k`'s positions.
    Key(usize),
    /// Between keys `k` and `k + 1`, the weight of `k + 1`.
    Between(usize, f32),
}

impl Segment {
    /// The segment of keys at shutter fractions `fractions` that holds fraction `t`.
    fn at(fractions: &[f32], t: f32) -> Segment {
        let after = fractions.partition_point(|&f| f <= t);
        if after == 0 {
            return Segment::Key(0);
        }
        if after == fractions.len() {
            return Segment::Key(after - 1);
        }
        let (f0, f1) = (fractions[after - 1], fractions[after]);
        let w = if f1 > f0 { (t - f0) / (f1 - f0) } else { 0.0 };
        Segment::Between(after - 1, w)
    }

    /// Vertex `k`'s raster position there, of a grid whose motion keys are `keys`.
    #[inline]
    fn position(self, keys: &[GridKey], k: usize) -> Vec3 {
        match self {
            Segment::Key(key) => keys[key].raster[k],
            Segment::Between(key, w) => keys[key].raster[k].lerp(keys[key + 1].raster[k], w),
        }
    }
}

/// The lanes of `hits` whose triangle (of the micropolygon with `corners` moved to each lane's
/// sample) shows the camera its inside ([`ShadedGrid::outside_winding`]): those samples see the
/// grid's other side.
fn inside_seen(grid: &ShadedGrid, corners: &Corners, hits: &lanes::Hits) -> u32 {
    let mut back = 0;
    let mut mask = hits.mask;
    while mask != 0 {
        let l = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        // Triangles (a, b, d) and (a, d, c) as corners of a, b, c, d.
        let tri = if hits.second >> l & 1 == 1 {
            [0, 3, 2]
        } else {
            [0, 1, 3]
        };
        if grid.outside_winding * corners.area(l, tri) < 0.0 {
            back |= 1 << l;
        }
    }
    back
}

/// How many time intervals a grid with `keys` (at shutter fractions `fractions`) is cut into:
/// enough that no vertex moves more than about [`PIXELS_PER_INTERVAL`] within one, a power of
/// two up to `max` (a power of two); and more, up to `max`, when that puts every key on an
/// interval's boundary. A key inside an interval bends it: there every candidate sample is
/// tested and each one's corners are found among the keys (a turntable's orbit keyed every
/// 1/32 of the shutter bent every interval of a grid cut into 16 or fewer).
fn interval_count(keys: &[GridKey], fractions: &[f32], max: usize) -> usize {
    let mut motion = 0.0f32;
    for pair in keys.windows(2) {
        let mut longest = 0.0f32;
        for (a, b) in pair[0].raster.iter().zip(&pair[1].raster) {
            longest = longest.max((b.truncate() - a.truncate()).length());
        }
        motion += longest;
    }
    let wanted = (motion / PIXELS_PER_INTERVAL).ceil().clamp(1.0, max as f32) as usize;
    let count = wanted.next_power_of_two().min(max);
    let on_boundaries = |n: usize| fractions.iter().all(|&f| (f * n as f32).fract() == 0.0);
    let mut aligned = count;
    while aligned < max && !on_boundaries(aligned) {
        aligned *= 2;
    }
    if on_boundaries(aligned) {
        aligned
    } else {
        count
    }
}

/// The least and greatest raster x, y and depth of some points, grown point by point with plain
/// comparisons: the standard `min` and `max`, which pass over NaN, cost most of a
/// micropolygon's bound per interval. A NaN coordinate is passed over here too, or (in the
/// first point) leaves the bound overlapping nothing; its micropolygon covers no sample either
/// way.
#[derive(Debug, Clone, Copy)]
struct Extent {
    low: [f32; 3],
    high: [f32; 3],
}

impl Extent {
    /// The extent of no point (it overlaps nothing).
    const EMPTY: Extent = Extent {
        low: [f32::INFINITY; 3],
        high: [f32::NEG_INFINITY; 3],
    };

    /// It grown to hold `p` (as [`Extent::include`]).
    #[inline(always)]
    fn with(mut self, p: Vec3) -> Extent {
        self.include(p);
        self
    }

    /// The extent of its points and `other`'s.
    #[inline(always)]
    fn union(self, other: Extent) -> Extent {
        let ([a, b, c], [d, e, f]) = (self.low, other.low);
        let ([g, h, i], [j, k, l]) = (self.high, other.high);
        Extent {
            low: [least(a, d), least(b, e), least(c, f)],
            high: [most(g, j), most(h, k), most(i, l)],
        }
    }

    /// The extent of `p` alone.
    #[inline(always)]
    fn at(p: Vec3) -> Extent {
        Extent {
            low: p.to_array(),
            high: p.to_array(),
        }
    }

    /// Grows it to hold `p`.
    #[inline(always)]
    fn include(&mut self, p: Vec3) {
        let [x, y, z] = self.low;
        self.low = [least(p.x, x), least(p.y, y), least(p.z, z)];
        let [x, y, z] = self.high;
        self.high = [most(p.x, x), most(p.y, y), most(p.z, z)];
    }

    /// Where its points can be seen through `view`'s lens.
    #[inline(always)]
    fn reach(self, view: &View) -> Reach {
        let [x0, y0, near] = self.low;
        let [x1, y1, far] = self.high;
        let bound = Rect {
            min: Vec2::new(x0, y0),
            max: Vec2::new(x1, y1),
        };
        Reach::grown(bound, near, far, view)
    }
}

/// The lesser of `a` and `b` by a plain comparison (`b` when `a` is NaN), cheaper than `min`.
#[inline(always)]
fn least(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// The greater of `a` and `b` by a plain comparison (`b` when `a` is NaN), cheaper than `max`.
#[inline(always)]
fn most(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// Where a micropolygon (or a whole grid) can be over one time interval.
#[derive(Debug, Clone, Copy)]
struct Reach {
    /// Its raster bound, grown by the circle of confusion.
    rect: Rect,
    /// Its nearest depth: samples already nearer cannot see it.
    near: f32,
    /// Its farthest depth.
    far: f32,
    /// The largest lens shift of its corners, in pixels.
    coc: f32,
}

impl Reach {
    /// A raster bound over depths `near` to `far`, grown by the circle of confusion.
    fn grown(bound: Rect, near: f32, far: f32, view: &View) -> Reach {
        // The circle of confusion is largest at the nearest or farthest depth.
        let coc = view.coc(near).abs().max(view.coc(far).abs());
        Reach {
            rect: bound.expanded(coc),
            near,
            far,
            coc,
        }
    }
}

/// A micropolygon moving linearly over one time interval: its corners at the start and how far
/// they travel, and per axis a bound on its extent at any fraction `f` of the interval that is
/// linear in `f` (the least start plus `f` times the least travel, and so on), so most samples
/// are rejected with a few multiply-adds before its corners are moved to their time.
struct Sweep {
    start: [Vec3; 4],
    travel: [Vec3; 4],
    /// The extent's least x and y at the interval's start and their rates, and the greatest.
    low: Vec2,
    low_rate: Vec2,
    high: Vec2,
    high_rate: Vec2,
}

impl Sweep {
    /// The sweep from corners `start` to `end`, its extent grown by `grow` pixels (the lens).
    #[inline(always)]
    fn new([start, end]: [[Vec3; 4]; 2], grow: f32) -> Sweep {
        let travel = [
            end[0] - start[0],
            end[1] - start[1],
            end[2] - start[2],
            end[3] - start[3],
        ];
        let xy = |v: &[Vec3; 4]| {
            [
                v[0].truncate(),
                v[1].truncate(),
                v[2].truncate(),
                v[3].truncate(),
            ]
        };
        let (s, d) = (xy(&start), xy(&travel));
        let fold = |v: [Vec2; 4], f: fn(Vec2, Vec2) -> Vec2| f(f(v[0], v[1]), f(v[2], v[3]));
        Sweep {
            start,
            travel,
            low: fold(s, Vec2::min) - Vec2::splat(grow),
            low_rate: fold(d, Vec2::min),
            high: fold(s, Vec2::max) + Vec2::splat(grow),
            high_rate: fold(d, Vec2::max),
        }
    }

    /// Bit `k` set for each sorted sample `chunk.start + k` of `bins` (at most [`MASK_CHUNK`]
    /// of them) that the sweep may cover, its time taken as a fraction of interval
    /// `m` of `intervals`: the same arithmetic, without a branch per sample, [`MASK_STEP`]
    /// samples at once.
    #[inline]
    fn cover_mask(
        &self,
        bins: &TimeBins,
        chunk: std::ops::Range<usize>,
        intervals: f32,
        m: f32,
    ) -> u64 {
        let (n, m) = (f32x8::splat(intervals), f32x8::splat(m));
        let lanes = |v: Vec2| [f32x8::splat(v.x), f32x8::splat(v.y)];
        let [low_x, low_y] = lanes(self.low);
        let [low_rate_x, low_rate_y] = lanes(self.low_rate);
        let [high_x, high_y] = lanes(self.high);
        let [high_rate_x, high_rate_y] = lanes(self.high_rate);
        let len = chunk.len();
        // Whole steps (the arrays' padding holds the last one's excess).
        let steps = chunk.start..chunk.start + len.next_multiple_of(MASK_STEP);
        let (time, x, y) = (
            &bins.sorted.time[steps.clone()],
            &bins.sorted.x[steps.clone()],
            &bins.sorted.y[steps],
        );
        let mut mask = 0u64;
        let lanes = time.chunks_exact(MASK_STEP).zip(x.chunks_exact(MASK_STEP));
        for (k, ((t, x), y)) in lanes.zip(y.chunks_exact(MASK_STEP)).enumerate() {
            let lanes = |v: &[f32]| f32x8::new(v.try_into().expect("a step of MASK_STEP values"));
            let (t, x, y) = (lanes(t), lanes(x), lanes(y));
            let f = t * n - m;
            let inside = x.cmp_ge(low_x + low_rate_x * f)
                & y.cmp_ge(low_y + low_rate_y * f)
                & x.cmp_le(high_x + high_rate_x * f)
                & y.cmp_le(high_y + high_rate_y * f);
            mask |= u64::from(inside.move_mask() as u32) << (k * MASK_STEP);
        }
        // The lanes past the chunk (padding, or the next run's samples) are dropped.
        mask & (u64::MAX >> (MASK_CHUNK - len))
    }

    /// The corners at fraction `f` of the interval.
    #[inline]
    fn corners_at(&self, f: f32) -> [Vec3; 4] {
        let at = |i: usize| self.start[i] + self.travel[i] * f;
        [at(0), at(1), at(2), at(3)]
    }
}

/// Columns of the region a bound may leave out and still have its rows' candidates screened
/// as one run (in the order of [`TimeBins`], the samples of the columns it leaves out lie
/// between one row's candidates and the next's): a run costs about a hundred instructions to
/// set up and visit, screening a sample about three.
const MERGE_COLUMNS: usize = 4;

/// One bin's candidates under a bound's region pixels `[x0, y0, x1, y1]` (inclusive): a run
/// per row (its samples under columns `x0..=x1`), or, where the bound leaves out at most
/// [`MERGE_COLUMNS`] of the region's columns, one span from the first row's run to the last's,
/// screened as one run, of which [`Rows::within`] keeps the rows' samples only.
struct Rows {
    /// The bin.
    bin: usize,
    /// The bound's pixels.
    pixels: [usize; 4],
    /// Whether the rows are one span.
    merged: bool,
    /// The first row not yet in a span.
    next: usize,
    /// In a merged span, the first row whose run [`Rows::within`] has not yet passed.
    marking: usize,
}

impl Rows {
    /// The rows of bin `bin` under `pixels` in a region `width` pixels wide, before their
    /// first span; `merge` says whether they may be one span.
    #[inline]
    fn new(bin: usize, pixels: [usize; 4], width: usize, merge: bool) -> Rows {
        let [x0, y0, x1, y1] = pixels;
        Rows {
            bin,
            pixels,
            merged: merge && y1 > y0 && width - (x1 - x0 + 1) <= MERGE_COLUMNS,
            next: y0,
            marking: y0,
        }
    }

    /// The next span of sorted samples (a row's run, or all the rows' when merged); `None`
    /// after the last.
    #[inline]
    fn span(&mut self, bins: &TimeBins) -> Option<std::ops::Range<usize>> {
        let [x0, _, x1, y1] = self.pixels;
        if self.next > y1 {
            return None;
        }
        let run = bins.run(self.next, self.bin, x0, x1);
        if !self.merged {
            self.next += 1;
            return Some(run);
        }
        let last = bins.run(y1, self.bin, x0, x1);
        self.next = y1 + 1;
        Some(run.start..last.end)
    }

    /// Bit `k` set for each sorted sample `chunk.start + k` (at most [`MASK_CHUNK`]) in the
    /// current span's rows' runs (all of them but in a merged span); the span's chunks are
    /// taken in order.
    #[inline]
    fn within(&mut self, bins: &TimeBins, chunk: &std::ops::Range<usize>) -> u64 {
        if !self.merged {
            return u64::MAX;
        }
        let [x0, _, x1, _] = self.pixels;
        let mut bits = 0u64;
        while self.marking < self.next {
            let run = bins.run(self.marking, self.bin, x0, x1);
            let (a, b) = (run.start.max(chunk.start), run.end.min(chunk.end));
            if a < b {
                bits |= (u64::MAX >> (MASK_CHUNK - (b - a))) << (a - chunk.start);
            }
            if run.end > chunk.end {
                break;
            }
            self.marking += 1;
        }
        bits
    }
}

/// The micropolygon a moving grid's sampler is at, as its hits are kept: the grid vertices of
/// its triangles (a, b, d) and (a, d, c), the vertex whose values constant interpolation takes,
/// and its corner values once made (for an opaque grid's blocks of hits).
struct Quad {
    /// Grid vertices of triangles (a, b, d) and (a, d, c), in the order the block test names them.
    triangles: [[usize; 3]; 2],
    /// Vertex a, under constant interpolation.
    flat: Option<usize>,
    /// Colour and AOVs at corner a and their differences to b, c and d ([`CornerValues`]), of
    /// the grid's colours and (for a grid with two sides) its inside's, each made at the
    /// micropolygon's first block of opaque hits that all see that side.
    values: [Option<CornerValues>; 2],
}

impl SampleBuffer<'_> {
    /// Samples every micropolygon of a grid that moves over the shutter or is seen through a
    /// lens, at each sample's time and lens position, keeping the nearest hit per sample.
    /// `bins` are the bucket's samples sorted by time, made here when the first grid that
    /// reaches the region needs them.
    pub fn insert_moving_grid(
        &mut self,
        grid: &ShadedGrid,
        interpolation: Interpolation,
        view: &View,
        bins: &mut Option<TimeBins>,
    ) -> SampleCounts {
        let mut counts = SampleCounts::default();
        let Some(track) = &grid.track else {
            return counts;
        };
        let every = u64::MAX >> (64 - track.intervals);
        if !grid.lens_bound.overlaps(&self.region())
            || self.live_intervals(&track.spans, every, None) == 0
        {
            return counts;
        }
        let bins = bins.get_or_insert_with(|| TimeBins::new(self, view.lens.is_some()));
        bins.refresh(&self.depth, self.height);
        let live = self.live_intervals(&track.spans, every, Some(bins));
        if live == 0 {
            return counts;
        }
        // Per block of micropolygons, the intervals where some of it may be seen here.
        let block_live: Vec<u64> = track
            .blocks
            .chunks_exact(track.intervals)
            .map(|spans| self.live_intervals(spans, live, Some(bins)))
            .collect();
        let intervals = track.intervals;
        let bins_per = MAX_TIME_INTERVALS / intervals;
        let w = grid.nu + 1;
        let region = self.region();
        // The sorted samples' values a candidate reads, cut to one length so that one check
        // covers every read of a candidate.
        let n = bins.sorted.index.len();
        let (index, time, cell) = (
            &bins.sorted.index[..n],
            &bins.sorted.time[..n],
            &bins.sorted.cell[..n],
        );
        let (sorted_x, sorted_y) = (&bins.sorted.x[..n], &bins.sorted.y[..n]);
        // Reused from micropolygon to micropolygon: only the filled lanes are read.
        let (mut block, mut lane_corners) = (Block::EMPTY, Corners::EMPTY);
        // Each lane's depth tile, to note where hits fell.
        let mut lane_cells = [0u32; LANES];
        // Micropolygons row by row (the order decides which of two equally near hits a sample
        // keeps), each row's only in the blocks live here.
        for j in 0..grid.nv {
            let row = &block_live[j / grid::TILE * track.blocks_per_row..][..track.blocks_per_row];
            let columns = row.iter().enumerate().filter(|&(_, &live)| live != 0);
            let columns = columns.flat_map(|(b, &live)| {
                (b * grid::TILE..((b + 1) * grid::TILE).min(grid.nu)).map(move |i| (i, live))
            });
            for (i, live) in columns {
                if grid.culled.get(j * grid.nu + i) == Some(&true) {
                    continue;
                }
                let a = j * w + i;
                let corners = [a, a + 1, a + w, a + w + 1];
                if let Some(cutoff) = grid.cutoff {
                    if corners.iter().all(|&k| mean(grid.opacity[k]) < cutoff) {
                        continue;
                    }
                }
                let mut quad = Quad {
                    triangles: [[a, a + 1, a + w + 1], [a, a + w + 1, a + w]],
                    flat: (interpolation == Interpolation::Constant).then_some(a),
                    values: [None, None],
                };
                let mut touched = false;
                // The intervals where some of its block is seen here, each bounded for this
                // micropolygon from its corners at the interval's ends.
                let mut left = live;
                while left != 0 {
                    let m = left.trailing_zeros() as usize;
                    left &= left - 1;
                    let ends = track.ends(corners, m);
                    let reach = track.reach(&grid.keys, corners, &ends, m, view);
                    if !self.may_see(&reach, &region) {
                        continue;
                    }
                    touched = true;
                    let pixels = self.pixels_under(&reach.rect);
                    let bin_range = m * bins_per..(m + 1) * bins_per;
                    if bins.hidden(pixels, bin_range.clone(), reach.near) {
                        continue;
                    }
                    // Motion linear inside the interval (no key strictly inside) is swept from
                    // the corners at its ends; otherwise corners are interpolated between keys.
                    let sweep = (!track.kinked[m]).then(|| Sweep::new(ends, reach.coc));
                    // As floats once, not per candidate (a conversion from `usize` is several
                    // instructions).
                    let (n_f, m_f) = (intervals as f32, m as f32);
                    for bin in bin_range.clone() {
                        // Rows merged only where candidates are screened (a bent interval tests
                        // every one).
                        let mut rows = Rows::new(bin, pixels, self.width, sweep.is_some());
                        while let Some(span) = rows.span(bins) {
                            let mut first = span.start;
                            while first < span.end {
                                let chunk = first..(first + MASK_CHUNK).min(span.end);
                                // The candidates the sweep may cover, found without a branch
                                // per sample (then visited bit by bit), of the rows' runs.
                                let mut mask = rows.within(bins, &chunk)
                                    & match &sweep {
                                        Some(sweep) => {
                                            sweep.cover_mask(bins, chunk.clone(), n_f, m_f)
                                        }
                                        None => u64::MAX >> (MASK_CHUNK - chunk.len()),
                                    };
                                while mask != 0 {
                                    let i = first + mask.trailing_zeros() as usize;
                                    mask &= mask - 1;
                                    let s = index[i] as usize;
                                    // Already nearer than anything the micropolygon reaches here.
                                    if self.depth[s] <= reach.near {
                                        continue;
                                    }
                                    let t = time[i];
                                    let mut moved = match &sweep {
                                        Some(sweep) => sweep.corners_at(t * n_f - m_f),
                                        None => {
                                            corners.map(|k| track.position(&grid.keys, k, m, t))
                                        }
                                    };
                                    counts.tests += 1;
                                    if view.lens.is_some() {
                                        let d = bins.disc[i];
                                        for p in &mut moved {
                                            let shift = d * view.coc(p.z);
                                            (p.x, p.y) = (p.x + shift.x, p.y + shift.y);
                                        }
                                    }
                                    lane_cells[block.len] = cell[i];
                                    lane_corners.set(block.len, moved);
                                    block.push(s, sorted_x[i], sorted_y[i], self.depth[s]);
                                    if block.is_full() {
                                        let hits = self.keep_moved_hits(
                                            grid,
                                            &mut quad,
                                            &block,
                                            &lane_corners,
                                        );
                                        touch_lanes(
                                            &mut bins.stale,
                                            &mut bins.stale_cells,
                                            hits,
                                            &lane_cells,
                                        );
                                        block.len = 0;
                                    }
                                }
                                first = chunk.end;
                            }
                        }
                    }
                }
                if block.len > 0 {
                    let hits = self.keep_moved_hits(grid, &mut quad, &block, &lane_corners);
                    touch_lanes(&mut bins.stale, &mut bins.stale_cells, hits, &lane_cells);
                    block.len = 0;
                }
                counts.micropolygons += u64::from(touched);
            }
        }
        counts
    }

    /// Tests the samples of `block` against `quad`, whose corners, moved to each lane's
    /// sample, are `corners`, and keeps the hits; returns their lanes (bit by bit). On an opaque
    /// grid with no alpha test, hits that see the side shaded take colour and AOVs for the
    /// whole block at once from the micropolygon's corner values (made at its first hits), as
    /// the still sampler does.
    #[inline]
    fn keep_moved_hits(
        &mut self,
        grid: &ShadedGrid,
        quad: &mut Quad,
        block: &Block,
        corners: &Corners,
    ) -> u32 {
        let hits = lanes::cover(block, self.near, self.far, &Outlines::wide(corners));
        let back = if grid.back_color.is_empty() {
            0
        } else {
            inside_seen(grid, corners, &hits)
        };
        let triangles = &quad.triangles;
        // A block whose hits all see one side takes the opaque run with that side's values.
        let inside = back != 0 && back == hits.mask;
        if (back == 0 || inside) && !grid.transparent && grid.cutoff.is_none() {
            // Corners a, b, c, d from triangles (a, b, d) and (a, d, c).
            let [[a, b, d], [_, _, c]] = *triangles;
            let values = quad.values[usize::from(inside)]
                .get_or_insert_with(|| self.corner_values(grid, [a, b, c, d], inside));
            let sample = |l: usize| block.sample[l] as usize;
            self.keep_opaque_run(sample, &hits, values, quad.flat.is_some());
        } else {
            self.keep_hits(grid, block, &hits, triangles, quad.flat, back);
        }
        hits.mask
    }

    /// Whether `reach` may be seen in `region` (the buffer's): it overlaps the region within
    /// the depth range.
    #[inline]
    fn may_see(&self, reach: &Reach, region: &Rect) -> bool {
        reach.far >= self.near && reach.near <= self.far && reach.rect.overlaps(region)
    }

    /// The time intervals (bit `m` for interval `m`, among those set in `candidates`) in
    /// which what `spans` bounds per interval (a grid, or a block of its micropolygons) may be
    /// seen in the region: its bound over the interval overlaps the region within the depth
    /// range, and (when `bins` are given) not every sample under it in those times already
    /// sees something nearer.
    fn live_intervals(&self, spans: &[Reach], candidates: u64, bins: Option<&TimeBins>) -> u64 {
        let region = self.region();
        let bins_per = MAX_TIME_INTERVALS / spans.len();
        let (mut live, mut left) = (0u64, candidates);
        while left != 0 {
            let m = left.trailing_zeros() as usize;
            left &= left - 1;
            let span = &spans[m];
            if !self.may_see(span, &region) {
                continue;
            }
            if let Some(bins) = bins {
                let pixels = self.pixels_under(&span.rect);
                if bins.hidden(pixels, m * bins_per..(m + 1) * bins_per, span.near) {
                    continue;
                }
            }
            live |= 1 << m;
        }
        live
    }

    /// The region's pixels (columns x0..=x1, rows y0..=y1, region coordinates) whose samples a
    /// raster bound overlapping the region may cover.
    fn pixels_under(&self, bound: &Rect) -> [usize; 4] {
        // Truncating a non-negative offset is its floor; the clamps keep it in the region.
        // Through `i32`, a cheaper conversion than to `usize` (the clamps keep it the same).
        let column = |x: f32| ((x - self.x0 as f32).max(0.0) as i32 as usize).min(self.width - 1);
        let row = |y: f32| ((y - self.y0 as f32).max(0.0) as i32 as usize).min(self.height - 1);
        [
            column(bound.min.x),
            row(bound.min.y),
            column(bound.max.x),
            row(bound.max.y),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hiding::micropolygon::Micropolygon;
    use crate::hiding::pattern::SamplePattern;

    fn buffer(pattern: &SamplePattern) -> SampleBuffer<'_> {
        SampleBuffer::new(-3, 5, 7, 6, pattern, Vec3::ZERO, 0, 0.01, 100.0)
    }

    #[test]
    fn keys_a_rounding_error_off_interval_boundaries_bend_no_interval() {
        // A turntable's 33 keys over a shutter in seconds, as the importer makes them.
        let (open, close) = (2.0f32 / 24.0, 4.0f32 / 24.0);
        let view = View {
            shutter: [open, close],
            lens: None,
            max_intervals: MAX_TIME_INTERVALS,
        };
        let keys: Vec<crate::hiding::grid::GridKey> = (0..=32)
            .map(|i| crate::hiding::grid::GridKey {
                time: open + (close - open) * i as f32 / 32.0,
                raster: vec![Vec3::new(100.0 * i as f32, 0.0, 1.0); 4],
            })
            .collect();
        assert!(keys
            .iter()
            .any(|k| (k.time - open) / (close - open) * 32.0 % 1.0 != 0.0));
        let track = MotionTrack::new(&keys, 1, 1, &view);
        assert_eq!(track.intervals(), MAX_TIME_INTERVALS);
        assert!(track.kinked.iter().all(|&k| !k), "{:?}", track.kinked);
        // A key well inside an interval still bends it.
        assert_eq!(on_boundary(0.5 + 0.25 / 32.0), 0.5 + 0.25 / 32.0);
        assert_eq!(on_boundary(0.5 + 6e-8), 0.5);
    }

    #[test]
    fn keys_on_a_finer_grid_of_the_shutter_than_the_motion_asks_get_an_interval_each() {
        let view = View {
            shutter: [0.0, 1.0],
            lens: None,
            max_intervals: MAX_TIME_INTERVALS,
        };
        // A slow grid (a pixel over the shutter, one interval by its motion) keyed every 1/8,
        // then at times off any power-of-two grid.
        let track = |times: &[f32]| {
            let keys: Vec<crate::hiding::grid::GridKey> = times
                .iter()
                .map(|&t| crate::hiding::grid::GridKey {
                    time: t,
                    raster: vec![Vec3::new(10.0 + t, 5.0, 1.0); 4],
                })
                .collect();
            MotionTrack::new(&keys, 1, 1, &view)
        };
        let eighths: Vec<f32> = (0..=8).map(|k| k as f32 / 8.0).collect();
        let aligned = track(&eighths);
        assert_eq!(aligned.intervals(), 8);
        assert!(aligned.kinked.iter().all(|&k| !k), "{:?}", aligned.kinked);
        let off = track(&[0.0, 0.3, 1.0]);
        assert_eq!(off.intervals(), 1);
        assert_eq!(off.kinked, [true]);
    }

    #[test]
    fn time_bins_hold_every_sample_once_under_its_row_bin_and_column() {
        // 8 × 8 and 4 × 8 placed by their time strata, the others counted.
        for strata in [[8, 8], [4, 8], [4, 4], [3, 2]] {
            let pattern = SamplePattern::new(strata, 9);
            let buf = buffer(&pattern);
            let stratified = strata[0] * strata[1] >= MAX_TIME_INTERVALS as u32;
            let placed = Sorted::default().place_stratified(&buf, &buf.times());
            assert_eq!(
                placed, stratified,
                "{strata:?}: which way the bins are made"
            );
            let bins = TimeBins::new(&buf, true);
            let mut seen = vec![0u32; buf.x.len()];
            for row in 0..buf.height {
                for bin in 0..MAX_TIME_INTERVALS {
                    for column in 0..buf.width {
                        for i in bins.run(row, bin, column, column) {
                            let s = bins.sorted.index[i] as usize;
                            seen[s] += 1;
                            let sample = buf.sample(s);
                            assert_eq!(bins.position(i), sample.position);
                            assert_eq!(bins.sorted.time[i], sample.time);
                            let cell = bins.cell(row / TILE, bin, column / TILE);
                            assert_eq!(bins.sorted.cell[i] as usize, cell);
                            assert_eq!(bins.disc[i], concentric_disc(sample.lens));
                            let pixel = sample.position.floor();
                            assert_eq!(pixel.x as i32, buf.x0 + column as i32, "{strata:?}");
                            assert_eq!(pixel.y as i32, buf.y0 + row as i32, "{strata:?}");
                            let t = sample.time * MAX_TIME_INTERVALS as f32;
                            assert!(t >= bin as f32 && t < (bin + 1) as f32, "{t} not in {bin}");
                        }
                    }
                }
            }
            assert!(
                seen.iter().all(|&n| n == 1),
                "{strata:?}: a sample missed or repeated"
            );
        }
    }

    #[test]
    fn samples_are_placed_by_time_strata_only_when_every_pixel_has_one_per_stratum() {
        let pattern = SamplePattern::new([8, 8], 2);
        let buf = buffer(&pattern);
        let times = buf.times();
        let (mut placed, mut counted) = (Sorted::default(), Sorted::default());
        assert!(placed.place_stratified(&buf, &times));
        counted.place_counted(&buf, &times);
        // The same runs, each with the same samples (in another order inside a run).
        assert_eq!(placed.start, counted.start);
        for run in placed.start.windows(2) {
            let run = run[0] as usize..run[1] as usize;
            let mut a = placed.index[run.clone()].to_vec();
            let mut b = counted.index[run.clone()].to_vec();
            a.sort_unstable();
            b.sort_unstable();
            assert_eq!(a, b);
            for i in run {
                let s = placed.index[i] as usize;
                assert_eq!(
                    [placed.x[i], placed.y[i], placed.time[i]],
                    [buf.x[s], buf.y[s], times[s]]
                );
            }
        }
        // Two samples of a pixel in one 1/64 of the shutter: counted instead.
        let mut clash = times.clone();
        clash[1] = clash[0];
        assert!(!Sorted::default().place_stratified(&buf, &clash));
        // 16 samples cannot fill 32 bins.
        let pattern = SamplePattern::new([4, 4], 2);
        let buf = buffer(&pattern);
        assert!(!Sorted::default().place_stratified(&buf, &buf.times()));
    }

    #[test]
    fn the_cover_mask_keeps_every_sample_the_moving_micropolygon_covers() {
        let pattern = SamplePattern::new([8, 8], 3);
        let buf = buffer(&pattern);
        let bins = TimeBins::new(&buf, false);
        // A micropolygon two pixels across moving 6 pixels right and 1 down over interval 1 of 4.
        let start =
            [(-2.5, 6.0), (-0.5, 6.2), (-2.3, 8.0), (-0.4, 8.1)].map(|(x, y)| Vec3::new(x, y, 1.0));
        let end = start.map(|p| p + Vec3::new(6.0, 1.0, 0.0));
        let sweep = Sweep::new([start, end], 0.0);
        let (intervals, m) = (4, 1);
        let (mut covered, mut kept) = (0, 0);
        // Chunks of every length up to a whole mask, ending where the sorted samples end.
        let n = bins.sorted.index.len();
        let mut first = 0;
        for len in (1..=MASK_CHUNK).cycle() {
            if first >= n {
                break;
            }
            let chunk = first..(first + len).min(n);
            let mask = sweep.cover_mask(&bins, chunk.clone(), intervals as f32, m as f32);
            assert_eq!(mask >> chunk.len(), 0, "bits past the chunk");
            for (k, i) in chunk.clone().enumerate() {
                let f = bins.sorted.time[i] * intervals as f32 - m as f32;
                let bit = mask >> k & 1 == 1;
                kept += usize::from(bit);
                if (0.0..=1.0).contains(&f) {
                    let moved = sweep.corners_at(f);
                    if Micropolygon::new(&moved, [0, 1, 2, 3])
                        .hit(bins.position(i))
                        .is_some()
                    {
                        covered += 1;
                        assert!(bit, "sample {i} at f = {f} is covered but screened out");
                    }
                }
            }
            first = chunk.end;
        }
        // About 4 px² × 64 samples per pixel / 4 intervals are covered; most others are screened.
        assert!(covered > 40, "{covered}");
        assert!(kept < 4 * covered, "{kept} kept for {covered} covered");
    }

    #[test]
    fn merged_rows_screen_exactly_the_candidates_of_their_rows_runs() {
        for strata in [[8, 8], [4, 4], [3, 2]] {
            let pattern = SamplePattern::new(strata, 3);
            let buf = buffer(&pattern);
            let bins = TimeBins::new(&buf, false);
            let (width, height) = (buf.width, buf.height);
            let mut merged = 0;
            for bin in [0, 7, MAX_TIME_INTERVALS - 1] {
                for (x0, x1) in [(0, width - 1), (1, width - 2), (2, width - 1), (3, 4)] {
                    for (y0, y1) in [(0, height - 1), (1, 3), (2, 2)] {
                        let pixels = [x0, y0, x1, y1];
                        let want: Vec<usize> = (y0..=y1)
                            .flat_map(|row| bins.run(row, bin, x0, x1))
                            .collect();
                        let mut rows = Rows::new(bin, pixels, width, true);
                        merged += usize::from(rows.merged);
                        let mut got = Vec::new();
                        while let Some(span) = rows.span(&bins) {
                            let mut first = span.start;
                            while first < span.end {
                                let chunk = first..(first + MASK_CHUNK).min(span.end);
                                let mut mask = rows.within(&bins, &chunk)
                                    & u64::MAX >> (MASK_CHUNK - chunk.len());
                                while mask != 0 {
                                    got.push(first + mask.trailing_zeros() as usize);
                                    mask &= mask - 1;
                                }
                                first = chunk.end;
                            }
                        }
                        assert_eq!(got, want, "{strata:?}, bin {bin}, pixels {pixels:?}");
                    }
                }
            }
            assert!(merged > 10, "{strata:?}: {merged} merged");
        }
    }

    #[test]
    fn depth_tiles_keep_the_farthest_depth_of_their_samples_and_hide_only_what_is_behind() {
        let pattern = SamplePattern::new([4, 4], 5);
        let mut buf = buffer(&pattern);
        let mut bins = TimeBins::new(&buf, false);
        let (width, height) = (buf.width, buf.height);
        let everything = [0, 0, width - 1, height - 1];
        // Nothing seen yet: nothing is hidden.
        assert!(!bins.hidden(everything, 0..MAX_TIME_INTERVALS, 1e30));
        // Every sample sees depth 5 but one, which sees 10.
        let far_one = 37;
        for (s, z) in buf.depth.iter_mut().enumerate() {
            *z = if s == far_one { 10.0 } else { 5.0 };
        }
        bins.depths_fell();
        bins.refresh(&buf.depth, height);
        // Each cell's bound is the farthest depth of its samples (0 with none).
        let mut want = vec![0.0f32; bins.far.len()];
        for i in 0..bins.sorted.index.len() {
            let (x, y) = (
                bins.sorted.x[i] - buf.x0 as f32,
                bins.sorted.y[i] - buf.y0 as f32,
            );
            let bin = (bins.sorted.time[i] * MAX_TIME_INTERVALS as f32) as usize;
            let cell = bins.cell(y as usize / TILE, bin, x as usize / TILE);
            want[cell] = want[cell].max(buf.depth[bins.sorted.index[i] as usize]);
        }
        assert_eq!(bins.far, want);
        assert!(bins.hidden(everything, 0..MAX_TIME_INTERVALS, 10.0));
        assert!(!bins.hidden(everything, 0..MAX_TIME_INTERVALS, 9.0));
        // Away from the far sample's pixel and bin, depth 5 hides.
        let far = buf.sample(far_one);
        let bin = (far.time * MAX_TIME_INTERVALS as f32) as usize;
        let others = (0..MAX_TIME_INTERVALS).filter(|&b| b != bin);
        assert!(others
            .clone()
            .all(|b| bins.hidden(everything, b..b + 1, 5.0)));
        assert!(!bins.hidden(everything, bin..bin + 1, 5.0));
        // A hit brings it nearer: once its cell is touched and refreshed, depth 5 hides there.
        buf.depth[far_one] = 4.0;
        let i = bins
            .sorted
            .index
            .iter()
            .position(|&s| s as usize == far_one)
            .unwrap();
        let row = (far.position.y - buf.y0 as f32) as usize / TILE;
        assert_eq!(
            bins.sorted.cell[i] as usize,
            bins.cell(row, bin, (far.position.x - buf.x0 as f32) as usize / TILE)
        );
        bins.touch(bins.sorted.cell[i] as usize);
        bins.refresh(&buf.depth, height);
        assert!(bins.hidden(everything, 0..MAX_TIME_INTERVALS, 5.0));
    }

    #[test]
    fn a_still_grid_refreshes_the_depth_tiles_under_its_bound_to_what_all_would_give() {
        // 8 × 8 samples: every cell holds some.
        let pattern = SamplePattern::new([8, 8], 5);
        let mut buf = SampleBuffer::new(-3, 5, 12, 10, &pattern, Vec3::ZERO, 0, 0.01, 100.0);
        let mut bins = TimeBins::new(&buf, false);
        bins.refresh(&buf.depth, buf.height);
        // A still grid over the top left tile and parts of its neighbours (past the region's
        // edge too) brings the samples it covers to depth 3.
        let bound = Rect {
            min: Vec2::new(-3.5, 4.0),
            max: Vec2::new(1.2, 9.5),
        };
        let mut hit = 0;
        for s in 0..buf.x.len() {
            let p = Vec2::new(buf.x[s], buf.y[s]);
            if p.cmpge(bound.min).all() && p.cmple(bound.max).all() {
                buf.depth[s] = 3.0;
                hit += 1;
            }
        }
        assert!(hit > 16 * 64, "{hit}");
        bins.depths_fell_under(&buf, &bound);
        let touched = bins.stale_cells.len();
        bins.refresh(&buf.depth, buf.height);
        // Fewer cells than the region's, and the bounds every cell's refresh would give.
        assert!(touched < bins.far.len(), "{touched} of {}", bins.far.len());
        let mut all = TimeBins::new(&buf, false);
        all.refresh(&buf.depth, buf.height);
        assert_eq!(bins.far, all.far);
        assert!(bins.far.contains(&3.0));
        // A bound outside the region touches nothing.
        let away = Rect {
            min: Vec2::new(100.0, 100.0),
            max: Vec2::new(101.0, 101.0),
        };
        bins.depths_fell_under(&buf, &away);
        assert!(bins.stale_cells.is_empty());
    }

    #[test]
    fn a_blocks_bound_holds_each_of_its_micropolygons_in_every_interval() {
        // A 6 × 5 grid (blocks of 4 × 4 and smaller at its edges) that moves, turns, shrinks
        // and changes depth over three keys, one of them inside an interval, seen through a
        // lens: every micropolygon's reach in an interval lies in its block's.
        let (nu, nv) = (6, 5);
        let key = |time: f32, shift: Vec3, scale: f32| GridKey {
            time,
            raster: (0..=nv)
                .flat_map(|j| {
                    (0..=nu).map(move |i| {
                        let (u, v) = (i as f32, j as f32);
                        Vec3::new(u * scale + 0.3 * v, v * scale - 0.2 * u, 2.0 + 0.1 * u) + shift
                    })
                })
                .collect(),
        };
        let keys = [
            key(0.0, Vec3::ZERO, 1.0),
            key(0.3, Vec3::new(9.0, -4.0, 1.5), 1.4),
            key(1.0, Vec3::new(31.0, 3.0, 0.5), 0.7),
        ];
        let view = View {
            shutter: [0.0, 1.0],
            lens: Some(LensShift {
                scale: 40.0,
                inv_focus: 0.3,
            }),
            max_intervals: 8,
        };
        let track = MotionTrack::new(&keys, nu, nv, &view);
        let n = track.intervals;
        assert!(n >= 4 && track.kinked.iter().any(|&k| k), "{n} intervals");
        assert_eq!(track.blocks.len(), 2 * 2 * n);
        let mut checked = 0;
        for j in 0..nv {
            for i in 0..nu {
                let a = j * (nu + 1) + i;
                let corners = [a, a + 1, a + nu + 1, a + nu + 2];
                let block = j / grid::TILE * track.blocks_per_row + i / grid::TILE;
                for m in 0..n {
                    let (mp, span) = (
                        track.reach(&keys, corners, &track.ends(corners, m), m, &view),
                        track.blocks[block * n + m],
                    );
                    let inside = mp.rect.min.cmpge(span.rect.min).all()
                        && mp.rect.max.cmple(span.rect.max).all()
                        && mp.near >= span.near
                        && mp.far <= span.far;
                    assert!(
                        inside,
                        "micropolygon ({i}, {j}), interval {m}: {mp:?} outside {span:?}"
                    );
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, nu * nv * n);
    }

    #[test]
    fn the_concentric_map_keeps_the_disc_and_its_centre() {
        assert_eq!(concentric_disc(Vec2::splat(0.5)), Vec2::ZERO);
        for (x, y) in [(0.0, 0.0), (1.0, 0.5), (0.3, 0.9), (0.99, 0.01)] {
            let d = concentric_disc(Vec2::new(x, y));
            assert!(d.length() <= 1.0 + 1e-6, "{d}");
        }
        assert!((concentric_disc(Vec2::new(1.0, 0.5)) - Vec2::X).length() < 1e-6);
    }
}
