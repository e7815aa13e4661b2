//! One bucket's work: split, dice, displace, shade, hide, filter.

use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3;
use reyes_scene::ShadingInterpolation;

use super::pending::{Diced, Extent, PendingGrid, Prepared, Undiced};
use super::Shared;
use crate::dicing::{decide, Decision};
use crate::film::deep::{resolve_deep, DeepFrame};
use crate::film::{resolve, Image};
use crate::grid::Grid;
use crate::hiding::{Interpolation, ProjectedKeys, SampleBuffer, ShadedGrid, TimeBins};
use crate::math::Rect;
use crate::primitives::Primitive;
use crate::raytrace::take_shadow_rays;
use crate::shading::{displace, shade_grid, ShadingContext, Side};
use crate::stats::Stats;
use crate::texture::take_lookup_counts;

/// The first bucket at or after column `min_x`, row `min_y` that `p` may be seen in. A primitive
/// crossing the eye plane has no raster bound; it stays where it is (`min_x`, `min_y`) to be
/// eye-split there.
pub(super) fn first_bucket(
    shared: &Shared,
    p: &Primitive,
    min_x: usize,
    min_y: usize,
) -> Option<usize> {
    let cols = shared.layout.columns;
    match p.raster_bound(&shared.scene.camera) {
        Some(r) => shared
            .layout
            .touched(&r, min_x, min_y)
            .map(|[x0, y0, ..]| y0 * cols + x0),
        None => Some(min_y * cols + min_x),
    }
}

/// Renders bucket (`bx`, `by`): returns its pixels and what it did.
pub(super) fn render_bucket(shared: &Shared, bx: usize, by: usize) -> (Image, Stats) {
    let scene = shared.scene;
    let o = &scene.options;
    let me = by * shared.layout.columns + bx;
    let mut stats = Stats {
        buckets: 1,
        ..Stats::default()
    };
    let queue = std::mem::take(&mut *shared.queues[me].lock().expect("queue lock"));
    shared.memory.dequeue(queue.primitives.len());
    let (mut stack, grids) = queue.into_sorted();
    // Pieces handed on from here are numbered in the order they are made.
    let mut made = 0u64;
    let mut origin = || {
        made += 1;
        (me + 1, made)
    };
    let interpolation = match o.shading_interpolation {
        ShadingInterpolation::Smooth => Interpolation::Smooth,
        ShadingInterpolation::Constant => Interpolation::Constant,
    };
    // Grids to sample here: those handed on from earlier buckets and those diced here. They are
    // sampled once all are known, nearest first, so grids hidden behind them can be skipped.
    let mut to_sample = grids;
    while let Some(p) = stack.pop() {
        let t = Instant::now();
        let decision = decide(&p, &scene.camera, &shared.dice);
        match decision {
            Decision::Cull => {
                stats.culled += 1;
                stats.split_time += t.elapsed();
            }
            Decision::Split { .. } if !shared.splits.may_split(p.attributes().object) => {
                stats.culled += 1;
                stats.split_time += t.elapsed();
            }
            Decision::Split {
                direction,
                eye_split,
            } => {
                stats.splits += 1;
                stats.eye_splits += u64::from(eye_split);
                for child in p.split(direction, eye_split, &scene.camera, shared.dice.rate) {
                    match first_bucket(shared, &child, bx, by) {
                        Some(b) if b == me => stack.push(child),
                        Some(b) => shared.push_primitive(b, origin(), child),
                        None => stats.culled += 1,
                    }
                }
                stats.split_time += t.elapsed();
            }
            Decision::Dice { nu, nv, bound } => {
                let undiced = Undiced {
                    primitive: p,
                    nu: nu as usize,
                    nv: nv as usize,
                };
                let pending = pend(shared, undiced, bound);
                let Some([x0, y0, x1, y1]) = shared.layout.touched(&pending.extent.bound, bx, by)
                else {
                    release(shared, Arc::new(pending), &mut stats);
                    continue;
                };
                let pending = Arc::new(pending);
                let id = origin();
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        let b = y * shared.layout.columns + x;
                        if b != me {
                            shared.push_grid(b, id, pending.clone());
                        }
                    }
                }
                if (x0, y0) == (bx, by) {
                    to_sample.push((id, pending));
                } else {
                    release(shared, pending, &mut stats);
                }
            }
        }
    }
    let px = shared.layout.pixels(bx, by);
    let background = Vec3::from_array(o.background);
    if to_sample.is_empty() {
        let block = Image::background(px.width, px.height, shared.aovs.stride(), background);
        return (block, stats);
    }
    let t = Instant::now();
    let sp = shared.layout.sample_pixels(bx, by);
    let mut buf = SampleBuffer::new(
        sp.x0,
        sp.y0,
        sp.width,
        sp.height,
        &shared.pattern,
        background,
        shared.aovs.stride(),
        scene.camera.near,
        scene.camera.far,
    );
    buf.set_opacity_threshold(o.opacity_threshold);
    to_sample.sort_unstable_by(|(a, ga), (b, gb)| {
        let depth = |g: &PendingGrid| g.extent.depth_min;
        depth(ga).total_cmp(&depth(gb)).then(a.cmp(b))
    });
    // Samples sorted by time, made when the first grid that moves or is defocused reaches them.
    let mut bins: Option<TimeBins> = None;
    // What is sampled so far hides what is behind it only while every grid sampled is known to
    // be opaque (a transparent one must never act as an occluder).
    let mut occluders_opaque = true;
    let busy_before = stats.dice_time + stats.shade_time;
    let mut waits = Duration::ZERO;
    for (_, pending) in &to_sample {
        let region = buf.region();
        let occluded = |e: &Extent| occluders_opaque && buf.occludes(&e.bound, e.depth_min);
        let seen = seen_and_shaded(shared, pending, region, occluded, &mut stats, &mut waits);
        if let Some(g) = seen {
            occluders_opaque &= pending.opaque;
            let c = if g.needs_5d {
                stats.moving_grids += 1;
                stats.motion_keys += g.keys.len() as u64;
                stats.time_intervals += g.track.as_ref().map_or(0, |t| t.intervals() as u64);
                buf.insert_moving_grid(g, interpolation, &shared.view, &mut bins)
            } else {
                let c = buf.insert_grid(g, interpolation);
                if let Some(bins) = bins.as_mut().filter(|_| c.tests > 0) {
                    // The moving sampler's depth tiles do not see the still sampler's hits.
                    bins.depths_fell_under(&buf, &g.bound);
                }
                c
            };
            stats.sample_tests += c.tests;
            stats.micropolygon_visits += c.micropolygons;
        }
    }
    // Deep pixels read the visible-point lists, which compositing consumes (filtering time,
    // not hiding).
    let filter_before = stats.filter_time;
    let deep = shared.deep.then(|| {
        let t = Instant::now();
        let block = resolve_deep(&buf, &shared.filter, px.x0, px.y0, px.width, px.height);
        stats.filter_time += t.elapsed();
        DeepFrame::bucket(block)
    });
    let seen = buf.composite();
    stats.visible_points += seen.points;
    stats.visible_point_samples += seen.samples;
    stats.max_visible_points = seen.max_points;
    stats.peak_list_bytes = seen.list_bytes;
    // Grids diced and shaded here on their first visit count as dicing and shading, not hiding.
    let shaded_here = stats.dice_time + stats.shade_time - busy_before;
    let deep_here = stats.filter_time - filter_before;
    stats.hide_time += t.elapsed().saturating_sub(shaded_here + deep_here + waits);
    // Released once the hide time is taken: freeing a grid's memory (when this bucket is its
    // last holder) is not hiding.
    for (_, pending) in to_sample {
        release(shared, pending, &mut stats);
    }
    let t = Instant::now();
    let mut block = resolve(&buf, &shared.filter, px.x0, px.y0, px.width, px.height);
    block.deep = deep;
    stats.filter_time += t.elapsed();
    (block, stats)
}

