//! What the importer tests share: where the shared assets are, and the skip when they are not
//! there. The same rule as the renderer's `tests/common/mod.rs` (`shared_dir`, `shared`), kept
//! as a copy because the two crates' tests cannot share a module.
#![allow(dead_code)]

use std::path::PathBuf;

/// The shared folder (`../shared` beside the checkout, holding `assets/` and `cases/`), or
/// `None` when it is not there: a clone without the shared assets still runs every test that
/// does not need them, and those that do skip (see [`shared`]) instead of panicking.
///
/// `REYES_SHARED_DIR` overrides where it is looked for, so the skips can be seen on a machine
/// that has the folder: `REYES_SHARED_DIR=/nonexistent cargo nextest run`. (Case and scene
/// files that name `../shared` themselves still resolve it from their own folder.)
pub fn shared_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("REYES_SHARED_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared")));
    dir.is_dir().then_some(dir)
}

/// `../shared/SUB` (`sub` is e.g. `"assets"` or `"cases"`), or `None` after one line on stderr
/// saying what is missing, so a test that needs it returns early and passes:
/// `let Some(assets) = common::shared("assets") else { return };`.
pub fn shared(sub: &str) -> Option<PathBuf> {
    let path = shared_dir().map(|d| d.join(sub)).filter(|p| p.exists());
    if path.is_none() {
        eprintln!("skipped: ../shared/{sub} not found (a clone without the shared assets)");
    }
    path
}

/// `../shared/SUB`, for helpers called by tests that checked [`shared`] first.
pub fn shared_path(sub: &str) -> PathBuf {
    shared_dir()
        .expect("the test checks common::shared first")
        .join(sub)
}
