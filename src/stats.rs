//! Render statistics: what each stage did and how long it took, printed at the end of a render.

use std::fmt;
use std::time::Duration;

/// Counters and timings of one render. Buckets keep their own and merge them when done, so
/// counting shares nothing on the hot path.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stats {
    /// Primitives the scene produced.
    pub primitives: u64,
    /// Splits made to meet the shading rate and grid size.
    pub splits: u64,
    /// Forced splits of primitives crossing the eye plane.
    pub eye_splits: u64,
    /// Primitives culled (off screen, outside the clipping depths, or past the eye-split limit).
    pub culled: u64,
    /// Grids diced.
    pub grids: u64,
    /// Micropolygons diced and shaded.
    pub micropolygons: u64,
    /// Grids diced but not shaded because every micropolygon faces away from the eye on a
    /// single-sided surface.
    pub grids_backfacing: u64,
    /// Grids diced but not shaded because every bucket they touch found them hidden behind
    /// opaque surfaces it had already sampled (or none's samples reach them).
    pub grids_hidden_unshaded: u64,
    /// Micropolygons of the grids diced but not shaded (the two counts above).
    pub micropolygons_unshaded: u64,
    /// Primitives ready to dice but never diced, because every bucket they touch found their
    /// bound hidden behind opaque surfaces it had already sampled (or none's samples reach
    /// them).
    pub grids_hidden_undiced: u64,
    /// Micropolygons those primitives would have been diced into.
    pub micropolygons_undiced: u64,
    /// Grid vertices shaded.
    pub shaded_vertices: u64,
    /// Point-in-micropolygon tests.
    pub sample_tests: u64,
    /// Grid visits by buckets sampled in five dimensions (moving over the shutter or seen
    /// through a lens).
    pub moving_grids: u64,
    /// Motion keys of those grids, summed over the visits (over `moving_grids`: keys per
    /// visit).
    pub motion_keys: u64,
    /// Time intervals the hider cut those grids' shutters into, summed over the visits.
    pub time_intervals: u64,
    /// Grids a bucket skipped because what it had already sampled hid them.
    pub grids_occluded: u64,
    /// Micropolygon visits by buckets (a micropolygon near a bucket edge is visited by each
    /// bucket whose samples it may cover).
    pub micropolygon_visits: u64,
    /// Grids whose displacement asked to go past the declared bound (and was clamped to it).
    pub displacement_bound_exceeded: u64,
    /// Buckets rendered.
    pub buckets: u64,
    /// Shadow rays traced (one per shadowed light sample).
    pub shadow_rays: u64,
    /// Triangles in the shadow-ray BVH (0 when no light casts shadows).
    pub bvh_triangles: u64,
    /// Bytes held by the shadow-ray BVH.
    pub bvh_bytes: usize,
    /// Time tessellating the scene and building the shadow-ray BVH (before the buckets).
    pub bvh_build_time: Duration,
    /// Pixels covered by surfaces (the frame's summed alpha).
    pub covered_pixels: f64,
    /// Time spent deciding and splitting (summed over threads).
    pub split_time: Duration,
    /// Time spent dicing (summed over threads).
    pub dice_time: Duration,
    /// Time spent displacing and shading (summed over threads).
    pub shade_time: Duration,
    /// Time spent sampling micropolygons (summed over threads).
    pub hide_time: Duration,
    /// Time spent filtering samples into pixels (summed over threads).
    pub filter_time: Duration,
    /// Time buckets spent waiting for a grid that another bucket was dicing or shading at the
    /// time, and handing a grid over (its lock and memory accounting; summed over threads; in neither
    /// `shade_time` nor `hide_time`): what a grid shaded once for every bucket it touches costs
    /// the threads in step with each other.
    pub shade_wait_time: Duration,
    /// Time building the scene's primitives.
    pub setup_time: Duration,
    /// Patches made from subdivision meshes (part of `primitives`).
    pub subdivision_patches: u64,
    /// Time building OpenSubdiv patch tables (part of `setup_time`).
    pub patch_table_time: Duration,
    /// Warnings from building the scene (subdivision cage problems, textures that could not be
    /// read, ...).
    pub warnings: Vec<String>,
    /// Wall-clock time of the bucket phase.
    pub render_time: Duration,
    /// Most bytes of shaded grids alive at once (waiting for later buckets or being sampled).
    pub peak_grid_bytes: usize,
    /// Most primitives waiting at once: in bucket queues, or ready to dice and waiting for a
    /// bucket to find them not hidden.
    pub peak_queued_primitives: usize,
    /// Points the hider's samples saw, summed over every sample of every bucket (its margin
    /// included): transparent points in front plus the opaque hit behind them.
    pub visible_points: u64,
    /// Samples those points were counted over.
    pub visible_point_samples: u64,
    /// Most points one sample saw.
    pub max_visible_points: u64,
    /// Most bytes of visible-point lists one bucket held (0 when nothing was transparent; each
    /// thread holds at most one bucket's).
    pub peak_list_bytes: usize,
    /// Peak resident memory of the process, when the system reports it.
    pub peak_rss_bytes: Option<u64>,
    /// Bytes the frame's textures take (mip-map pyramids; kept under
    /// [`crate::texture::TEXTURE_MEMORY_LIMIT`]).
    pub texture_bytes: usize,
    /// Distinct texture images loaded.
    pub texture_images: usize,
    /// Filtered texture lookups made by shading and displacement (one per point and texture).
    pub texture_lookups: u64,
    /// Trilinear probes those lookups took (over `texture_lookups`: the filter's cost per
    /// lookup, which follows the footprints' anisotropy).
    pub texture_probes: u64,
}

