//! The whole pipeline behind one call: scene description in, frame and statistics out.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;

use reyes_scene::limits::{check_options, OptionError};
use reyes_scene::{Output, SceneDescription};

use crate::buckets::render_buckets;
use crate::film::output::{write, ExrChannels, OutputError};
use crate::film::Image;
use crate::grid::Grid;
use crate::hiding::Aovs;
use crate::raytrace::{EmbreeError, Occluders, Surfaces};
use crate::scene::{Scene, SceneCache, SceneError};
use crate::shading::{displace, Light, Visibility};
use crate::stats::{peak_rss_bytes, Stats};

/// A render that could not be done.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The scene cannot be rendered as described.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The thread pool could not be made.
    #[error("cannot start {threads} render threads: {message}")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// What failed.
        message: String,
    },
    /// An output file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// An option is outside its limits (which bound the memory a render may take).
    #[error("option {0}")]
    Options(#[from] OptionError),
    /// The shadow rays' scene could not be built.
    #[error(transparent)]
    Shadows(#[from] EmbreeError),
    /// A finished output could not be moved from its temporary name to its own.
    #[error("{path}: cannot write: {message}")]
    Rename {
        /// The output.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// The AOVs the outputs of a scene ask for.
pub fn aovs_for(outputs: &[Output]) -> Aovs {
    Aovs {
        normal: outputs.iter().any(|o| o.aovs.iter().any(|a| a == "N")),
    }
}

/// Renders `desc` on `threads` threads (all cores when `None`), calling `progress` with the
/// number of buckets once and then after every bucket.
pub fn render(
    desc: &SceneDescription,
    aovs: Aovs,
    threads: Option<usize>,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Image, Stats), RenderError> {
    Renderer::new(threads)?.render(desc, aovs, progress)
}

/// A renderer kept from one frame of a sequence to the next: its thread pool, and the
/// textures and OpenSubdiv patch tables the frames share ([`SceneCache`]), so a turntable or
/// an animation pays for them once. Each frame is the image [`render`] gives for it alone.
pub struct Renderer {
    pool: rayon::ThreadPool,
    cache: SceneCache,
}

impl Renderer {
    /// A renderer on `threads` threads (all cores when `None`).
    pub fn new(threads: Option<usize>) -> Result<Renderer, RenderError> {
        let mut builder = rayon::ThreadPoolBuilder::new();
        if let Some(n) = threads {
            builder = builder.num_threads(n.max(1));
        }
        let pool = builder.build().map_err(|e| RenderError::Threads {
            threads: threads.unwrap_or(0),
            message: e.to_string(),
        })?;
        Ok(Renderer {
            pool,
            cache: SceneCache::default(),
        })
    }

    /// Renders `desc`, calling `progress` with the number of buckets once and then after
    /// every bucket.
    pub fn render(
        &mut self,
        desc: &SceneDescription,
        aovs: Aovs,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<(Image, Stats), RenderError> {
        check_options(&desc.options)?;
        let t = Instant::now();
        let scene = Scene::build_cached(desc, &mut self.cache)?;
        let setup_time = t.elapsed();
        render_scene(&scene, aovs, &self.pool, progress).map(|(frame, mut stats)| {
            stats.setup_time = setup_time;
            (frame, stats)
        })
    }
}

/// Renders an already built scene on `pool`.
pub fn render_scene(
    scene: &Scene,
    aovs: Aovs,
    pool: &rayon::ThreadPool,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Image, Stats), RenderError> {
    let o = &scene.options;
    check_options(o)?;
    let size = o.bucket_size.max(1);
    let total = (o.resolution[0].div_ceil(size) * o.resolution[1].div_ceil(size)) as u64;
    let done = std::sync::atomic::AtomicU64::new(0);
    progress(0, total);
    let (lights, occluders) = shadowed_lights(scene, pool.current_num_threads())?;
    let t = Instant::now();
    let (frame, mut stats) = pool.install(|| {
        render_buckets(scene, &lights, aovs, &|| {
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(n, total);
        })
    });
    stats.render_time = t.elapsed();
    if let Some(o) = occluders {
        stats.bvh_triangles = o.triangles() as u64;
        stats.bvh_bytes = o.bytes();
        stats.bvh_build_time = o.build_time;
    }
    stats.subdivision_patches = scene.subdivision.patches;
    stats.patch_table_time = scene.subdivision.patch_table_time;
    stats.warnings.splice(0..0, scene.warnings.iter().cloned());
    stats.texture_bytes = scene.texture_bytes;
    stats.texture_images = scene.texture_images;
    stats.covered_pixels = frame.rgba.iter().map(|p| p[3] as f64).sum();
    stats.peak_rss_bytes = peak_rss_bytes();
    Ok((frame, stats))
}

/// The scene's lights, those with shadows sharing one BVH of the scene built here (once per
/// frame, before any bucket runs; displaced as the objects' displacement shaders say), and the
/// BVH for its figures (`None` when no light casts shadows). Embree builds it on `threads`
/// threads (those the buckets render on).
fn shadowed_lights(
    scene: &Scene,
    threads: usize,
) -> Result<(Vec<Light>, Option<Arc<Occluders>>), EmbreeError> {
    if !scene.lights.iter().any(Light::casts_shadows) {
        return Ok((scene.lights.clone(), None));
    }
    let displace_grid = |grid: &mut Grid| {
        if let Some(d) = &scene.objects[grid.object as usize].displacement {
            displace(grid, d.as_ref());
        }
    };
    let surfaces = Surfaces {
        primitives: &scene.primitives,
        transmission: scene
            .objects
            .iter()
            .map(|o| Vec3::ONE - o.opacity)
            .collect(),
        shaders: scene.objects.iter().map(|o| o.surface.clone()).collect(),
        camera: &scene.camera,
        displace: &displace_grid,
    };
    let occluders = Arc::new(Occluders::build(&surfaces, threads)?);
    let visibility: Arc<dyn Visibility> = occluders.clone();
    let lights = scene
        .lights
        .iter()
        .map(|l| l.clone().with_visibility(&visibility))
        .collect();
    Ok((lights, Some(occluders)))
}

/// Writes `frame` to every output. EXR files get `Z` and `N.X/N.Y/N.Z` when the output asks.
/// Each file is written under a temporary name beside it and then renamed, so a render that
/// is killed or fails leaves no half-written image under the output's name (a frame of a
/// sequence is either there whole or missing, which `--skip-existing` relies on).
pub fn write_outputs(
    frame: &Image,
    outputs: &[Output],
    background: [f32; 3],
) -> Result<(), RenderError> {
    for out in outputs {
        let normal = out.aovs.iter().any(|a| a == "N") && frame.aov_stride == 3;
        let channels = ExrChannels {
            z: out.aovs.iter().any(|a| a == "Z"),
            aov_names: if normal {
                vec!["N.X".into(), "N.Y".into(), "N.Z".into()]
            } else {
                Vec::new()
            },
            half: out.half_float,
            compression: out.compression,
        };
        let partial = partial_path(&out.path);
        let shown = out.path.display().to_string();
        let written = write(frame, &partial, &channels, background == [0.0; 3]).map_err(|e| {
            // Name the output, not the temporary file.
            match e {
                OutputError::Exr { message, .. } => OutputError::Exr {
                    path: shown.clone(),
                    message,
                },
                OutputError::Png { message, .. } => OutputError::Png {
                    path: shown.clone(),
                    message,
                },
                OutputError::DeepExr { message, .. } => OutputError::DeepExr {
                    path: shown.clone(),
                    message,
                },
                other => other,
            }
        });
        let result = written.map_err(RenderError::from).and_then(|()| {
            std::fs::rename(&partial, &out.path).map_err(|e| RenderError::Rename {
                path: shown.clone(),
                message: e.to_string(),
            })
        });
        if result.is_err() {
            let _ = std::fs::remove_file(&partial);
        }
        result?;
    }
    Ok(())
}

/// The temporary name an output is written under before it is renamed: hidden, beside it (so
/// the rename stays on one filesystem), with this process's id, ending in the output's own
/// extension (which picks the format; `.deep.exr` whole).
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path
        .file_stem()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut ext = path
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default();
    if crate::film::deep::is_deep_path(path) {
        name.truncate(name.len() - ".deep".len());
        ext.insert_str(0, "deep.");
    }
    path.with_file_name(format!(".{name}.partial-{}.{ext}", std::process::id()))
}
