//! Reference tests: every case in `tests/cases/` (format `reyes-case/1`) rendered by reyes and
//! compared with its Cycles reference in `tests/reference/NAME.exr` by mean FLIP and PSNR
//! against the case's tolerance. References are made with Blender by
//! `tools/blender_reference.py` (README, "Reference images") and committed, so these tests
//! need no Blender.
//!
//! A case may say `"expect": {"fails_until": ["shadows", ...]}`: the features it waits on.
//! Such a case must fail its comparison; once it passes, the test fails and says so, so the
//! mark is removed (one line in the case file) and the case guards the feature from then on.
//! The perturbation tests show the tolerances catch a doubled light, a double sRGB encoding, a
//! mirrored image, a missing shadow and a missing texture.
//! Every run writes a report (reference | reyes | FLIP error map per case, and index.html) to
//! `target/reference-report/` (or `$REYES_REFERENCE_REPORT`) and prints its path.

mod common;
mod comparison;

use std::path::{Path, PathBuf};

use comparison::report::{self, Entry, Outcome};
use comparison::{compare, misses, Comparison, Image};
use reyes::hiding::Aovs;
use reyes_importers::case::{case_scene, read_case, Case};
use reyes_scene::{Light, SceneDescription};

/// The features cases may wait on (`expect.fails_until`), so a typo cannot hide a case.
const FEATURES: &[&str] = &[
    "alpha",
    "area-lights",
    "depth-of-field",
    "motion-blur",
    "shadows",
    "subdivision",
    "textures",
    "usd",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn case_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("tests/cases"))
        .expect("tests/cases")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    files
}

/// Whether a case reads the shared assets: the case file names them, or the scene it names
/// does. Such cases are skipped on a clone without `../shared`.
fn needs_shared_assets(path: &Path) -> bool {
    let names_shared =
        |p: &Path| std::fs::read_to_string(p).is_ok_and(|text| text.contains("/shared/assets/"));
    let scene = std::fs::read_to_string(path)
        .ok()
        .and_then(|text| serde_json::from_str::<serde_json::Value>(&text).ok())
        .and_then(|v| v["scene"].as_str().map(|s| path.parent().unwrap().join(s)));
    names_shared(path) || scene.is_some_and(|s| names_shared(&s))
}

/// The case files to compare: all of them, or (on a clone without `../shared`, with one note
/// on stderr) those that need no shared asset.
fn runnable_case_files() -> Vec<PathBuf> {
    let files = case_files();
    if common::shared_dir().is_some_and(|d| d.join("assets").is_dir()) {
        return files;
    }
    let (skipped, kept): (Vec<PathBuf>, Vec<PathBuf>) =
        files.into_iter().partition(|p| needs_shared_assets(p));
    let names: Vec<String> = skipped
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    eprintln!(
        "skipped: {} cases that read ../shared/assets, not found (a clone without the shared \
         assets): {}",
        names.len(),
        names.join(", ")
    );
    kept
}

fn reference_path(case: &Case) -> PathBuf {
    root()
        .join("tests/reference")
        .join(format!("{}.exr", case.name))
}

fn report_dir() -> PathBuf {
    std::env::var_os("REYES_REFERENCE_REPORT")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target/reference-report"))
}

fn read(path: &Path) -> Case {
    read_case(path).unwrap_or_else(|e| panic!("{e}"))
}

/// What the bookkeeping needs of a case, read from its JSON directly: a case that waits on a
/// feature may use fields this reader rejects until the feature lands (a `rect` light).
struct Plain {
    name: String,
    resolution: [u32; 2],
    fails_until: Vec<String>,
    flip_mean: Option<f32>,
}

fn read_plain(path: &Path) -> Plain {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let v: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let strings = |v: &serde_json::Value| -> Vec<String> {
        v.as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|s| s.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default()
    };
    Plain {
        name: v["name"].as_str().unwrap_or_default().to_string(),
        resolution: [
            v["resolution"][0].as_u64().unwrap_or(0) as u32,
            v["resolution"][1].as_u64().unwrap_or(0) as u32,
        ],
        fails_until: strings(&v["expect"]["fails_until"]),
        flip_mean: v["tolerance"]["flip_mean"].as_f64().map(|f| f as f32),
    }
}

fn render(desc: &SceneDescription) -> Result<Image, String> {
    let (frame, _) = reyes::render::render(desc, Aovs { normal: false }, None, &|_, _| {})
        .map_err(|e| e.to_string())?;
    Ok(Image::from_frame(&frame))
}

