//! One bucket's work: split, dice, displace, shade, hide, filter.

use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;
use reyes_scene::ShadingInterpolation;

use super::Shared;
use crate::dicing::{decide, Decision};
use crate::film::{resolve, Image};
use crate::grid::Grid;
use crate::hiding::{project, Interpolation, SampleBuffer, ShadedGrid, TimeBins};
use crate::primitives::Primitive;
use crate::raytrace::take_shadow_rays;
use crate::shading::{displace, shade_grid, ShadingContext};
use crate::stats::Stats;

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
            Decision::Dice { nu, nv } => {
                let t = Instant::now();
                let grid = p.dice(nu as usize, nv as usize);
                stats.dice_time += t.elapsed();
                let shaded = Arc::new(shade(shared, grid, &mut stats));
                let Some([x0, y0, x1, y1]) = shared.layout.touched(&shaded.lens_bound, bx, by)
                else {
                    continue;
                };
                let bytes = shaded.bytes();
                shared.memory.add_grid(bytes);
                let id = origin();
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        let b = y * shared.layout.columns + x;
                        if b != me {
                            shared.push_grid(b, id, shaded.clone());
                        }
                    }
                }
                if (x0, y0) == (bx, by) {
                    to_sample.push((id, shaded));
                } else if Arc::into_inner(shaded).is_some() {
                    shared.memory.free_grid(bytes);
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
    to_sample
        .sort_unstable_by(|(a, ga), (b, gb)| ga.depth_min.total_cmp(&gb.depth_min).then(a.cmp(b)));
    // Samples sorted by time, made when the first grid that moves or is defocused comes.
    let mut bins = None;
    for (_, g) in to_sample {
        if buf.occludes(&g.lens_bound, g.depth_min) {
            stats.grids_occluded += 1;
        } else {
            let c = if g.needs_5d {
                let bins =
                    bins.get_or_insert_with(|| TimeBins::new(&buf, shared.view.lens.is_some()));
                stats.moving_grids += 1;
                stats.motion_keys += g.keys.len() as u64;
                stats.time_intervals += g.track.as_ref().map_or(0, |t| t.intervals() as u64);
                buf.insert_moving_grid(&g, interpolation, &shared.view, bins)
            } else {
                buf.insert_grid(&g, interpolation)
            };
            stats.sample_tests += c.tests;
            stats.micropolygon_visits += c.micropolygons;
        }
        if let Some(g) = Arc::into_inner(g) {
            shared.memory.free_grid(g.bytes());
        }
    }
    let seen = buf.composite();
    stats.visible_points += seen.points;
    stats.visible_point_samples += seen.samples;
    stats.max_visible_points = seen.max_points;
    stats.peak_list_bytes = seen.list_bytes;
    stats.hide_time += t.elapsed();
    let t = Instant::now();
    let block = resolve(&buf, &shared.filter, px.x0, px.y0, px.width, px.height);
    stats.filter_time += t.elapsed();
    (block, stats)
}

/// Displaces and shades a grid, and hands it to the hider's form.
fn shade(shared: &Shared, mut grid: Grid, stats: &mut Stats) -> ShadedGrid {
    let scene = shared.scene;
    let t = Instant::now();
    stats.grids += 1;
    stats.micropolygons += grid.micropolygons() as u64;
    stats.shaded_vertices += grid.len() as u64;
    let object = &scene.objects[grid.object as usize];
    if let Some(d) = &object.displacement {
        if displace(&mut grid, d.as_ref()) > 0.0 {
            stats.displacement_bound_exceeded += 1;
        }
    }
    let raster = project(&grid.p, &scene.camera);
    let ctx = ShadingContext {
        lights: shared.lights,
        orthographic: scene.camera.is_orthographic(),
        raster: &raster,
    };
    let surface = shade_grid(&grid, object.surface.as_ref(), &ctx);
    stats.shadow_rays += take_shadow_rays();
    let shaded = ShadedGrid::new(
        &grid,
        raster,
        surface,
        &scene.camera,
        &shared.view,
        &object.key_times,
        shared.aovs,
    );
    stats.shade_time += t.elapsed();
    shaded
}
