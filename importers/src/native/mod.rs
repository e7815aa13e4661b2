//! The native JSON scene format, `"format": "reyes-scene/1"` (documented in
//! `docs/scene-format.md`).
//!
//! Reading happens in two passes. The first deserialises the text into `Raw*` mirror structs
//! (every struct denies unknown fields, every number must be finite) through
//! `serde_path_to_error`, so a syntax or type error names its JSON path. The second resolves
//! references (material names, external buffers, patch files), applies defaults and checks every
//! value, again naming the JSON path of whatever is wrong. Nothing is allocated from a count in
//! the file before that count has been checked against the data that backs it.

use crate::defaults;
use crate::patches;
use crate::scene::{Options, SceneDescription};
use crate::ImportError;
use glam::Vec3;
use serde::Deserialize;
use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use crate::files::References;
use crate::scene::limits::{Budget, Cost};

mod arrays;
mod camera;
mod deformation;
mod expansion;
mod lights;
mod materials;
mod objects;
mod options;
mod raw;
mod subdivision;
mod transform;

use raw::{v3, Num, RawScene};

/// The value of the required top-level `format` field.
pub const FORMAT: &str = "reyes-scene/1";

/// Reads a native scene file. It exists as the `.json` branch of [`crate::load_scene`].
pub fn read(path: &Path) -> Result<SceneDescription, ImportError> {
    parse(&patches::read_text(path)?, path)
}

/// As [`read`], with `shutter` (seconds) as the camera's shutter when the file gives none
/// (`None`: the format's default, `[0, 0]`). It exists for [`crate::LoadOptions::shutter`]:
/// a file that says how long its shutter is open keeps it, one that does not is blurred over
/// the interval asked for.
pub fn read_with_shutter(
    path: &Path,
    shutter: Option<[f32; 2]>,
) -> Result<SceneDescription, ImportError> {
    read_with_limits(path, shutter, References::Confined, Budget::default())
}

/// As [`read_with_shutter`], with the assets it includes read with `references` and the
/// whole expansion held to `budget`. It exists for [`crate::load_scene_with`].
pub fn read_with_limits(
    path: &Path,
    shutter: Option<[f32; 2]>,
    references: References,
    budget: Budget,
) -> Result<SceneDescription, ImportError> {
    let limits = Limits::new(references, budget);
    parse_in(
        &patches::read_text(path)?,
        path,
        Vec::new(),
        shutter,
        &limits,
    )
}

/// Most files deep an include chain may be (a scene including a scene including ...).
pub const MAX_INCLUDE_DEPTH: usize = 32;

/// What every file of one load shares: how the assets it includes are read, the budget the
/// whole expansion is held to, and each included file read so far (every file is read once
/// per load however often it is included, so a scene that includes a file many times over
/// costs its expansion, not its reading).
struct Limits {
    references: References,
    budget: Budget,
    included: RefCell<HashMap<PathBuf, (Rc<SceneDescription>, Cost)>>,
    /// What each native file costs with its includes expanded ([`expansion`]).
    probed: RefCell<HashMap<PathBuf, Cost>>,
}

impl Limits {
    fn new(references: References, budget: Budget) -> Rc<Limits> {
        Rc::new(Limits {
            references,
            budget,
            included: RefCell::new(HashMap::new()),
            probed: RefCell::new(HashMap::new()),
        })
    }
}

/// As [`read`], also saying whether the file's camera gives its own shutter: a sequence reads
/// the file once and then gives each frame its shutter ([`crate::sequence`]), which must not
/// replace one the file gives, as [`read_with_shutter`] does not. The assets it includes are
/// read with `references` and the whole expansion is held to `budget`.
pub fn read_with_own_shutter(
    path: &Path,
    references: References,
    budget: Budget,
) -> Result<(SceneDescription, bool), ImportError> {
    let text = patches::read_text(path)?;
    let limits = Limits::new(references, budget);
    let scene = parse_in(&text, path, Vec::new(), None, &limits)?;
    // The file parsed, so this second look at its camera cannot fail.
    let own = serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v.get("camera")?.get("shutter").cloned())
        .is_some_and(|s| !s.is_null());
    Ok((scene, own))
}

/// Parses native scene text; `path` names the file in messages and its folder anchors relative
/// paths (buffers, patch files, outputs). It exists so tests and tools can load a scene held in
/// memory.
pub fn parse(text: &str, path: &Path) -> Result<SceneDescription, ImportError> {
    let limits = Limits::new(References::Confined, Budget::default());
    parse_in(text, path, Vec::new(), None, &limits)
}

