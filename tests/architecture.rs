//! The architecture's one-way flow, checked on the source (docs/architecture.md draws it):
//! every stage of the renderer library names only the stages below it, the library never names
//! the file readers (only the `reyes` binary does), and the scene description depends on glam
//! alone.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The library's modules from the ground up. A module may name modules of a lower rank only
/// (modules of the same rank are independent of each other).
const RANKS: &[(&str, u32)] = &[
    ("math", 0),
    ("grid", 0),
    ("camera", 1),
    ("texture", 1),
    ("primitives", 2),
    ("dicing", 3),
    ("shading", 3),
    ("raytrace", 4),
    ("hiding", 4),
    ("film", 5),
    ("scene", 5),
    ("stats", 5),
    ("buckets", 6),
    ("render", 7),
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file below `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("source folder") {
        let path = entry.expect("folder entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The library's source files with the top-level module each belongs to (the binary's files,
/// `main.rs` and `cli/`, and the crate root are left out).
fn library_files() -> Vec<(String, PathBuf)> {
    let src = root().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    files
        .into_iter()
        .filter_map(|f| {
            let rel = f.strip_prefix(&src).expect("under src").to_path_buf();
            let first = rel.components().next()?.as_os_str().to_string_lossy();
            let module = first.trim_end_matches(".rs").to_string();
            (!matches!(module.as_str(), "main" | "lib" | "cli")).then_some((module, f))
        })
        .collect()
}

/// The `crate::X` module names a line of code uses (comments are not code).
fn crate_paths(line: &str) -> Vec<String> {
    let code = line.trim_start();
    if code.starts_with("//") {
        return Vec::new();
    }
    code.match_indices("crate::")
        .map(|(at, _)| {
            code[at + 7..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect()
        })
        .collect()
}

#[test]
fn every_module_names_only_modules_below_it() {
    let ranks: BTreeMap<&str, u32> = RANKS.iter().copied().collect();
    let files = library_files();
    assert!(files.len() > 30, "found only {} library files", files.len());
    let mut upward = Vec::new();
    for (module, file) in &files {
        let rank = *ranks
            .get(module.as_str())
            .unwrap_or_else(|| panic!("module `{module}` has no rank in RANKS: give it one"));
        let text = std::fs::read_to_string(file).expect("source file");
        for (n, line) in text.lines().enumerate() {
            for used in crate_paths(line) {
                let used_rank = ranks.get(used.as_str()).copied().unwrap_or(u32::MAX);
                if used != *module && used_rank >= rank {
                    upward.push(format!(
                        "{}:{}: {module} names {used}",
                        file.display(),
                        n + 1
                    ));
                }
            }
        }
    }
    assert!(
        upward.is_empty(),
        "upward dependencies:\n{}",
        upward.join("\n")
    );
}

#[test]
fn crate_paths_are_read_from_code_only() {
    assert_eq!(
        crate_paths("use crate::grid::Grid; let x = crate::math::Rect::EMPTY;"),
        ["grid", "math"]
    );
    assert!(crate_paths("    //! see [`crate::scene::Scene`]").is_empty());
}

#[test]
fn the_library_does_not_name_the_file_readers() {
    let mut named = Vec::new();
    for (_, file) in library_files() {
        let text = std::fs::read_to_string(&file).expect("source file");
        if text.contains("reyes_importers") {
            named.push(file.display().to_string());
        }
    }
    let lib = std::fs::read_to_string(root().join("src/lib.rs")).expect("lib.rs");
    if lib.contains("reyes_importers") {
        named.push("src/lib.rs".into());
    }
    assert!(
        named.is_empty(),
        "library files naming reyes_importers: {named:?}"
    );
}

#[test]
fn the_scene_description_depends_on_glam_only() {
    let manifest =
        std::fs::read_to_string(root().join("importers/scene/Cargo.toml")).expect("Cargo.toml");
    let deps: Vec<&str> = manifest
        .split("[dependencies]")
        .nth(1)
        .expect("a [dependencies] table")
        .lines()
        .take_while(|l| !l.starts_with('['))
        .filter_map(|l| l.split(['=', '.']).next())
        .map(str::trim)
        .filter(|name| !name.is_empty() && !name.starts_with('#'))
        .collect();
    assert_eq!(deps, ["glam"]);
}
