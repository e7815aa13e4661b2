//! The limits on render options, defined once: every reader, the command line and the renderer
//! check options with [`check_options`], so a value is refused the same way wherever it comes
//! from, before anything is allocated for it.
//!
//! Also the work budgets of one frame ([`Budget`]): how many primitives and triangles a scene
//! may expand to (readers check them while expanding includes and instances, with [`Cost`]),
//! and how many micropolygons the shading rate may ask for ([`Budget::check_micropolygons`]),
//! so a small hostile file cannot make the renderer run for hours or fill memory; and the one
//! way untrusted files are read ([`read_regular_file`]), shared by the readers and the
//! renderer's texture decoder.

use std::io::Read;
use std::path::Path;

use crate::description::{Options, Primitive, SceneDescription};

/// Largest image side accepted, in pixels.
pub const MAX_RESOLUTION: u32 = 32768;
/// Most pixels an image may have (16384 × 16384): the frame buffer is held whole.
pub const MAX_PIXELS: u64 = 1 << 28;
/// Largest pixel-sample count accepted per axis.
pub const MAX_PIXEL_SAMPLES: u32 = 64;
/// Largest motion factor accepted: beyond it a blurred surface would be diced into one
/// micropolygon whatever its blur.
pub const MAX_MOTION_FACTOR: f32 = 1000.0;
/// Most time intervals the hider cuts a moving grid's shutter into (`time_intervals`).
pub const MAX_TIME_INTERVALS: u32 = 32;
/// Largest bucket edge accepted, in pixels.
pub const MAX_BUCKET_SIZE: u32 = 4096;
/// Most samples one bucket may hold (its pixels and the filter's margin, times the pixel
/// samples): a bucket's sample buffer is allocated whole.
pub const MAX_BUCKET_SAMPLES: u64 = 1 << 25;
/// Largest grid accepted, in micropolygons.
pub const MAX_GRID_SIZE: u32 = 65536;
/// Largest eye-split limit accepted (each split halves a primitive; more is pointless).
pub const MAX_EYE_SPLIT_LIMIT: u32 = 64;
/// Largest pixel-filter width accepted, in pixels.
pub const MAX_FILTER_WIDTH: f32 = 64.0;
/// Largest `light_samples` (samples per shading point of each area and dome light).
pub const MAX_LIGHT_SAMPLES: u32 = 4096;
/// Smallest shading rate accepted, in pixels per micropolygon: RenderMan warns below it, and
/// each halving doubles the micropolygons of every surface.
pub const MIN_SHADING_RATE: f32 = 0.01;

/// An option outside its limits: which one, named as the scene format names it (a field of
/// `options`, e.g. `bucket_size` or `pixel_filter.width`), the value given and the rule it
/// breaks. Readers report it at the field, the command line at its flag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OptionError {
    /// The option's field in the scene format.
    pub field: &'static str,
    /// The value given, as text.
    pub value: String,
    /// The rule it breaks ("must be 1 to 4096 pixels").
    pub rule: String,
}

impl std::fmt::Display for OptionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}: {}", self.field, self.value, self.rule)
    }
}

impl std::error::Error for OptionError {}