/// As [`parse`], for a file read while the files of `chain` (outermost first, as [`file_key`]
/// names them) are being read: it is how include cycles are found. `shutter` is the camera's
/// shutter when the file gives none; `limits` are shared by every file of the load.
fn parse_in(
    text: &str,
    path: &Path,
    mut chain: Vec<PathBuf>,
    shutter: Option<[f32; 2]>,
    limits: &Rc<Limits>,
) -> Result<SceneDescription, ImportError> {
    check_format(text, path)?;
    let mut de = serde_json::Deserializer::from_str(text);
    let raw: RawScene =
        serde_path_to_error::deserialize(&mut de).map_err(|e| serde_error(path, e))?;
    // Trailing content after the scene object is an error too.
    de.end().map_err(|e| ImportError::Invalid {
        path: path.to_path_buf(),
        location: "top level".to_string(),
        message: e.to_string(),
    })?;
    let outermost = chain.is_empty();
    let mut ctx = Ctx {
        file: path.to_path_buf(),
        dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        buffers: HashMap::new(),
        chain: {
            chain.push(file_key(path));
            chain
        },
        shutter,
        limits: Rc::clone(limits),
        cost: Cost::default(),
    };
    // Only includes multiply: a file without any is checked object by object as it is read.
    if outermost && raw.objects.iter().any(|o| o.include.is_some()) {
        ctx.check_expansion(&raw)?;
    }
    ctx.scene(raw)
}

/// The name a file has in an include chain: its canonical path, or (for a file that does not
/// exist, such as the path given to [`parse`] for text held in memory) its absolute path.
fn file_key(path: &Path) -> PathBuf {
    std::fs::canonicalize(path)
        .or_else(|_| std::path::absolute(path))
        .unwrap_or_else(|_| path.to_path_buf())
}

/// Whether `path` is read by this module when `load_scene` is given it.
fn is_native(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
}

/// Checks `format` before anything else, so a file of another format or version gets that
/// message rather than a complaint about a field it has and this version lacks.
fn check_format(text: &str, path: &Path) -> Result<(), ImportError> {
    #[derive(Deserialize)]
    struct Probe {
        format: Option<serde_json::Value>,
    }
    // A file that does not parse gets its syntax error, with a path, from the full pass.
    let Ok(probe) = serde_json::from_str::<Probe>(text) else {
        return Ok(());
    };
    let bad = |message: String| ImportError::Invalid {
        path: path.to_path_buf(),
        location: "format".to_string(),
        message,
    };
    match probe.format {
        None => Err(bad(format!(
            "missing field `format` (a native scene starts with \"format\": \"{FORMAT}\")"
        ))),
        Some(serde_json::Value::String(s)) if s == FORMAT => Ok(()),
        Some(other) => Err(bad(format!("expected \"{FORMAT}\", found {other}"))),
    }
}

/// Reads one light entry written in this format's `lights` form (a reference case's area and
/// dome lights use it too); `file` names where it sits in messages, and its folder anchors a
/// dome texture's relative path. `location` is the entry's JSON path, e.g. `lights[2]`.
pub fn read_light(
    value: &serde_json::Value,
    file: &Path,
    location: &str,
) -> Result<crate::scene::Light, ImportError> {
    let raw: raw::RawLight = serde_path_to_error::deserialize(value).map_err(|e| {
        let mut error = serde_error(file, e);
        if let ImportError::Invalid { location: l, .. } = &mut error {
            *l = if l.as_str() == "top level" {
                location.to_string()
            } else {
                format!("{location}.{l}")
            };
        }
        error
    })?;
    let ctx = Ctx {
        file: file.to_path_buf(),
        dir: file.parent().map(Path::to_path_buf).unwrap_or_default(),
        buffers: HashMap::new(),
        chain: Vec::new(),
        shutter: None,
        limits: Limits::new(References::Confined, Budget::default()),
        cost: Cost::default(),
    };
    ctx.light(raw, location)
}

/// Turns a deserialisation error into an [`ImportError`] naming the JSON path.
fn serde_error(path: &Path, e: serde_path_to_error::Error<serde_json::Error>) -> ImportError {
    let json_path = e.path().to_string();
    let inner = e.into_inner();
    let location = if json_path == "." {
        "top level".to_string()
    } else {
        json_path
    };
    ImportError::Invalid {
        path: path.to_path_buf(),
        location,
        message: inner.to_string(),
    }
}

// ---------------------------------------------------------------------------------------------
// Resolution and validation
// ---------------------------------------------------------------------------------------------

/// JSON path of a field inside `base`.
fn at(base: &str, field: &str) -> String {
    if base.is_empty() {
        field.to_string()
    } else {
        format!("{base}.{field}")
    }
}

/// JSON path of an element of the array at `base`.
fn idx(base: &str, i: usize) -> String {
    format!("{base}[{i}]")
}