impl Stats {
    /// Adds a bucket's counters and timings to these.
    pub fn merge(&mut self, o: &Stats) {
        self.splits += o.splits;
        self.eye_splits += o.eye_splits;
        self.culled += o.culled;
        self.grids += o.grids;
        self.micropolygons += o.micropolygons;
        self.grids_backfacing += o.grids_backfacing;
        self.grids_hidden_unshaded += o.grids_hidden_unshaded;
        self.micropolygons_unshaded += o.micropolygons_unshaded;
        self.grids_hidden_undiced += o.grids_hidden_undiced;
        self.micropolygons_undiced += o.micropolygons_undiced;
        self.shaded_vertices += o.shaded_vertices;
        self.sample_tests += o.sample_tests;
        self.grids_occluded += o.grids_occluded;
        self.moving_grids += o.moving_grids;
        self.motion_keys += o.motion_keys;
        self.time_intervals += o.time_intervals;
        self.micropolygon_visits += o.micropolygon_visits;
        self.displacement_bound_exceeded += o.displacement_bound_exceeded;
        self.buckets += o.buckets;
        self.shadow_rays += o.shadow_rays;
        self.texture_lookups += o.texture_lookups;
        self.texture_probes += o.texture_probes;
        self.split_time += o.split_time;
        self.dice_time += o.dice_time;
        self.shade_time += o.shade_time;
        self.hide_time += o.hide_time;
        self.filter_time += o.filter_time;
        self.shade_wait_time += o.shade_wait_time;
        self.visible_points += o.visible_points;
        self.visible_point_samples += o.visible_point_samples;
        self.max_visible_points = self.max_visible_points.max(o.max_visible_points);
        self.peak_list_bytes = self.peak_list_bytes.max(o.peak_list_bytes);
    }

    /// Visible points per sample, the mean over every sample the hider composited.
    pub fn visible_points_per_sample(&self) -> f64 {
        self.visible_points as f64 / self.visible_point_samples.max(1) as f64
    }

    /// Shaded micropolygons per second of wall time (the whole bucket phase).
    pub fn micropolygons_per_second(&self) -> f64 {
        self.micropolygons as f64 / self.render_time.as_secs_f64().max(1e-9)
    }

    /// Micropolygons diced and shaded per second of one thread's dicing and shading time.
    pub fn shading_rate_per_thread(&self) -> f64 {
        let t = (self.dice_time + self.shade_time).as_secs_f64();
        self.micropolygons as f64 / t.max(1e-9)
    }

    /// Point-in-micropolygon tests per micropolygon (how well bounds fit the samples).
    pub fn sample_tests_per_micropolygon(&self) -> f64 {
        self.sample_tests as f64 / self.micropolygons.max(1) as f64
    }