/// Renders a case with reyes (the case applied to its scene, `edit` applied after).
fn render_case(case: &Case, edit: impl FnOnce(&mut SceneDescription)) -> Result<Image, String> {
    let (mut desc, _warnings) = case_scene(case).map_err(|e| e.to_string())?;
    edit(&mut desc);
    render(&desc)
}

fn reference(case: &Case) -> Image {
    Image::read_exr(&reference_path(case)).unwrap_or_else(|e| panic!("{e}"))
}

fn tolerance_text(case: &Case) -> String {
    let mut parts = Vec::new();
    if let Some(f) = case.tolerance.flip_mean {
        parts.push(format!("FLIP ≤ {f}"));
    }
    if let Some(p) = case.tolerance.psnr_db {
        parts.push(format!("PSNR ≥ {p} dB"));
    }
    parts.join(", ")
}

/// Compares one case and writes its panels into `dir`.
fn run_case(path: &Path, dir: &Path) -> Entry {
    let case = match read_case(path) {
        Ok(case) => case,
        Err(e) => {
            let plain = read_plain(path);
            let waiting = !plain.fails_until.is_empty();
            return Entry {
                name: plain.name,
                case_path: path.strip_prefix(root()).unwrap_or(path).to_path_buf(),
                outcome: if waiting {
                    Outcome::ExpectedFail
                } else {
                    Outcome::Fail
                },
                comparison: None,
                tolerance: String::new(),
                fails_until: plain.fails_until,
                detail: format!("reyes cannot read it: {e}"),
            };
        }
    };
    let waiting = !case.fails_until.is_empty();
    let mut entry = Entry {
        name: case.name.clone(),
        case_path: path.strip_prefix(root()).unwrap_or(path).to_path_buf(),
        outcome: Outcome::Fail,
        comparison: None,
        tolerance: tolerance_text(&case),
        fails_until: case.fails_until.clone(),
        detail: String::new(),
    };
    let ours = match render_case(&case, |_| {}) {
        Ok(image) => image,
        Err(e) => {
            entry.outcome = if waiting {
                Outcome::ExpectedFail
            } else {
                Outcome::Fail
            };
            entry.detail = format!("reyes cannot render it: {e}");
            return entry;
        }
    };
    let reference = reference(&case);
    let comparison = match compare(&reference, &ours) {
        Ok(c) => c,
        Err(e) => {
            entry.detail = e;
            return entry;
        }
    };
    if let Err(e) = report::write_panels(dir, &case.name, &reference, &ours, &comparison) {
        entry.detail = format!("(no panels: {e}) ");
    }
    let missed = misses(&comparison, &case.tolerance);
    entry.outcome = match (missed.is_empty(), waiting) {
        (true, false) => Outcome::Pass,
        (false, false) => Outcome::Fail,
        (false, true) => Outcome::ExpectedFail,
        (true, true) => Outcome::UnexpectedPass,
    };
    entry.detail += &if entry.outcome == Outcome::UnexpectedPass {
        format!(
            "passes now: remove `expect` (fails_until {:?}) from {}",
            case.fails_until,
            path.display()
        )
    } else {
        missed.join("; ")
    };
    entry.comparison = Some(comparison);
    entry
}

#[test]
fn every_case_matches_its_cycles_reference() {
    let dir = report_dir();
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let entries: Vec<Entry> = runnable_case_files()
        .iter()
        .map(|p| run_case(p, &dir))
        .collect();
    let index = report::write_index(&dir, &entries).unwrap_or_else(|e| panic!("{e}"));
    let mut bad = Vec::new();
    for e in &entries {
        let figures = e
            .comparison
            .as_ref()
            .map(|c| format!("FLIP {:.4}, PSNR {:.2} dB", c.flip_mean, c.psnr_db))
            .unwrap_or_default();
        println!("{:<40} {:<16?} {figures} {}", e.name, e.outcome, e.detail);
        if !e.outcome.is_ok() {
            bad.push(format!(
                "{}: {:?}: {} {}",
                e.name, e.outcome, figures, e.detail
            ));
        }
    }
    println!("report: {}", index.display());
    assert!(
        bad.is_empty(),
        "{} of {} reference cases went wrong (report: {}):\n{}",
        bad.len(),
        entries.len(),
        index.display(),
        bad.join("\n")
    );
}