struct Ctx {
    /// The scene file, for messages.
    file: PathBuf,
    /// Its folder, which relative paths are resolved against.
    dir: PathBuf,
    /// Buffer files read so far, each once per load.
    buffers: HashMap<PathBuf, Vec<u8>>,
    /// The scene files being read, outermost first and ending with this one ([`file_key`]s), so
    /// an include cycle is an error rather than endless recursion.
    chain: Vec<PathBuf>,
    /// The camera's shutter when the file gives none ([`read_with_shutter`]).
    shutter: Option<[f32; 2]>,
    /// What every file of the load shares.
    limits: Rc<Limits>,
    /// What this file's objects cost so far, includes expanded, checked against the budget as
    /// they are added.
    cost: Cost,
}

type Res<T> = Result<T, ImportError>;

impl Ctx {
    fn err(&self, location: impl Into<String>, message: impl Into<String>) -> ImportError {
        ImportError::Invalid {
            path: self.file.clone(),
            location: location.into(),
            message: message.into(),
        }
    }

    /// Adds `cost` to what this file's objects cost, refusing it past the budget.
    fn spend(&mut self, cost: Cost, location: &str) -> Res<()> {
        self.cost = self.cost + cost;
        self.limits
            .budget
            .check(self.cost)
            .map_err(|e| self.err(location, e))
    }

    fn check(&self, ok: bool, location: impl FnOnce() -> String, message: &str) -> Res<()> {
        if ok {
            Ok(())
        } else {
            Err(self.err(location(), message))
        }
    }

    fn scene(&mut self, raw: RawScene) -> Res<SceneDescription> {
        let options = match raw.options {
            Some(o) => self.options(o, "options")?,
            None => Options::default(),
        };
        let camera = match raw.camera {
            Some(c) => self.camera(c, "camera")?,
            None => crate::scene::Camera {
                shutter: self.shutter.unwrap_or([0.0, 0.0]),
                ..defaults::default_camera()
            },
        };
        let lights = raw
            .lights
            .into_iter()
            .enumerate()
            .map(|(i, l)| self.light(l, &idx("lights", i)))
            .collect::<Res<Vec<_>>>()?;
        let mut names = HashMap::new();
        let mut materials = Vec::with_capacity(raw.materials.len());
        for (i, m) in raw.materials.into_iter().enumerate() {
            let loc = idx("materials", i);
            if m.name.is_empty() {
                return Err(self.err(at(&loc, "name"), "a material name must not be empty"));
            }
            if let Some(first) = names.insert(m.name.clone(), i) {
                return Err(self.err(
                    at(&loc, "name"),
                    format!(
                        "material `{}` is already defined at materials[{first}]",
                        m.name
                    ),
                ));
            }
            materials.push(self.material(m, &loc)?);
        }
        let mut objects = Vec::with_capacity(raw.objects.len());
        for (i, o) in raw.objects.into_iter().enumerate() {
            let loc = idx("objects", i);
            if o.include.is_some() {
                self.include(o, &loc, i, &names, &mut materials, &mut objects)?;
            } else {
                let object = self.object(o, &loc, i, &names)?;
                self.spend(Cost::of_primitive(&object.primitive), &loc)?;
                objects.push(object);
            }
        }
        Ok(SceneDescription {
            options,
            camera,
            lights,
            materials,
            objects,
        })
    }

    fn color(&self, c: Option<[Num; 3]>, default: Vec3, loc: impl FnOnce() -> String) -> Res<Vec3> {
        let c = c.map_or(default, v3);
        self.check(
            c.cmpge(Vec3::ZERO).all(),
            loc,
            "colour components must not be negative",
        )?;
        Ok(c)
    }

    /// Rejects fields that exist in the union struct but not for this type.
    fn only_fields(
        &self,
        present: &[(&str, bool)],
        allowed: &[&str],
        type_name: &str,
        what: &str,
        loc: &str,
    ) -> Res<()> {
        for &(field, is) in present {
            if is && !allowed.contains(&field) {
                return Err(self.err(
                    at(loc, field),
                    format!(
                        "`{field}` is not a field of a {type_name} {what} (its fields: {})",
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Power of a point or spot light that gives none, in watts.
pub const DEFAULT_POWER_W: f32 = 100.0;
/// Irradiance of a distant light that gives none, in W/m².
pub const DEFAULT_IRRADIANCE: f32 = 1.0;
/// Cone half-angle of a spot light that gives none, in degrees.
pub const DEFAULT_OUTER_DEG: f32 = 30.0;
/// Blend of a spot light that gives neither `blend` nor `inner_deg` (Blender's default
/// spot_blend).
pub const DEFAULT_SPOT_BLEND: f32 = 0.15;
/// Diffuse colour of matte, plastic and metallic-roughness materials that give none (Blender's
/// default surface).
pub const DEFAULT_ALBEDO: f32 = 0.8;