/// Checks every option against its limits, in the order the scene format lists them, and the
/// combinations that bound memory (pixels per image, samples per bucket).
pub fn check_options(o: &Options) -> Result<(), OptionError> {
    let fail =
        |field: &'static str, value: String, rule: String| Err(OptionError { field, value, rule });
    let [w, h] = o.resolution;
    let [sx, sy] = o.pixel_samples;
    if !o
        .resolution
        .iter()
        .all(|r| (1..=MAX_RESOLUTION).contains(r))
    {
        let rule = format!("each side must be 1 to {MAX_RESOLUTION} pixels");
        return fail("resolution", format!("{w}x{h}"), rule);
    }
    if w as u64 * h as u64 > MAX_PIXELS {
        let rule = format!("the image must have between 1 and {MAX_PIXELS} pixels");
        return fail("resolution", format!("{w}x{h}"), rule);
    }
    if let Some([x0, y0, x1, y1]) = o.crop_window {
        if !(x0 < x1 && y0 < y1 && x1 <= w && y1 <= h) {
            let rule = format!("must be a non-empty window inside the {w}×{h} image");
            return fail("crop_window", format!("{x0} {y0} {x1} {y1}"), rule);
        }
    }
    if !o
        .pixel_samples
        .iter()
        .all(|s| (1..=MAX_PIXEL_SAMPLES).contains(s))
    {
        let rule = format!("must be 1 to {MAX_PIXEL_SAMPLES} per axis");
        return fail("pixel_samples", format!("{sx}x{sy}"), rule);
    }
    if !(o.shading_rate > 0.0 && o.shading_rate.is_finite()) {
        let rule = "must be a positive number".to_string();
        return fail("shading_rate", o.shading_rate.to_string(), rule);
    }
    if o.shading_rate < MIN_SHADING_RATE {
        let rule = format!(
            "must be at least {MIN_SHADING_RATE} pixels per micropolygon (smaller rates \
             multiply the work without changing the image)"
        );
        return fail("shading_rate", o.shading_rate.to_string(), rule);
    }
    if !(0.0..=MAX_MOTION_FACTOR).contains(&o.motion_factor) {
        let rule = format!("must be 0 to {MAX_MOTION_FACTOR}");
        return fail("motion_factor", o.motion_factor.to_string(), rule);
    }
    if !(o.time_intervals.is_power_of_two() && o.time_intervals <= MAX_TIME_INTERVALS) {
        let rule = format!("must be a power of two from 1 to {MAX_TIME_INTERVALS}");
        return fail("time_intervals", o.time_intervals.to_string(), rule);
    }
    if !(1..=MAX_BUCKET_SIZE).contains(&o.bucket_size) {
        let rule = format!("must be 1 to {MAX_BUCKET_SIZE} pixels");
        return fail("bucket_size", o.bucket_size.to_string(), rule);
    }
    if !(1..=MAX_GRID_SIZE).contains(&o.max_grid_size) {
        let rule = format!("must be 1 to {MAX_GRID_SIZE} micropolygons");
        return fail("max_grid_size", o.max_grid_size.to_string(), rule);
    }
    if o.eye_split_limit > MAX_EYE_SPLIT_LIMIT {
        let rule = format!("must be at most {MAX_EYE_SPLIT_LIMIT}");
        return fail("eye_split_limit", o.eye_split_limit.to_string(), rule);
    }
    let width = o.pixel_filter.width;
    if !width.iter().all(|&w| w > 0.0 && w <= MAX_FILTER_WIDTH) {
        let rule = format!("must be positive and at most {MAX_FILTER_WIDTH} pixels");
        return fail("pixel_filter.width", format!("{width:?}"), rule);
    }
    if !o.background.iter().all(|&c| c >= 0.0) {
        let rule = "colour components must not be negative".to_string();
        return fail("background", format!("{:?}", o.background), rule);
    }
    if !(1..=MAX_LIGHT_SAMPLES).contains(&o.light_samples) {
        let rule = format!("must be 1 to {MAX_LIGHT_SAMPLES}");
        return fail("light_samples", o.light_samples.to_string(), rule);
    }
    // Not NaN, and above 0: at 0 every transparent point would end its sample's list.
    if !(o.opacity_threshold > 0.0 && o.opacity_threshold <= 1.0) {
        let rule = "must be above 0 and at most 1".to_string();
        return fail("opacity_threshold", o.opacity_threshold.to_string(), rule);
    }
    let margin = o.pixel_filter.margin();
    let side = |m: u32| o.bucket_size as u64 + 2 * m as u64;
    let samples = side(margin[0]) * side(margin[1]) * sx as u64 * sy as u64;
    if samples > MAX_BUCKET_SAMPLES {
        let rule = format!(
            "with {sx}×{sy} pixel samples and a {}-pixel-wide filter a bucket needs {samples} \
             samples (at most {MAX_BUCKET_SAMPLES}): use a smaller bucket size",
            width[0].max(width[1])
        );
        return fail("bucket_size", o.bucket_size.to_string(), rule);
    }
    Ok(())
}