/// The shaded form of `pending` if this bucket may see it: `None` when its extent misses the
/// bucket's sample `region`, or `occluded` says it is hidden behind what the bucket has
/// sampled (first the primitive's extent, before dicing, then the diced grid's own, before
/// shading; each hidden visit is counted), or it was dropped when diced. Dices and shades it if no bucket has yet; time spent waiting for another bucket
/// doing so goes to `waits`.
fn seen_and_shaded<'g>(
    shared: &Shared,
    pending: &'g PendingGrid,
    region: Rect,
    occluded: impl Fn(&Extent) -> bool,
    stats: &mut Stats,
    waits: &mut Duration,
) -> Option<&'g ShadedGrid> {
    let visible = |stats: &mut Stats, e: &Extent| {
        // Missing the region is not being hidden: the visit is not counted as one.
        if !e.bound.overlaps(&region) {
            return false;
        }
        let hidden = occluded(e);
        stats.grids_occluded += u64::from(hidden);
        !hidden
    };
    if !visible(stats, &pending.extent) {
        return None;
    }
    let diced = waiting_for(stats, waits, |stats| {
        pending.get_or_dice(|undiced| dice(shared, undiced, stats))
    });
    let Diced::Kept(own) = diced else {
        return None;
    };
    if own != pending.extent && !visible(stats, &own) {
        return None;
    }
    Some(waiting_for(stats, waits, |stats| {
        pending.get_or_shade(|prepared| shade(shared, prepared, stats))
    }))
}

/// Runs `work`, which may wait for another bucket dicing or shading the same grid, and counts
/// the time it waited (its time less its own dicing and shading) in `stats` and `waits`: time
/// that is neither shading nor hiding.
fn waiting_for<T>(
    stats: &mut Stats,
    waits: &mut Duration,
    work: impl FnOnce(&mut Stats) -> T,
) -> T {
    let (asked, busy) = (Instant::now(), stats.dice_time + stats.shade_time);
    let out = work(stats);
    let waited = asked
        .elapsed()
        .saturating_sub(stats.dice_time + stats.shade_time - busy);
    stats.shade_wait_time += waited;
    *waits += waited;
    out
}