    /// Micropolygons per covered pixel (how close dicing comes to the shading rate).
    pub fn micropolygons_per_covered_pixel(&self) -> f64 {
        self.micropolygons as f64 / self.covered_pixels.max(1.0)
    }

    /// Micropolygons diced (shaded or not) per covered pixel: how close dicing alone comes to
    /// the shading rate, before back faces and hidden grids are skipped.
    pub fn diced_micropolygons_per_covered_pixel(&self) -> f64 {
        (self.micropolygons + self.micropolygons_unshaded) as f64 / self.covered_pixels.max(1.0)
    }

    /// Shadow rays traced per micropolygon.
    pub fn shadow_rays_per_micropolygon(&self) -> f64 {
        self.shadow_rays as f64 / self.micropolygons.max(1) as f64
    }

    /// Trilinear probes per texture lookup (0 without lookups).
    pub fn texture_probes_per_lookup(&self) -> f64 {
        self.texture_probes as f64 / self.texture_lookups.max(1) as f64
    }

    /// Every counter, timing and warning as one JSON object, plus the derived figures the text
    /// report prints, so scripts need not scrape the text (`reyes render --stats-json`). Times
    /// are seconds (keys ending `_s`), sizes whole bytes (keys ending `_bytes`);
    /// `peak_rss_bytes` is null where the system does not report it.
    pub fn to_json(&self) -> serde_json::Value {
        // Destructured without `..` so that a new field cannot be left out of the JSON.
        let Stats {
            primitives,
            splits,
            eye_splits,
            culled,
            grids,
            micropolygons,
            grids_backfacing,
            grids_hidden_unshaded,
            micropolygons_unshaded,
            grids_hidden_undiced,
            micropolygons_undiced,
            shaded_vertices,
            sample_tests,
            grids_occluded,
            moving_grids,
            motion_keys,
            time_intervals,
            micropolygon_visits,
            displacement_bound_exceeded,
            buckets,
            shadow_rays,
            bvh_triangles,
            bvh_bytes,
            bvh_build_time,
            covered_pixels,
            split_time,
            dice_time,
            shade_time,
            hide_time,
            filter_time,
            shade_wait_time,
            setup_time,
            subdivision_patches,
            patch_table_time,
            warnings,
            render_time,
            peak_grid_bytes,
            peak_queued_primitives,
            visible_points,
            visible_point_samples,
            max_visible_points,
            peak_list_bytes,
            peak_rss_bytes,
            texture_bytes,
            texture_images,
            texture_lookups,
            texture_probes,
        } = self;
        let s = Duration::as_secs_f64;
        // In two parts: one `json!` of them all passes the macro's recursion limit.
        let skipped = serde_json::json!({
            "grids_backfacing": grids_backfacing,
            "grids_hidden_unshaded": grids_hidden_unshaded,
            "micropolygons_unshaded": micropolygons_unshaded,
            "grids_hidden_undiced": grids_hidden_undiced,
            "micropolygons_undiced": micropolygons_undiced,
            "diced_micropolygons_per_covered_pixel": self.diced_micropolygons_per_covered_pixel(),
        });
        let mut all = serde_json::json!({
            "primitives": primitives,
            "subdivision_patches": subdivision_patches,
            "splits": splits,
            "eye_splits": eye_splits,
            "culled": culled,
            "grids": grids,
            "grids_occluded": grids_occluded,
            "moving_grids": moving_grids,
            "motion_keys": motion_keys,
            "time_intervals": time_intervals,
            "micropolygons": micropolygons,
            "shaded_vertices": shaded_vertices,
            "micropolygon_visits": micropolygon_visits,
            "sample_tests": sample_tests,
            "displacement_bound_exceeded": displacement_bound_exceeded,
            "covered_pixels": covered_pixels,
            "buckets": buckets,
            "shadow_rays": shadow_rays,
            "bvh_triangles": bvh_triangles,
            "bvh_bytes": bvh_bytes,
            "texture_images": texture_images,
            "texture_bytes": texture_bytes,
            "peak_grid_bytes": peak_grid_bytes,
            "peak_queued_primitives": peak_queued_primitives,
            "peak_rss_bytes": peak_rss_bytes,
            "setup_time_s": s(setup_time),
            "patch_table_time_s": s(patch_table_time),
            "bvh_build_time_s": s(bvh_build_time),
            "render_time_s": s(render_time),
            "split_time_s": s(split_time),
            "dice_time_s": s(dice_time),
            "shade_time_s": s(shade_time),
            "hide_time_s": s(hide_time),
            "filter_time_s": s(filter_time),
            "shade_wait_time_s": s(shade_wait_time),
            "warnings": warnings,
            "micropolygons_per_second": self.micropolygons_per_second(),
            "shading_rate_per_thread": self.shading_rate_per_thread(),
            "sample_tests_per_micropolygon": self.sample_tests_per_micropolygon(),
            "micropolygons_per_covered_pixel": self.micropolygons_per_covered_pixel(),
            "shadow_rays_per_micropolygon": self.shadow_rays_per_micropolygon(),
        });
        // The texture filter's counts, apart too.
        let textures = serde_json::json!({
            "texture_lookups": texture_lookups,
            "texture_probes": texture_probes,
            "texture_probes_per_lookup": self.texture_probes_per_lookup(),
        });
        // The hider's figures, apart too.
        let hider = serde_json::json!({
            "visible_points": visible_points,
            "visible_point_samples": visible_point_samples,
            "max_visible_points": max_visible_points,
            "visible_points_per_sample": self.visible_points_per_sample(),
            "peak_list_bytes": peak_list_bytes,
        });
        if let Some(all) = all.as_object_mut() {
            for part in [skipped, textures, hider] {
                if let serde_json::Value::Object(more) = part {
                    all.extend(more);
                }
            }
        }
        all
    }
}