/// What a scene costs to render, counted before it is rendered.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Cost {
    /// Primitives the renderer makes: patches, mesh faces (a quad is one, an n-gon n − 2
    /// triangles; a subdivision face of n sides n quads).
    pub primitives: u64,
    /// Triangles of the meshes' faces once triangulated (n − 2 per face of n sides).
    pub triangles: u64,
    /// Objects (each placement of an included file's objects counted): every object carries
    /// its own transforms, shader and bookkeeping, so millions of tiny ones cost as much as a
    /// large mesh.
    pub objects: u64,
}

impl Cost {
    /// The cost of one primitive.
    pub fn of_primitive(p: &Primitive) -> Cost {
        let faces = |counts: &[u32], per_face: fn(u64) -> u64| Cost {
            primitives: counts.iter().map(|&n| per_face(u64::from(n))).sum(),
            triangles: counts.iter().map(|&n| u64::from(n).saturating_sub(2)).sum(),
            objects: 0,
        };
        match p {
            Primitive::BicubicPatches { points, .. } => Cost {
                primitives: points.len() as u64 / 16,
                triangles: 0,
                objects: 0,
            },
            Primitive::BicubicPatchMesh { nu, nv, .. } => Cost {
                primitives: (*nu as u64).saturating_mul(*nv as u64),
                triangles: 0,
                objects: 0,
            },
            Primitive::BilinearPatches { points } => Cost {
                primitives: points.len() as u64 / 4,
                triangles: 0,
                objects: 0,
            },
            Primitive::PolygonMesh {
                face_vertex_counts, ..
            } => faces(face_vertex_counts, |n| {
                if n == 4 {
                    1
                } else {
                    n.saturating_sub(2)
                }
            }),
            Primitive::SubdivisionMesh(mesh) => {
                faces(&mesh.face_vertex_counts, |n| if n == 4 { 1 } else { n })
            }
        }
    }

    /// The cost of every object of a scene, the objects counted too.
    pub fn of_scene(scene: &SceneDescription) -> Cost {
        scene.objects.iter().fold(Cost::default(), |c, o| {
            c + Cost::of_primitive(&o.primitive) + ONE_OBJECT
        })
    }
}

/// What each object adds besides its primitive.
pub const ONE_OBJECT: Cost = Cost {
    primitives: 0,
    triangles: 0,
    objects: 1,
};

impl std::ops::Add for Cost {
    type Output = Cost;
    fn add(self, other: Cost) -> Cost {
        Cost {
            primitives: self.primitives.saturating_add(other.primitives),
            triangles: self.triangles.saturating_add(other.triangles),
            objects: self.objects.saturating_add(other.objects),
        }
    }
}

/// The work one frame may take: more is refused before it is done, with the flag that raises
/// the budget. The defaults fit a 24 GiB machine with room to spare.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// Most primitives (`--max-primitives`).
    pub max_primitives: u64,
    /// Most triangles (`--max-triangles`).
    pub max_triangles: u64,
    /// Most objects (`--max-objects`).
    pub max_objects: u64,
    /// Most micropolygons the shading rate may ask for over one layer of the image
    /// (`--max-micropolygons`).
    pub max_micropolygons: u64,
}

/// Default [`Budget::max_primitives`].
pub const DEFAULT_MAX_PRIMITIVES: u64 = 10_000_000;
/// Default [`Budget::max_triangles`].
pub const DEFAULT_MAX_TRIANGLES: u64 = 20_000_000;
/// Default [`Budget::max_objects`]: a million objects of one triangle each take about 2.4 GB
/// to describe and prepare.
pub const DEFAULT_MAX_OBJECTS: u64 = 1_000_000;
/// Default [`Budget::max_micropolygons`].
pub const DEFAULT_MAX_MICROPOLYGONS: u64 = 1_000_000_000;

