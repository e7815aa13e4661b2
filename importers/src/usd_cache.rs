//! Converted USD frames kept in a folder, so that a stage is converted once and rendered many
//! times: `reyes submit` converts a sequence's frames in one job before the array starts
//! (`reyes render --usd-cache DIR --convert-only`), and every task then reads its frames from
//! the folder instead of running the converter (the farm's nodes need no Python or usd-core).
//!
//! An entry holds one frame as the converter wrote it (`scene.json`, its buffer and the
//! textures extracted from a `.usdz`), the converter's report, and a key: the stage's path, the
//! frame's time code and shutter, the camera, the object budget, this build's version and a
//! fingerprint of the converter script.
//! An entry is used only when its key is the one asked for, so a frame converted with another
//! shutter or camera is converted again; the key is written last, so an entry a crash left
//! half-written is never read. A frame read from an entry is the scene a conversion gives:
//! both go through the same reading of the converter's files.
//!
//! The key does not hold the stage's layers' contents: a stage edited after its frames were
//! converted renders the old frames until they are converted again (`--convert-only` always
//! converts afresh, and `reyes submit` runs it at every submission).

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::error::ImportError;
use crate::scene::SceneDescription;
use crate::usd::{self, StageReport, UsdJob, UsdOptions};

/// A folder of converted frames of USD stages.
#[derive(Debug, Clone, PartialEq)]
pub struct UsdCache {
    dir: PathBuf,
}

/// Whether a conversion may use the frames already in the folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refresh {
    /// Use an entry whose key matches; convert the others.
    Missing,
    /// Convert every frame again (the stage may have changed).
    All,
}

impl UsdCache {
    /// The cache in `dir` (created when the first frame is stored).
    pub fn new(dir: &Path) -> UsdCache {
        UsdCache {
            dir: dir.to_path_buf(),
        }
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The scenes of the stage at `path` at each of `jobs`, in order: read from their entries
    /// where the key matches (unless `refresh` says all), the rest converted in one run of the
    /// converter and stored. Errors name the stage, or the cache folder when it cannot be
    /// written.
    pub fn read_batch(
        &self,
        path: &Path,
        options: &UsdOptions,
        jobs: &[UsdJob],
        refresh: Refresh,
    ) -> Result<Vec<(SceneDescription, StageReport)>, ImportError> {
        let keys: Vec<String> = jobs.iter().map(|job| key(path, options, job)).collect();
        let entries: Vec<PathBuf> = jobs.iter().map(|job| self.entry(job)).collect();
        let missing: Vec<usize> = (0..jobs.len())
            .filter(|&i| refresh == Refresh::All || !holds(&entries[i], &keys[i]))
            .collect();
        if !missing.is_empty() {
            self.convert(path, options, jobs, &missing, &entries, &keys)?;
        }
        entries
            .iter()
            .map(|entry| {
                let report = read_report(&entry.join(REPORT), path)?;
                usd::read_converted(path, &entry.join(SCENE), report, entry)
            })
            .collect()
    }

    /// Converts the jobs at `missing` into a folder of their own inside the cache, then puts
    /// each in place of its entry.
    fn convert(
        &self,
        path: &Path,
        options: &UsdOptions,
        jobs: &[UsdJob],
        missing: &[usize],
        entries: &[PathBuf],
        keys: &[String],
    ) -> Result<(), ImportError> {
        let io = |at: &Path| {
            let at = at.to_path_buf();
            move |source| ImportError::Io { path: at, source }
        };
        std::fs::create_dir_all(&self.dir).map_err(io(&self.dir))?;
        let work = tempfile::Builder::new()
            .prefix(".converting-")
            .tempdir_in(&self.dir)
            .map_err(io(&self.dir))?;
        let outputs: Vec<(UsdJob, PathBuf)> = missing
            .iter()
            .map(|&i| (jobs[i], work.path().join(format!("{i}")).join(SCENE)))
            .collect();
        let reports = usd::convert_batch(path, options, &outputs)?;
        for ((&i, (_, scene)), report) in missing.iter().zip(&outputs).zip(reports) {
            let fresh = scene.parent().expect("a folder per job");
            let report_path = fresh.join(REPORT);
            let text = serde_json::to_string(&report).expect("a report serialises");
            std::fs::write(&report_path, text).map_err(io(&report_path))?;
            let key_path = fresh.join(KEY);
            std::fs::write(&key_path, &keys[i]).map_err(io(&key_path))?;
            let entry = &entries[i];
            if entry.exists() {
                std::fs::remove_dir_all(entry).map_err(io(entry))?;
            }
            std::fs::rename(fresh, entry).map_err(io(entry))?;
        }
        Ok(())
    }

    /// The folder of one frame's entry: named by its time code (`frame-12`, `frame-12.5`;
    /// `start` when the stage decides), so a folder is readable by a person.
    fn entry(&self, job: &UsdJob) -> PathBuf {
        let name = match job.frame {
            Some(frame) => format!("frame-{frame}"),
            None => "start".to_string(),
        };
        self.dir.join(name)
    }
}

/// The scenes of the stage at `path` at each of `jobs`, through the cache in `cache` when one
/// is given (frames found there are not converted again), else converted in a temporary
/// folder: what every reader of a stage calls, so `--usd-cache` means the same everywhere.
pub fn read_batch(
    cache: Option<&Path>,
    path: &Path,
    options: &UsdOptions,
    jobs: &[UsdJob],
) -> Result<Vec<(SceneDescription, StageReport)>, ImportError> {
    match cache {
        Some(dir) => UsdCache::new(dir).read_batch(path, options, jobs, Refresh::Missing),
        None => usd::read_batch(path, options, jobs),
    }
}

/// The converted scene in an entry.
const SCENE: &str = "scene.json";
/// The converter's report in an entry.
const REPORT: &str = "report.json";
/// The entry's key, written last.
const KEY: &str = "key.json";

/// What a frame's conversion depends on besides the stage's contents, as one line of JSON.
fn key(path: &Path, options: &UsdOptions, job: &UsdJob) -> String {
    let stage = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    json!({
        "reyes": env!("CARGO_PKG_VERSION"),
        "converter": fingerprint(usd::SCRIPT),
        "skin_module": fingerprint(usd::SKIN_MODULE),
        "stage": stage,
        "frame": job.frame,
        "shutter_seconds": job.shutter_seconds,
        "shutter": options.shutter,
        "default_frame": options.frame,
        "camera": options.camera,
        "max_objects": options.max_objects,
    })
    .to_string()
}

/// A fingerprint of a converter script (64-bit FNV-1a of its text), so frames converted by
/// another version of it are converted again.
fn fingerprint(text: &str) -> String {
    let hash = text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    format!("{hash:016x}")
}

/// Whether the entry is whole and converted for `key`.
fn holds(entry: &Path, key: &str) -> bool {
    std::fs::read_to_string(entry.join(KEY)).is_ok_and(|k| k == key)
}

/// An entry's report, read back.
fn read_report(report: &Path, stage: &Path) -> Result<StageReport, ImportError> {
    let text = crate::files::read_text_lossy(report, crate::files::Kind::Text)?;
    serde_json::from_str(&text).map_err(|e| ImportError::Invalid {
        path: stage.to_path_buf(),
        location: format!("converted frame {}", report.display()),
        message: format!("the cached report does not read ({e}): convert the frames again"),
    })
}
