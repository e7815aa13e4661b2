//! Buckets: primitives sorted into screen buckets, rendered in parallel.
//!
//! Interface: [`render_buckets`] renders a [`Scene`] into a [`Image`].
//!
//! Every primitive waits in the queue of the first bucket (in row order) whose samples its
//! raster bound may cover. That bucket splits it; halves that start in the same bucket are
//! worked on at once, the others go to their own first bucket. A primitive small enough to dice
//! is diced and shaded at most once (`pending.rs`: by the first bucket that finds it not hidden,
//! nearest first; a grid wholly facing away on a single-sided surface is then dropped), sampled
//! by every bucket it touches (the current one now, the later ones through their queues) and
//! freed when the last one is done. Since pieces only ever move right and down, a bucket may
//! start once the bucket to its left and the one above it are done; buckets run on rayon's pool
//! in that wavefront order. Each bucket owns its samples and pixels, so nothing on the hot path
//! is shared, and the image does not depend on bucket size or thread count.

mod budget;
mod layout;
mod pending;
mod worker;

use std::sync::atomic::{AtomicU8, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

pub use layout::{BucketLayout, PixelRect};

use crate::dicing::DiceSettings;
use crate::film::deep::{is_deep_path, DeepFrame};
use crate::film::{Filter, Image};
use crate::hiding::pattern::SamplePattern;
use crate::hiding::{Aovs, View};
use crate::primitives::Primitive;
use crate::scene::Scene;
use crate::shading::Light;
use crate::stats::Stats;
use budget::SplitBudget;
use pending::PendingGrid;

/// Live-memory accounting shared by the buckets.
#[derive(Debug, Default)]
struct Memory {
    grid_bytes: AtomicUsize,
    peak_grid_bytes: AtomicUsize,
    queued: AtomicUsize,
    peak_queued: AtomicUsize,
}

impl Memory {
    fn add_grid(&self, bytes: usize) {
        let now = self.grid_bytes.fetch_add(bytes, Ordering::Relaxed) + bytes;
        self.peak_grid_bytes.fetch_max(now, Ordering::Relaxed);
    }

    fn free_grid(&self, bytes: usize) {
        self.grid_bytes.fetch_sub(bytes, Ordering::Relaxed);
    }

    fn queue(&self, n: usize) {
        let now = self.queued.fetch_add(n, Ordering::Relaxed) + n;
        self.peak_queued.fetch_max(now, Ordering::Relaxed);
    }

    fn dequeue(&self, n: usize) {
        self.queued.fetch_sub(n, Ordering::Relaxed);
    }
}

/// Where a handed-on piece came from: the bucket that made it and its number there. Queues are
/// sorted by it before use, so a bucket works in the same order whatever the threads' timing.
type Origin = (usize, u64);

/// What is waiting for one bucket.
#[derive(Default)]
struct Queue {
    primitives: Vec<(Origin, Primitive)>,
    grids: Vec<(Origin, Arc<PendingGrid>)>,
}

impl Queue {
    /// The primitives in origin order (the order they are to be popped), and the grids with
    /// their origins.
    #[allow(clippy::type_complexity)]
    fn into_sorted(mut self) -> (Vec<Primitive>, Vec<(Origin, Arc<PendingGrid>)>) {
        self.primitives
            .sort_unstable_by_key(|(o, _)| std::cmp::Reverse(*o));
        (
            self.primitives.into_iter().map(|(_, p)| p).collect(),
            self.grids,
        )
    }
}

/// Everything the buckets share: read-only scene data and the queues.
struct Shared<'a> {
    scene: &'a Scene,
    /// The scene's lights, shadowed by this frame's occluders.
    lights: &'a [Light],
    layout: BucketLayout,
    dice: DiceSettings,
    pattern: SamplePattern,
    /// The camera's shutter and lens, as the hider places samples in time and on the lens.
    view: View,
    /// The pixel filter, which weighs each sample by its position.
    filter: Filter,
    /// Whether an output is deep: each bucket then keeps its pixels' visible points.
    deep: bool,
    aovs: Aovs,
    queues: Vec<Mutex<Queue>>,
    memory: Memory,
    /// The splits the frame and each object may still make.
    splits: SplitBudget,
}

impl Shared<'_> {
    fn push_primitive(&self, bucket: usize, origin: Origin, p: Primitive) {
        self.memory.queue(1);
        let mut q = self.queues[bucket].lock().expect("queue lock");
        q.primitives.push((origin, p));
    }

    fn push_grid(&self, bucket: usize, origin: Origin, g: Arc<PendingGrid>) {
        let mut q = self.queues[bucket].lock().expect("queue lock");
        q.grids.push((origin, g));
    }
}