impl Default for Budget {
    fn default() -> Budget {
        Budget {
            max_primitives: DEFAULT_MAX_PRIMITIVES,
            max_triangles: DEFAULT_MAX_TRIANGLES,
            max_objects: DEFAULT_MAX_OBJECTS,
            max_micropolygons: DEFAULT_MAX_MICROPOLYGONS,
        }
    }
}

impl Budget {
    /// Checks `cost` (what a scene has expanded to so far); the error says which budget it
    /// passes and the flag that raises it.
    pub fn check(&self, cost: Cost) -> Result<(), String> {
        let over = |what: &str, n: u64, most: u64, flag: &str| {
            Err(format!(
                "the scene expands to more than {most} {what} ({n} so far): refused \
                 ({flag} N raises the budget)"
            ))
        };
        if cost.primitives > self.max_primitives {
            return over(
                "primitives",
                cost.primitives,
                self.max_primitives,
                "--max-primitives",
            );
        }
        if cost.objects > self.max_objects {
            return over("objects", cost.objects, self.max_objects, "--max-objects");
        }
        if cost.triangles > self.max_triangles {
            return over(
                "triangles",
                cost.triangles,
                self.max_triangles,
                "--max-triangles",
            );
        }
        Ok(())
    }

    /// Checks the micropolygons a screen-filling layer of surface would be diced into at the
    /// options' resolution and shading rate (pixels / shading rate) against the budget.
    pub fn check_micropolygons(&self, o: &Options) -> Result<(), String> {
        let pixels = f64::from(o.resolution[0]) * f64::from(o.resolution[1]);
        let micropolygons = pixels / f64::from(o.shading_rate);
        if micropolygons > self.max_micropolygons as f64 {
            return Err(format!(
                "shading rate {} at {}x{} asks for about {micropolygons:.0} micropolygons per \
                 layer of the image, more than the budget of {} (raise the shading rate, or \
                 --max-micropolygons N raises the budget)",
                o.shading_rate, o.resolution[0], o.resolution[1], self.max_micropolygons
            ));
        }
        Ok(())
    }
}

/// Reads the regular file at `path` whole, refusing anything that is not a regular file and
/// anything larger than `limit` bytes ([`check_regular_file`]); the error says which, in
/// words, without the path. Every reader of untrusted files (the importers, the renderer's
/// texture decoder) reads through it, so `/dev/zero` or a symlink to it is refused before it
/// is opened.
pub fn read_regular_file(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let size = check_regular_file(path, limit)?;
    let file = std::fs::File::open(path)?;
    // The file may have been replaced or grow meanwhile: never read past the limit.
    let mut bytes = Vec::with_capacity(size as usize);
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("it grew past the limit of {limit} bytes while being read"),
        ));
    }
    Ok(bytes)
}