#[test]
fn every_case_has_a_reference_of_its_size_and_known_features() {
    let files = case_files();
    assert!(files.len() >= 16, "only {} cases", files.len());
    let mut names = Vec::new();
    for path in &files {
        let case = read_plain(path);
        let stem = path.file_stem().unwrap().to_string_lossy();
        assert_eq!(
            case.name,
            stem,
            "{}: name and file name differ",
            path.display()
        );
        for f in &case.fails_until {
            assert!(
                FEATURES.contains(&f.as_str()),
                "{}: unknown feature {f:?}",
                path.display()
            );
        }
        assert!(
            case.flip_mean.is_some(),
            "{}: no flip_mean tolerance",
            path.display()
        );
        if case.fails_until.is_empty() {
            // A case expected to pass must read cleanly: no field of it may be ignored.
            let read = read(path);
            assert!(read.warnings.is_empty(), "{:?}", read.warnings);
        }
        let exr = root()
            .join("tests/reference")
            .join(format!("{}.exr", case.name));
        let reference = Image::read_exr(&exr).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            [reference.width as u32, reference.height as u32],
            case.resolution,
            "{}",
            exr.display()
        );
        assert!(reference.rgb.iter().flatten().all(|c| c.is_finite()));
        names.push(format!("{}.exr", case.name));
    }
    for entry in std::fs::read_dir(root().join("tests/reference")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".exr") {
            assert!(names.contains(&name), "tests/reference/{name} has no case");
        }
    }
}

/// The case the perturbation tests start from: it passes, so every failure below is the
/// perturbation's doing.
fn passing_case() -> (Case, Image, Image) {
    let case = read(&root().join("tests/cases/teapot-patches.json"));
    assert!(case.fails_until.is_empty());
    let reference = reference(&case);
    let ours = render_case(&case, |_| {}).unwrap();
    let c = compare(&reference, &ours).unwrap();
    assert!(misses(&c, &case.tolerance).is_empty(), "{c:?}");
    (case, reference, ours)
}

fn assert_caught(what: &str, case: &Case, c: &Comparison) {
    let missed = misses(c, &case.tolerance);
    println!(
        "{what}: FLIP {:.4}, PSNR {:.2} dB: {missed:?}",
        c.flip_mean, c.psnr_db
    );
    assert!(
        !missed.is_empty(),
        "{what} passes {}'s tolerance: FLIP {:.4}, PSNR {:.2} dB",
        case.name,
        c.flip_mean,
        c.psnr_db
    );
}

#[test]
fn tolerances_catch_wrong_light_units_gamma_and_axes() {
    let (case, reference, ours) = passing_case();
    let doubled = render_case(&case, |desc| {
        for light in &mut desc.lights {
            match light {
                Light::Point { power_w, .. }
                | Light::Spot { power_w, .. }
                | Light::Rect { power_w, .. }
                | Light::Disk { power_w, .. } => *power_w *= 2.0,
                Light::Distant { irradiance, .. } => *irradiance *= 2.0,
                Light::Dome { strength, .. } => *strength *= 2.0,
            }
        }
    })
    .unwrap();
    assert_caught(
        "lights doubled",
        &case,
        &compare(&reference, &doubled).unwrap(),
    );
    let key_only_doubled = render_case(&case, |desc| {
        if let Some(Light::Point { power_w, .. }) = desc.lights.first_mut() {
            *power_w *= 2.0;
        }
    })
    .unwrap();
    assert_caught(
        "key light doubled",
        &case,
        &compare(&reference, &key_only_doubled).unwrap(),
    );
    let gamma = ours.map(reyes::film::output::srgb_encode);
    assert_caught(
        "sRGB-encoded twice",
        &case,
        &compare(&reference, &gamma).unwrap(),
    );
    assert_caught(
        "mirrored",
        &case,
        &compare(&reference, &ours.mirrored()).unwrap(),
    );
}

#[test]
fn tolerances_catch_a_missing_shadow() {
    // Two Cycles references of one scene that differ only in the spot light's shadow.
    let shadowed = read(&root().join("tests/cases/spot-light-shadow.json"));
    let unshadowed = read(&root().join("tests/cases/spot-light.json"));
    let c = compare(&reference(&shadowed), &reference(&unshadowed)).unwrap();
    assert_caught("shadow missing", &shadowed, &c);
}

#[test]
fn tolerances_catch_a_missing_texture() {
    // Cycles' render of each textured case with every image texture unlinked (made by
    // `tools/blender_reference.py --untextured`): what a renderer ignoring textures shows.
    for name in ["boxtextured", "duck-textured"] {
        let case = read(&root().join(format!("tests/cases/{name}.json")));
        let untextured = root().join(format!("tests/reference/perturbed/{name}-untextured.exr"));
        let untextured = Image::read_exr(&untextured).unwrap_or_else(|e| panic!("{e}"));
        let c = compare(&reference(&case), &untextured).unwrap();
        assert_caught("texture missing", &case, &c);
    }
}
