//! What a native scene costs with its includes expanded, counted before anything is
//! expanded: a file that includes a file eight times, which includes another eight times, and
//! so on, costs exponentially more than its size, and is refused from the few files it reads
//! rather than after expanding them.
//!
//! Each file of the include graph is read once (the load's `probed` costs); its cost is its own
//! primitives, counted from the raw arrays' declared lengths (a lower bound of what the
//! renderer makes of them: one per patch and mesh face, exact for triangles), plus the costs of
//! its includes, a glTF or OBJ asset by loading it (once, kept for the expansion). Files that
//! cannot be read or parsed, and cycles, cost nothing here: the expansion reports them.

use std::path::{Path, PathBuf};

use super::raw::{RawPrimitive, RawPrimitiveKind, RawScene};
use super::{file_key, is_native, Ctx, Res, MAX_INCLUDE_DEPTH};
use crate::patches;
use crate::scene::limits::{Cost, ONE_OBJECT};

/// The cost of a raw primitive from its arrays' declared lengths.
fn raw_cost(p: &RawPrimitive) -> Cost {
    let len = |a: Option<u64>| a.unwrap_or(0);
    let points = len(p.points.as_ref().map(|a| a.declared_len()));
    match p.kind {
        RawPrimitiveKind::BicubicPatches | RawPrimitiveKind::BicubicPatchMesh => Cost {
            primitives: points / 16,
            triangles: 0,
            objects: 0,
        },
        RawPrimitiveKind::BilinearPatches => Cost {
            primitives: points / 4,
            triangles: 0,
            objects: 0,
        },
        RawPrimitiveKind::PolygonMesh | RawPrimitiveKind::SubdivisionMesh => {
            let faces = len(p.face_vertex_counts.as_ref().map(|a| a.declared_len()));
            let indices = len(p.face_vertex_indices.as_ref().map(|a| a.declared_len()));
            Cost {
                primitives: faces,
                triangles: indices.saturating_sub(2 * faces),
                objects: 0,
            }
        }
        RawPrimitiveKind::PatchFile => Cost::default(),
    }
}

impl Ctx {
    /// Refuses the scene `raw` (this file's objects) when it and everything it includes would
    /// expand past the load's budget; the error names the budget and its flag.
    pub(super) fn check_expansion(&self, raw: &RawScene) -> Res<()> {
        let mut chain = self.chain.clone();
        let cost = self.raw_scene_cost(raw, &self.dir, &mut chain);
        self.limits
            .budget
            .check(cost)
            .map_err(|e| self.err("objects", format!("with its includes expanded, {e}")))
    }

    /// The cost of a parsed file in folder `dir` whose include chain is `chain`.
    fn raw_scene_cost(&self, raw: &RawScene, dir: &Path, chain: &mut Vec<PathBuf>) -> Cost {
        raw.objects.iter().fold(Cost::default(), |cost, o| {
            // An object with a primitive is one; an include places the included file's.
            let own = o
                .primitive
                .as_ref()
                .map_or(Cost::default(), |p| raw_cost(p) + ONE_OBJECT);
            let included = o
                .include
                .as_deref()
                .filter(|f| !f.is_empty())
                .map_or(Cost::default(), |f| self.file_cost(&dir.join(f), f, chain));
            cost + own + included
        })
    }

    /// The cost of the file at `path` (named `file` by its includer), each file counted once.
    fn file_cost(&self, path: &Path, file: &str, chain: &mut Vec<PathBuf>) -> Cost {
        let key = file_key(path);
        if let Some(&cost) = self.limits.probed.borrow().get(&key) {
            return cost;
        }
        let cost = if !is_native(path) {
            self.included(path, file, "objects")
                .map_or(Cost::default(), |(_, cost)| cost)
        } else if chain.contains(&key) || chain.len() >= MAX_INCLUDE_DEPTH {
            return Cost::default();
        } else {
            let parsed = patches::read_text(path)
                .ok()
                .and_then(|text| serde_json::from_str::<RawScene>(&text).ok());
            let Some(raw) = parsed else {
                return Cost::default();
            };
            chain.push(key.clone());
            let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
            let cost = self.raw_scene_cost(&raw, &dir, chain);
            chain.pop();
            cost
        };
        self.limits.probed.borrow_mut().insert(key, cost);
        cost
    }
}