/// The size of the regular file at `path`, checked without opening it: an error (in words,
/// without the path) when there is no such file, when it is not a regular file (a device,
/// FIFO, socket or folder, also behind a symlink) or when it has more than `limit` bytes.
pub fn check_regular_file(path: &Path, limit: u64) -> std::io::Result<u64> {
    // `metadata` follows symlinks and opens nothing, so a device or FIFO is refused unopened.
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a folder"
        } else {
            "a device, FIFO or socket"
        };
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("not a regular file (it is {what})"),
        ));
    }
    if meta.len() > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "{} bytes is more than the limit of {limit} bytes",
                meta.len()
            ),
        ));
    }
    Ok(meta.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_each_limit_names_its_field() {
        assert_eq!(check_options(&Options::default()), Ok(()));
        let field = |change: &dyn Fn(&mut Options)| {
            let mut o = Options::default();
            change(&mut o);
            check_options(&o).map_err(|e| e.field)
        };
        assert_eq!(field(&|o| o.resolution = [0, 10]), Err("resolution"));
        assert_eq!(field(&|o| o.resolution = [32768, 32768]), Err("resolution"));
        assert_eq!(field(&|o| o.pixel_samples = [65, 1]), Err("pixel_samples"));
        assert_eq!(field(&|o| o.shading_rate = f32::NAN), Err("shading_rate"));
        assert_eq!(field(&|o| o.shading_rate = 0.0), Err("shading_rate"));
        assert_eq!(field(&|o| o.shading_rate = 1e-9), Err("shading_rate"));
        assert_eq!(field(&|o| o.shading_rate = MIN_SHADING_RATE), Ok(()));
        assert_eq!(field(&|o| o.motion_factor = -1.0), Err("motion_factor"));
        assert_eq!(field(&|o| o.motion_factor = f32::NAN), Err("motion_factor"));
        assert_eq!(field(&|o| o.time_intervals = 0), Err("time_intervals"));
        assert_eq!(field(&|o| o.time_intervals = 12), Err("time_intervals"));
        assert_eq!(field(&|o| o.time_intervals = 64), Err("time_intervals"));
        assert_eq!(field(&|o| o.time_intervals = 1), Ok(()));
        assert_eq!(field(&|o| o.bucket_size = 4097), Err("bucket_size"));
        assert_eq!(field(&|o| o.max_grid_size = 0), Err("max_grid_size"));
        assert_eq!(field(&|o| o.eye_split_limit = 65), Err("eye_split_limit"));
        assert_eq!(
            field(&|o| o.pixel_filter.width = [0.0, 2.0]),
            Err("pixel_filter.width")
        );
        assert_eq!(
            field(&|o| o.background = [0.0, -1.0, 0.0]),
            Err("background")
        );
        assert_eq!(field(&|o| o.light_samples = 0), Err("light_samples"));
        for t in [0.0, -0.5, 1.01, f32::NAN] {
            assert_eq!(
                field(&|o| o.opacity_threshold = t),
                Err("opacity_threshold")
            );
        }
        assert_eq!(field(&|o| o.opacity_threshold = 1.0), Ok(()));
        // 4096-pixel buckets at 64×64 samples cannot be held.
        assert_eq!(
            field(&|o| {
                o.bucket_size = 4096;
                o.pixel_samples = [64, 64];
            }),
            Err("bucket_size")
        );
    }
}

#[cfg(test)]
mod budget_tests {
    use super::*;
    use crate::description::Primitive;

    #[test]
    fn costs_count_faces_and_budgets_name_their_flag() {
        let mesh = Primitive::PolygonMesh {
            points: Vec::new(),
            face_vertex_counts: vec![3, 4, 5, 200_000],
            face_vertex_indices: Vec::new(),
            normals: None,
            st: None,
            st_indices: None,
            st1: None,
            colors: None,
        };
        let cost = Cost::of_primitive(&mesh);
        assert_eq!(cost.primitives, 1 + 1 + 3 + 199_998);
        assert_eq!(cost.triangles, 1 + 2 + 3 + 199_998);
        let budget = Budget {
            max_primitives: 1000,
            ..Budget::default()
        };
        let e = budget.check(cost).unwrap_err();
        assert!(e.contains("--max-primitives") && e.contains("1000"), "{e}");
        // Millions of tiny objects are refused by their number.
        let many = Cost {
            objects: DEFAULT_MAX_OBJECTS + 1,
            ..Cost::default()
        };
        let e = Budget::default().check(many).unwrap_err();
        assert!(e.contains("--max-objects"), "{e}");
        assert_eq!(budget.check(Cost::default()), Ok(()));
        let mut o = Options::default();
        assert_eq!(Budget::default().check_micropolygons(&o), Ok(()));
        o.resolution = [16384, 16384];
        o.shading_rate = 0.01;
        let e = Budget::default().check_micropolygons(&o).unwrap_err();
        assert!(e.contains("--max-micropolygons"), "{e}");
    }
}