/// Renders `scene` lit by `lights` (the scene's, with this frame's shadows) bucket by bucket on
/// the current rayon pool, calling `progress` after each bucket. Returns the frame and the
/// statistics of the bucket phase.
pub fn render_buckets(
    scene: &Scene,
    lights: &[Light],
    aovs: Aovs,
    progress: &(dyn Fn() + Sync),
) -> (Image, Stats) {
    let o = &scene.options;
    let filter = Filter::new(&o.pixel_filter);
    let [w, h] = o.resolution;
    let window = o.crop_window.unwrap_or([0, 0, w, h]);
    let layout = BucketLayout::window(window, o.bucket_size, filter.margin());
    let pattern = SamplePattern::new(o.pixel_samples, o.seed);
    let mut stats = Stats {
        primitives: scene.primitives.len() as u64,
        ..Stats::default()
    };
    let shared = Shared {
        scene,
        lights,
        layout,
        dice: DiceSettings {
            rate: scene.dice_rate,
            max_grid_size: o.max_grid_size,
            eye_split_limit: o.eye_split_limit,
            sample_region: layout.sample_region(),
        },
        pattern,
        view: View::new(&scene.camera, scene.options.time_intervals),
        filter,
        deep: o.outputs.iter().any(|out| is_deep_path(&out.path)),
        aovs,
        queues: (0..layout.count()).map(|_| Mutex::default()).collect(),
        memory: Memory::default(),
        splits: SplitBudget::new(
            layout.sample_region().area() as u64,
            o.shading_rate,
            o.max_grid_size,
            scene.objects.len(),
        ),
    };
    for (i, p) in scene.primitives.iter().enumerate() {
        match worker::first_bucket(&shared, p, 0, 0) {
            Some(b) => shared.push_primitive(b, (0, i as u64), p.clone()),
            None => stats.culled += 1,
        }
    }
    let mut image = Image::new(layout.width as usize, layout.height as usize, aovs.stride());
    image.origin = layout.origin.map(|o| o as usize);
    image.full_size = o.resolution.map(|r| r as usize);
    if shared.deep {
        image.deep = Some(DeepFrame::default());
    }
    let frame = Mutex::new(image);
    let totals = Mutex::new(Stats::default());
    let waiting: Vec<AtomicU8> = (0..layout.count())
        .map(|b| {
            let (bx, by) = (b % layout.columns, b / layout.columns);
            AtomicU8::new(u8::from(bx > 0) + u8::from(by > 0))
        })
        .collect();
    let run = |b: usize| {
        let (bx, by) = (b % layout.columns, b / layout.columns);
        let (block, bucket_stats) = worker::render_bucket(&shared, bx, by);
        let px = layout.pixels(bx, by);
        frame.lock().expect("frame lock").put(
            px.x0 as usize - layout.origin[0] as usize,
            px.y0 as usize - layout.origin[1] as usize,
            &block,
        );
        totals.lock().expect("stats lock").merge(&bucket_stats);
        progress();
    };
    if layout.count() > 0 {
        rayon::scope(|s| spawn(s, 0, &run, &waiting, &layout));
    }
    stats.merge(&totals.into_inner().expect("stats lock"));
    let names = scene.objects.iter().map(|o| o.name.as_str());
    stats.warnings.extend(shared.splits.warnings(names));
    stats.peak_grid_bytes = shared.memory.peak_grid_bytes.load(Ordering::Relaxed);
    stats.peak_queued_primitives = shared.memory.peak_queued.load(Ordering::Relaxed);
    debug_assert_eq!(
        shared.memory.queued.load(Ordering::Relaxed),
        0,
        "every queued or pending primitive is accounted for"
    );
    (frame.into_inner().expect("frame lock"), stats)
}

/// Runs bucket `b`, then starts the buckets right of and below it once all they wait on is done.
fn spawn<'s, F: Fn(usize) + Sync>(
    s: &rayon::Scope<'s>,
    b: usize,
    run: &'s F,
    waiting: &'s [AtomicU8],
    layout: &'s BucketLayout,
) {
    s.spawn(move |s| {
        run(b);
        let (bx, by) = (b % layout.columns, b / layout.columns);
        let mut next = Vec::with_capacity(2);
        if bx + 1 < layout.columns {
            next.push(b + 1);
        }
        if by + 1 < layout.rows {
            next.push(b + layout.columns);
        }
        for n in next {
            if waiting[n].fetch_sub(1, Ordering::AcqRel) == 1 {
                spawn(s, n, run, waiting, layout);
            }
        }
    });
}