/// The peak resident set size of this process (Linux's VmHWM), if known.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

impl fmt::Display for Stats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        writeln!(f, "primitives      {:>12}", self.primitives)?;
        if self.subdivision_patches > 0 {
            writeln!(
                f,
                "subdiv patches  {:>12}   (patch tables built in {:.1} ms)",
                self.subdivision_patches,
                ms(self.patch_table_time)
            )?;
        }
        for w in &self.warnings {
            writeln!(f, "WARNING: {w}")?;
        }
        writeln!(
            f,
            "splits          {:>12}   (eye splits {})",
            self.splits, self.eye_splits
        )?;
        writeln!(f, "culled          {:>12}", self.culled)?;
        writeln!(
            f,
            "grids           {:>12}   ({} bucket visits skipped as hidden)",
            self.grids, self.grids_occluded
        )?;
        if self.grids_backfacing + self.grids_hidden_unshaded > 0 {
            writeln!(
                f,
                "                {:>12}   not shaded ({} facing away, {} hidden; {} micropolygons)",
                self.grids_backfacing + self.grids_hidden_unshaded,
                self.grids_backfacing,
                self.grids_hidden_unshaded,
                self.micropolygons_unshaded
            )?;
        }
        if self.grids_hidden_undiced > 0 {
            writeln!(
                f,
                "                {:>12}   never diced (hidden; {} micropolygons)",
                self.grids_hidden_undiced, self.micropolygons_undiced
            )?;
        }
        if self.moving_grids > 0 {
            let per_visit = |n: u64| n as f64 / self.moving_grids as f64;
            writeln!(
                f,
                "                {:>12}   bucket visits sampled in time and on the lens ({:.1} \
                 motion keys and {:.1} time intervals each)",
                self.moving_grids,
                per_visit(self.motion_keys),
                per_visit(self.time_intervals)
            )?;
        }
        writeln!(
            f,
            "micropolygons   {:>12}   ({:.2} M/s overall; {:.2} M/s per thread diced and shaded)",
            self.micropolygons,
            self.micropolygons_per_second() / 1e6,
            self.shading_rate_per_thread() / 1e6
        )?;
        writeln!(
            f,
            "sample tests    {:>12}   ({:.1} per micropolygon)",
            self.sample_tests,
            self.sample_tests_per_micropolygon()
        )?;
        if self.displacement_bound_exceeded > 0 {
            writeln!(
                f,
                "WARNING: {} grids displaced past their displacement bound (clamped to it)",
                self.displacement_bound_exceeded
            )?;
        }
        writeln!(
            f,
            "coverage        {:>12.0}   pixels ({:.2} micropolygons shaded, {:.2} diced per \
             covered pixel)",
            self.covered_pixels,
            self.micropolygons_per_covered_pixel(),
            self.diced_micropolygons_per_covered_pixel()
        )?;
        writeln!(f, "buckets         {:>12}", self.buckets)?;
        if self.bvh_triangles > 0 {
            writeln!(
                f,
                "shadows         {:>12}   rays ({:.2} per micropolygon); BVH {} triangles, {:.2} MiB, built in {:.1} ms",
                self.shadow_rays,
                self.shadow_rays_per_micropolygon(),
                self.bvh_triangles,
                self.bvh_bytes as f64 / (1 << 20) as f64,
                ms(self.bvh_build_time)
            )?;
        }
        writeln!(
            f,
            "time            setup {:.1} ms, render {:.1} ms wall; per stage (thread time): split {:.1}, dice {:.1}, shade {:.1}, hide {:.1}, filter {:.1} ms; waiting for another bucket's dicing or shading {:.1} ms",
            ms(self.setup_time),
            ms(self.render_time),
            ms(self.split_time),
            ms(self.dice_time),
            ms(self.shade_time),
            ms(self.hide_time),
            ms(self.filter_time),
            ms(self.shade_wait_time)
        )?;
        writeln!(
            f,
            "visible points  {:>12.3}   per sample (most {})",
            self.visible_points_per_sample(),
            self.max_visible_points
        )?;
        write!(
            f,
            "memory          peak grids {:.2} MiB, peak queued primitives {}",
            self.peak_grid_bytes as f64 / (1 << 20) as f64,
            self.peak_queued_primitives
        )?;
        if self.peak_list_bytes > 0 {
            write!(
                f,
                ", peak visible-point lists {:.2} MiB per bucket",
                self.peak_list_bytes as f64 / (1 << 20) as f64
            )?;
        }
        if let Some(rss) = self.peak_rss_bytes {
            write!(f, ", peak RSS {:.1} MiB", rss as f64 / (1 << 20) as f64)?;
        }
        if self.texture_images > 0 {
            write!(
                f,
                "\ntextures        {:>12}   images, {:.2} MiB; {} lookups, {:.2} probes each",
                self.texture_images,
                self.texture_bytes as f64 / (1 << 20) as f64,
                self.texture_lookups,
                self.texture_probes_per_lookup()
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// Known statistics whose every field differs from the default, with figures that make the
    /// derived values exact.
    fn known() -> Stats {
        Stats {
            primitives: 32,
            splits: 100,
            eye_splits: 2,
            culled: 7,
            grids: 50,
            micropolygons: 4000,
            grids_backfacing: 4,
            grids_hidden_unshaded: 5,
            micropolygons_unshaded: 1000,
            grids_hidden_undiced: 6,
            micropolygons_undiced: 700,
            shaded_vertices: 4500,
            sample_tests: 12000,
            grids_occluded: 3,
            moving_grids: 2,
            motion_keys: 6,
            time_intervals: 48,
            micropolygon_visits: 4400,
            displacement_bound_exceeded: 1,
            buckets: 12,
            shadow_rays: 8000,
            bvh_triangles: 640,
            bvh_bytes: 65536,
            bvh_build_time: Duration::from_millis(5),
            covered_pixels: 1000.0,
            split_time: Duration::from_millis(10),
            dice_time: Duration::from_millis(20),
            shade_time: Duration::from_millis(30),
            hide_time: Duration::from_millis(40),
            filter_time: Duration::from_millis(50),
            shade_wait_time: Duration::from_millis(6),
            setup_time: Duration::from_millis(60),
            subdivision_patches: 24,
            patch_table_time: Duration::from_millis(4),
            warnings: vec!["first".into(), "second".into()],
            render_time: Duration::from_millis(500),
            peak_grid_bytes: 1 << 20,
            peak_queued_primitives: 9,
            visible_points: 6000,
            visible_point_samples: 4000,
            max_visible_points: 5,
            peak_list_bytes: 2048,
            peak_rss_bytes: Some(3 << 20),
            texture_bytes: 4096,
            texture_images: 2,
            texture_lookups: 9000,
            texture_probes: 18000,
        }
    }

    #[test]
    fn to_json_holds_every_field_and_the_derived_figures() {
        let want = json!({
            "primitives": 32,
            "subdivision_patches": 24,
            "splits": 100,
            "eye_splits": 2,
            "culled": 7,
            "grids": 50,
            "grids_occluded": 3,
            "moving_grids": 2,
            "motion_keys": 6,
            "time_intervals": 48,
            "micropolygons": 4000,
            "shaded_vertices": 4500,
            "micropolygon_visits": 4400,
            "sample_tests": 12000,
            "displacement_bound_exceeded": 1,
            "covered_pixels": 1000.0,
            "buckets": 12,
            "shadow_rays": 8000,
            "bvh_triangles": 640,
            "bvh_bytes": 65536,
            "texture_images": 2,
            "texture_bytes": 4096,
            "peak_grid_bytes": 1048576,
            "peak_queued_primitives": 9,
            "peak_rss_bytes": 3145728,
            "setup_time_s": 0.06,
            "patch_table_time_s": 0.004,
            "bvh_build_time_s": 0.005,
            "render_time_s": 0.5,
            "split_time_s": 0.01,
            "dice_time_s": 0.02,
            "shade_time_s": 0.03,
            "hide_time_s": 0.04,
            "filter_time_s": 0.05,
            "shade_wait_time_s": 0.006,
            "warnings": ["first", "second"],
            "micropolygons_per_second": 8000.0,
            "shading_rate_per_thread": 80000.0,
            "sample_tests_per_micropolygon": 3.0,
            "micropolygons_per_covered_pixel": 4.0,
            "shadow_rays_per_micropolygon": 2.0,
        });
        let skipped = json!({
            "grids_backfacing": 4,
            "grids_hidden_unshaded": 5,
            "micropolygons_unshaded": 1000,
            "grids_hidden_undiced": 6,
            "micropolygons_undiced": 700,
            "diced_micropolygons_per_covered_pixel": 5.0,
        });
        let textures = json!({
            "texture_lookups": 9000,
            "texture_probes": 18000,
            "texture_probes_per_lookup": 2.0,
        });
        let hider = json!({
            "visible_points": 6000,
            "visible_point_samples": 4000,
            "max_visible_points": 5,
            "visible_points_per_sample": 1.5,
            "peak_list_bytes": 2048,
        });
        let mut want = want;
        for part in [skipped, textures, hider] {
            want.as_object_mut()
                .unwrap()
                .extend(part.as_object().unwrap().clone());
        }
        let got = known().to_json();
        let (got_map, want_map) = (got.as_object().unwrap(), want.as_object().unwrap());
        let mut got_keys: Vec<&String> = got_map.keys().collect();
        let mut want_keys: Vec<&String> = want_map.keys().collect();
        got_keys.sort();
        want_keys.sort();
        assert_eq!(got_keys, want_keys, "keys");
        for (key, w) in want_map {
            let g = &got_map[key];
            if let Some(w) = w.as_f64().filter(|_| w.is_f64()) {
                // Times and ratios: floating-point numbers, equal up to rounding.
                let g = g
                    .as_f64()
                    .filter(|_| g.is_f64())
                    .unwrap_or_else(|| panic!("{key}: {g} is not a floating-point number"));
                assert!((g - w).abs() <= 1e-9 * w.abs(), "{key}: {g}, want {w}");
            } else {
                // Counters, byte sizes and warnings: exactly, integers as integers.
                assert_eq!(g, w, "{key}");
            }
        }
    }

    #[test]
    fn to_json_writes_an_unknown_peak_rss_as_null() {
        let stats = Stats {
            peak_rss_bytes: None,
            ..known()
        };
        assert!(stats.to_json()["peak_rss_bytes"].is_null());
        assert_eq!(Stats::default().to_json()["warnings"], json!([]));
    }
}