/// Drops this bucket's hold on `pending`; the last holder frees its memory and counts it if no
/// bucket ever diced or shaded it.
fn release(shared: &Shared, pending: Arc<PendingGrid>, stats: &mut Stats) {
    if let Some(g) = Arc::into_inner(pending) {
        shared.memory.free_grid(g.bytes());
        if !g.is_diced() {
            shared.memory.dequeue(1);
        }
        count_unshaded(&g, stats);
    }
}

/// Counts a grid no bucket diced or shaded (hidden in every bucket it touches, or in none's
/// samples). One dropped when diced was counted then.
fn count_unshaded(g: &PendingGrid, stats: &mut Stats) {
    let n = g.micropolygons as u64;
    if !g.is_diced() {
        stats.grids_hidden_undiced += 1;
        stats.micropolygons_undiced += n;
    } else if g.is_kept() && !g.is_shaded() {
        stats.grids_hidden_unshaded += 1;
        stats.micropolygons_unshaded += n;
    }
}

/// The pending grid of a primitive ready to dice, whose raster bound (over all its motion
/// keys, through the lens) is `bound`: it waits undiced until a bucket finds that bound not
/// hidden.
fn pend(shared: &Shared, undiced: Undiced, bound: Rect) -> PendingGrid {
    let p = &undiced.primitive;
    let opaque = shared.scene.objects[p.attributes().object as usize]
        .surface
        .coverage_hint()
        .opaque;
    let extent = Extent {
        bound,
        depth_min: p.bound().min.z,
    };
    // It waits as a primitive until diced (or released undiced): counted as one queued.
    shared.memory.queue(1);
    PendingGrid::undiced(undiced, extent, opaque)
}

/// Dices a primitive and prepares its grid ([`prepare`]), counting both and the grid's memory.
fn dice(shared: &Shared, undiced: Undiced, stats: &mut Stats) -> Option<Prepared> {
    shared.memory.dequeue(1);
    let t = Instant::now();
    let grid = undiced.primitive.dice(undiced.nu, undiced.nv);
    stats.dice_time += t.elapsed();
    stats.grids += 1;
    let prepared = prepare(shared, grid, stats)?;
    shared.memory.add_grid(prepared.bytes());
    Some(prepared)
}

/// Displaces and projects a grid; a grid wholly facing away on a single-sided surface is
/// dropped (`None`).
fn prepare(shared: &Shared, mut grid: Grid, stats: &mut Stats) -> Option<Prepared> {
    let scene = shared.scene;
    let t = Instant::now();
    let object = &scene.objects[grid.object as usize];
    let hint = object.surface.coverage_hint();
    if let Some(d) = &object.displacement {
        if displace(&mut grid, d.as_ref()) > 0.0 {
            stats.displacement_bound_exceeded += 1;
        }
        count_texture_lookups(stats);
    }
    let orthographic = scene.camera.is_orthographic();
    if hint.single_sided && grid.faces_away(orthographic) {
        stats.grids_backfacing += 1;
        stats.micropolygons_unshaded += grid.micropolygons() as u64;
        stats.shade_time += t.elapsed();
        return None;
    }
    let projected = ProjectedKeys::new(&grid, &scene.camera);
    stats.shade_time += t.elapsed();
    Some(Prepared { grid, projected })
}

/// Adds the texture lookups this thread made since it last counted them to `stats`.
fn count_texture_lookups(stats: &mut Stats) {
    let counts = take_lookup_counts();
    stats.texture_lookups += counts.lookups;
    stats.texture_probes += counts.probes;
}

/// Shades a prepared grid and hands it to the hider's form (in the memory count too).
fn shade(shared: &Shared, prepared: Prepared, stats: &mut Stats) -> ShadedGrid {
    let scene = shared.scene;
    let t = Instant::now();
    let bytes = prepared.bytes();
    let Prepared { grid, projected } = prepared;
    stats.micropolygons += grid.micropolygons() as u64;
    stats.shaded_vertices += grid.len() as u64;
    let object = &scene.objects[grid.object as usize];
    let ctx = ShadingContext {
        lights: shared.lights,
        orthographic: scene.camera.is_orthographic(),
        raster: &projected.rasters[0],
        side: Side::Facing,
    };
    let surface = shade_grid(&grid, object.surface.as_ref(), &ctx);
    stats.shadow_rays += take_shadow_rays();
    count_texture_lookups(stats);
    let shaded = ShadedGrid::new(
        &grid,
        projected,
        surface,
        &scene.camera,
        &shared.view,
        &object.key_times,
        shared.aovs,
    );
    shared.memory.add_grid(shaded.bytes());
    shared.memory.free_grid(bytes);
    stats.shade_time += t.elapsed();
    shaded
}
