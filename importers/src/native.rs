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
use crate::scene::{
    Basis, Camera, FilterKind, Light, Material, MaterialModel, Object, Options, Output,
    PixelFilter, Primitive, Projection, SceneDescription, ShadingInterpolation, TimeSample,
    TimeSamples,
};
use crate::ImportError;
use glam::{Mat4, Quat, Vec3};
use serde::de::{self, DeserializeOwned, Deserializer, IntoDeserializer, MapAccess, SeqAccess};
use serde::Deserialize;
use std::collections::HashMap;
use std::fmt;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

/// The value of the required top-level `format` field.
pub const FORMAT: &str = "reyes-scene/1";

/// Largest image side accepted, in pixels.
pub const MAX_RESOLUTION: u32 = 32768;
/// Largest pixel-sample count accepted per axis.
pub const MAX_PIXEL_SAMPLES: u32 = 64;
/// Largest bucket edge accepted, in pixels.
pub const MAX_BUCKET_SIZE: u32 = 4096;
/// Largest grid accepted, in micropolygons.
pub const MAX_GRID_SIZE: u32 = 65536;
/// Largest eye-split limit accepted (each split halves a primitive; more is pointless).
pub const MAX_EYE_SPLIT_LIMIT: u32 = 64;
/// Largest pixel-filter width accepted, in pixels.
pub const MAX_FILTER_WIDTH: f32 = 64.0;

/// Reads a native scene file. It exists as the `.json` branch of [`crate::load_scene`].
pub fn read(path: &Path) -> Result<SceneDescription, ImportError> {
    parse(&patches::read_text(path)?, path)
}

/// Parses native scene text; `path` names the file in messages and its folder anchors relative
/// paths (buffers, patch files, outputs). It exists so tests and tools can load a scene held in
/// memory.
pub fn parse(text: &str, path: &Path) -> Result<SceneDescription, ImportError> {
    parse_in(text, path, Vec::new())
}

/// As [`parse`], for a file read while the files of `chain` (outermost first, as [`file_key`]
/// names them) are being read: it is how include cycles are found.
fn parse_in(
    text: &str,
    path: &Path,
    mut chain: Vec<PathBuf>,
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
    let mut ctx = Ctx {
        file: path.to_path_buf(),
        dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        buffers: HashMap::new(),
        chain: {
            chain.push(file_key(path));
            chain
        },
    };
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
// Deserialisation helpers
// ---------------------------------------------------------------------------------------------

/// A finite number that fits an `f32`; anything else is an error at its own JSON path.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Num(f32);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = f64::deserialize(d)?;
        let f = v as f32;
        if f.is_finite() {
            Ok(Num(f))
        } else {
            Err(de::Error::custom(format!(
                "the number {v:e} is not finite in 32-bit floating point"
            )))
        }
    }
}

fn v3(a: [Num; 3]) -> Vec3 {
    Vec3::new(a[0].0, a[1].0, a[2].0)
}

/// Either one value (meaning it repeated `N` times) or an array of exactly `N`; used for
/// `pixel_samples`, filter `width` and `opacity`.
#[derive(Debug, Clone, Copy)]
struct Splat<T, const N: usize>([T; N]);

impl<'de, T, const N: usize> Deserialize<'de> for Splat<T, N>
where
    T: DeserializeOwned + Copy + Default,
{
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T, const N: usize>(PhantomData<T>);
        impl<'de, T: DeserializeOwned + Copy + Default, const N: usize> de::Visitor<'de> for V<T, N> {
            type Value = Splat<T, N>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "a number or an array of {N} numbers")
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                let t = T::deserialize(v.into_deserializer())
                    .map_err(|e: de::value::Error| E::custom(e))?;
                Ok(Splat([t; N]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                let t = T::deserialize(v.into_deserializer())
                    .map_err(|e: de::value::Error| E::custom(e))?;
                Ok(Splat([t; N]))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                let t = T::deserialize(v.into_deserializer())
                    .map_err(|e: de::value::Error| E::custom(e))?;
                Ok(Splat([t; N]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut out = [T::default(); N];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(N + 1, &self));
                }
                Ok(Splat(out))
            }
        }
        d.deserialize_any(V::<T, N>(PhantomData))
    }
}

/// An element type of a geometry array: how it looks inline in JSON and in a binary buffer.
trait Elem: Sized + Copy {
    /// The inline JSON form of one element.
    type Json: DeserializeOwned;
    /// Bytes per element in a buffer.
    const BYTES: usize;
    /// What one element is, for messages.
    const WHAT: &'static str;
    fn from_json(j: Self::Json) -> Self;
    /// Decodes one little-endian element; `None` if it holds a non-finite number.
    fn from_le(b: &[u8]) -> Option<Self>;
}

fn f32_le(b: &[u8], i: usize) -> f32 {
    f32::from_le_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]])
}

impl Elem for Vec3 {
    type Json = [Num; 3];
    const BYTES: usize = 12;
    const WHAT: &'static str = "3 × f32";
    fn from_json(j: [Num; 3]) -> Vec3 {
        v3(j)
    }
    fn from_le(b: &[u8]) -> Option<Vec3> {
        let v = Vec3::new(f32_le(b, 0), f32_le(b, 1), f32_le(b, 2));
        v.is_finite().then_some(v)
    }
}

impl Elem for [f32; 2] {
    type Json = [Num; 2];
    const BYTES: usize = 8;
    const WHAT: &'static str = "2 × f32";
    fn from_json(j: [Num; 2]) -> [f32; 2] {
        [j[0].0, j[1].0]
    }
    fn from_le(b: &[u8]) -> Option<[f32; 2]> {
        let v = [f32_le(b, 0), f32_le(b, 1)];
        v.iter().all(|x| x.is_finite()).then_some(v)
    }
}

impl Elem for u32 {
    type Json = u32;
    const BYTES: usize = 4;
    const WHAT: &'static str = "u32";
    fn from_json(j: u32) -> u32 {
        j
    }
    fn from_le(b: &[u8]) -> Option<u32> {
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
}

/// A geometry array: inline JSON, or a slice of an external little-endian binary file.
#[derive(Debug, Clone)]
enum Array<T> {
    Inline(Vec<T>),
    Buffer(BufferRef),
}

/// `{"buffer": "file.bin", "byte_offset": 0, "count": N}`.
#[derive(Debug, Clone)]
struct BufferRef {
    buffer: String,
    byte_offset: u64,
    count: u64,
}

impl<'de, T: Elem> Deserialize<'de> for Array<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        const FIELDS: &[&str] = &["buffer", "byte_offset", "count"];
        impl<'de, T: Elem> de::Visitor<'de> for V<T> {
            type Value = Array<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(
                    f,
                    "an array of elements or a buffer reference \
                     {{\"buffer\": ..., \"byte_offset\": ..., \"count\": ...}}"
                )
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                // The hint is capped: it comes from the file.
                let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(4096));
                while let Some(e) = seq.next_element::<T::Json>()? {
                    out.push(T::from_json(e));
                }
                Ok(Array::Inline(out))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut buffer = None;
                let mut byte_offset = None;
                let mut count = None;
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "buffer" if buffer.is_none() => buffer = Some(map.next_value::<String>()?),
                        "byte_offset" if byte_offset.is_none() => {
                            byte_offset = Some(map.next_value::<u64>()?)
                        }
                        "count" if count.is_none() => count = Some(map.next_value::<u64>()?),
                        "buffer" => return Err(de::Error::duplicate_field("buffer")),
                        "byte_offset" => return Err(de::Error::duplicate_field("byte_offset")),
                        "count" => return Err(de::Error::duplicate_field("count")),
                        other => return Err(de::Error::unknown_field(other, FIELDS)),
                    }
                }
                Ok(Array::Buffer(BufferRef {
                    buffer: buffer.ok_or_else(|| de::Error::missing_field("buffer"))?,
                    byte_offset: byte_offset.unwrap_or(0),
                    count: count.ok_or_else(|| de::Error::missing_field("count"))?,
                }))
            }
        }
        d.deserialize_any(V::<T>(PhantomData))
    }
}

// ---------------------------------------------------------------------------------------------
// The raw mirror of the file
// ---------------------------------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    #[allow(dead_code)] // checked by `check_format`
    format: String,
    #[serde(default)]
    options: Option<RawOptions>,
    #[serde(default)]
    camera: Option<RawCamera>,
    #[serde(default)]
    lights: Vec<RawLight>,
    #[serde(default)]
    materials: Vec<RawMaterial>,
    #[serde(default)]
    objects: Vec<RawObject>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOptions {
    resolution: Option<[u32; 2]>,
    pixel_samples: Option<Splat<u32, 2>>,
    shading_rate: Option<Num>,
    bucket_size: Option<u32>,
    max_grid_size: Option<u32>,
    eye_split_limit: Option<u32>,
    pixel_filter: Option<RawFilter>,
    shading_interpolation: Option<RawInterpolation>,
    background: Option<[Num; 3]>,
    seed: Option<u32>,
    outputs: Option<Vec<RawOutput>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFilter {
    #[serde(rename = "type")]
    kind: Option<RawFilterKind>,
    width: Option<Splat<Num, 2>>,
}

#[derive(Deserialize, Clone, Copy)]
enum RawFilterKind {
    #[serde(rename = "box")]
    Box,
    #[serde(rename = "triangle")]
    Triangle,
    #[serde(rename = "gaussian")]
    Gaussian,
    #[serde(rename = "catmull-rom")]
    CatmullRom,
    #[serde(rename = "mitchell")]
    Mitchell,
    #[serde(rename = "blackman-harris")]
    BlackmanHarris,
}

#[derive(Deserialize, Clone, Copy)]
enum RawInterpolation {
    #[serde(rename = "smooth")]
    Smooth,
    #[serde(rename = "constant")]
    Constant,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    path: String,
    #[serde(default)]
    aovs: Vec<String>,
    #[serde(default)]
    half_float: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    #[serde(rename = "type")]
    kind: Option<RawCameraKind>,
    yfov_deg: Option<Num>,
    focal_length_mm: Option<Num>,
    film_back_mm: Option<[Num; 2]>,
    ymag: Option<Num>,
    near: Option<Num>,
    far: Option<Num>,
    look_at: Option<RawLookAt>,
    transform: Option<RawTransform>,
    transform_samples: Option<Vec<RawTransform>>,
    fstop: Option<Num>,
    focus_distance: Option<Num>,
    shutter: Option<[Num; 2]>,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
enum RawCameraKind {
    #[serde(rename = "perspective")]
    Perspective,
    #[serde(rename = "orthographic")]
    Orthographic,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLookAt {
    eye: [Num; 3],
    target: [Num; 3],
    up: Option<[Num; 3]>,
}

/// A transform, or (with `time`) one entry of `transform_samples`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTransform {
    time: Option<Num>,
    matrix: Option<[Num; 16]>,
    translation: Option<[Num; 3]>,
    rotation: Option<[Num; 4]>,
    rotate_deg: Option<RawAxisAngle>,
    scale: Option<[Num; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxisAngle {
    axis: [Num; 3],
    angle: Num,
}

/// Every light type's fields; which belong to which type is checked after parsing.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLight {
    #[serde(rename = "type")]
    kind: RawLightKind,
    position: Option<[Num; 3]>,
    direction: Option<[Num; 3]>,
    power_w: Option<Num>,
    irradiance: Option<Num>,
    outer_deg: Option<Num>,
    inner_deg: Option<Num>,
    color: Option<[Num; 3]>,
}

#[derive(Deserialize, Clone, Copy)]
enum RawLightKind {
    #[serde(rename = "point")]
    Point,
    #[serde(rename = "spot")]
    Spot,
    #[serde(rename = "distant")]
    Distant,
}

/// Every material type's fields; which belong to which type is checked after parsing.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    name: String,
    #[serde(rename = "type")]
    kind: RawMaterialKind,
    color: Option<[Num; 3]>,
    specular_color: Option<[Num; 3]>,
    kd: Option<Num>,
    ks: Option<Num>,
    roughness: Option<Num>,
    base_color: Option<[Num; 3]>,
    metallic: Option<Num>,
    emissive: Option<[Num; 3]>,
    opacity: Option<Splat<Num, 3>>,
}

#[derive(Deserialize, Clone, Copy)]
enum RawMaterialKind {
    #[serde(rename = "constant")]
    Constant,
    #[serde(rename = "matte")]
    Matte,
    #[serde(rename = "plastic")]
    Plastic,
    #[serde(rename = "metallic_roughness")]
    MetallicRoughness,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    name: Option<String>,
    material: Option<String>,
    transform: Option<RawTransform>,
    transform_samples: Option<Vec<RawTransform>>,
    include: Option<String>,
    primitive: Option<RawPrimitive>,
}

/// Every primitive type's fields; which belong to which type is checked after parsing (an
/// internally tagged enum would lose the JSON path of errors inside it).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPrimitive {
    #[serde(rename = "type")]
    kind: RawPrimitiveKind,
    basis: Option<RawBasis>,
    u_basis: Option<RawBasis>,
    v_basis: Option<RawBasis>,
    nu: Option<u32>,
    nv: Option<u32>,
    u_wrap: Option<bool>,
    v_wrap: Option<bool>,
    points: Option<Array<Vec3>>,
    face_vertex_counts: Option<Array<u32>>,
    face_vertex_indices: Option<Array<u32>>,
    normals: Option<Array<Vec3>>,
    st: Option<Array<[f32; 2]>>,
    path: Option<String>,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
enum RawPrimitiveKind {
    #[serde(rename = "bicubic_patches")]
    BicubicPatches,
    #[serde(rename = "bicubic_patch_mesh")]
    BicubicPatchMesh,
    #[serde(rename = "bilinear_patches")]
    BilinearPatches,
    #[serde(rename = "polygon_mesh")]
    PolygonMesh,
    #[serde(rename = "patch_file")]
    PatchFile,
}

impl RawPrimitiveKind {
    fn name(self) -> &'static str {
        match self {
            RawPrimitiveKind::BicubicPatches => "bicubic_patches",
            RawPrimitiveKind::BicubicPatchMesh => "bicubic_patch_mesh",
            RawPrimitiveKind::BilinearPatches => "bilinear_patches",
            RawPrimitiveKind::PolygonMesh => "polygon_mesh",
            RawPrimitiveKind::PatchFile => "patch_file",
        }
    }
}

#[derive(Deserialize, Clone, Copy)]
enum RawBasis {
    #[serde(rename = "bezier")]
    Bezier,
    #[serde(rename = "b-spline")]
    BSpline,
    #[serde(rename = "catmull-rom")]
    CatmullRom,
    #[serde(rename = "hermite")]
    Hermite,
    #[serde(rename = "power")]
    Power,
}

impl From<RawBasis> for Basis {
    fn from(b: RawBasis) -> Basis {
        match b {
            RawBasis::Bezier => Basis::Bezier,
            RawBasis::BSpline => Basis::BSpline,
            RawBasis::CatmullRom => Basis::CatmullRom,
            RawBasis::Hermite => Basis::Hermite,
            RawBasis::Power => Basis::Power,
        }
    }
}

/// How many control points a basis advances from one patch to the next in a patch mesh
/// (RenderMan's `RiBasis` steps).
pub fn basis_step(basis: Basis) -> usize {
    match basis {
        Basis::Bezier => 3,
        Basis::BSpline | Basis::CatmullRom => 1,
        Basis::Hermite => 2,
        Basis::Power => 4,
    }
}

/// How many patches a patch-mesh direction of `n` control points holds, or why it cannot be cut
/// into patches (RenderMan's rule: unwrapped `(n − 4) / step + 1` with `n ≥ 4` and
/// `(n − 4) % step == 0`; wrapped `n / step` with `n % step == 0`). It exists so importers and
/// the renderer agree on the rule.
pub fn patch_mesh_patches(n: usize, basis: Basis, wrap: bool) -> Result<usize, String> {
    let step = basis_step(basis);
    if wrap {
        if n == 0 || n % step != 0 {
            Err(format!(
                "a wrapped mesh with step {step} needs a positive multiple of {step} points, \
                 not {n}"
            ))
        } else {
            Ok(n / step)
        }
    } else if n < 4 || (n - 4) % step != 0 {
        Err(format!(
            "an unwrapped mesh with step {step} needs 4 + k·{step} points, not {n}"
        ))
    } else {
        Ok((n - 4) / step + 1)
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
            None => defaults::default_camera(),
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
                objects.push(self.object(o, &loc, i, &names)?);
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

    fn options(&self, o: RawOptions, loc: &str) -> Res<Options> {
        let d = Options::default();
        let resolution = o.resolution.unwrap_or(d.resolution);
        self.check(
            resolution
                .iter()
                .all(|&r| (1..=MAX_RESOLUTION).contains(&r)),
            || at(loc, "resolution"),
            &format!("each side must be 1 to {MAX_RESOLUTION} pixels, got {resolution:?}"),
        )?;
        let pixel_samples = o.pixel_samples.map_or(d.pixel_samples, |s| s.0);
        self.check(
            pixel_samples
                .iter()
                .all(|&s| (1..=MAX_PIXEL_SAMPLES).contains(&s)),
            || at(loc, "pixel_samples"),
            &format!("must be 1 to {MAX_PIXEL_SAMPLES} per axis, got {pixel_samples:?}"),
        )?;
        let shading_rate = o.shading_rate.map_or(d.shading_rate, |n| n.0);
        self.check(
            shading_rate > 0.0,
            || at(loc, "shading_rate"),
            &format!("must be positive, got {shading_rate}"),
        )?;
        let bucket_size = o.bucket_size.unwrap_or(d.bucket_size);
        self.check(
            (1..=MAX_BUCKET_SIZE).contains(&bucket_size),
            || at(loc, "bucket_size"),
            &format!("must be 1 to {MAX_BUCKET_SIZE} pixels, got {bucket_size}"),
        )?;
        let max_grid_size = o.max_grid_size.unwrap_or(d.max_grid_size);
        self.check(
            (1..=MAX_GRID_SIZE).contains(&max_grid_size),
            || at(loc, "max_grid_size"),
            &format!("must be 1 to {MAX_GRID_SIZE} micropolygons, got {max_grid_size}"),
        )?;
        let eye_split_limit = o.eye_split_limit.unwrap_or(d.eye_split_limit);
        self.check(
            eye_split_limit <= MAX_EYE_SPLIT_LIMIT,
            || at(loc, "eye_split_limit"),
            &format!("must be at most {MAX_EYE_SPLIT_LIMIT}, got {eye_split_limit}"),
        )?;
        let pixel_filter = match o.pixel_filter {
            None => d.pixel_filter,
            Some(f) => self.filter(f, &at(loc, "pixel_filter"))?,
        };
        let shading_interpolation = match o.shading_interpolation {
            None => d.shading_interpolation,
            Some(RawInterpolation::Smooth) => ShadingInterpolation::Smooth,
            Some(RawInterpolation::Constant) => ShadingInterpolation::Constant,
        };
        let background = o
            .background
            .map_or(d.background, |b| [b[0].0, b[1].0, b[2].0]);
        self.check(
            background.iter().all(|&c| c >= 0.0),
            || at(loc, "background"),
            "colour components must not be negative",
        )?;
        let outputs = o
            .outputs
            .unwrap_or_default()
            .into_iter()
            .enumerate()
            .map(|(i, out)| self.output(out, &idx(&at(loc, "outputs"), i)))
            .collect::<Res<Vec<_>>>()?;
        Ok(Options {
            resolution,
            pixel_samples,
            shading_rate,
            bucket_size,
            max_grid_size,
            eye_split_limit,
            pixel_filter,
            shading_interpolation,
            background,
            seed: o.seed.unwrap_or(d.seed),
            outputs,
        })
    }

    fn filter(&self, f: RawFilter, loc: &str) -> Res<PixelFilter> {
        let kind = match f.kind.unwrap_or(RawFilterKind::Gaussian) {
            RawFilterKind::Box => FilterKind::Box,
            RawFilterKind::Triangle => FilterKind::Triangle,
            RawFilterKind::Gaussian => FilterKind::Gaussian,
            RawFilterKind::CatmullRom => FilterKind::CatmullRom,
            RawFilterKind::Mitchell => FilterKind::Mitchell,
            RawFilterKind::BlackmanHarris => FilterKind::BlackmanHarris,
        };
        let width = match f.width {
            Some(w) => [w.0[0].0, w.0[1].0],
            None => [default_filter_width(kind); 2],
        };
        self.check(
            width.iter().all(|&w| w > 0.0 && w <= MAX_FILTER_WIDTH),
            || at(loc, "width"),
            &format!("must be positive and at most {MAX_FILTER_WIDTH} pixels, got {width:?}"),
        )?;
        Ok(PixelFilter { kind, width })
    }

    fn output(&self, o: RawOutput, loc: &str) -> Res<Output> {
        if o.path.is_empty() {
            return Err(self.err(at(loc, "path"), "an output path must not be empty"));
        }
        let path = self.dir.join(&o.path);
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        let exr = match ext.as_deref() {
            Some("exr") => true,
            Some("png") => false,
            _ => {
                return Err(self.err(
                    at(loc, "path"),
                    format!("`{}`: the extension must be .exr or .png", o.path),
                ))
            }
        };
        for (i, aov) in o.aovs.iter().enumerate() {
            let aloc = || idx(&at(loc, "aovs"), i);
            if aov != "Z" && aov != "N" {
                return Err(self.err(
                    aloc(),
                    format!("unknown AOV `{aov}`; the AOVs are \"Z\" and \"N\""),
                ));
            }
            if o.aovs[..i].contains(aov) {
                return Err(self.err(aloc(), format!("AOV `{aov}` is listed twice")));
            }
            if !exr {
                return Err(self.err(aloc(), "AOVs need an .exr output"));
            }
        }
        Ok(Output {
            path,
            aovs: o.aovs,
            half_float: o.half_float,
        })
    }

    fn camera(&self, c: RawCamera, loc: &str) -> Res<Camera> {
        let d = defaults::default_camera();
        let kind = c.kind.unwrap_or(RawCameraKind::Perspective);
        let projection = match kind {
            RawCameraKind::Perspective => {
                if c.ymag.is_some() {
                    return Err(self.err(at(loc, "ymag"), "belongs to orthographic cameras"));
                }
                if c.film_back_mm.is_some() && c.focal_length_mm.is_none() {
                    return Err(self.err(
                        at(loc, "film_back_mm"),
                        "is used only with `focal_length_mm`",
                    ));
                }
                let yfov_deg = match (c.yfov_deg, c.focal_length_mm) {
                    (Some(_), Some(_)) => {
                        return Err(
                            self.err(loc, "give either `yfov_deg` or `focal_length_mm`, not both")
                        )
                    }
                    (Some(y), None) => y.0,
                    (None, Some(f)) => {
                        let film = c.film_back_mm.map_or([36.0, 24.0], |b| [b[0].0, b[1].0]);
                        self.check(f.0 > 0.0, || at(loc, "focal_length_mm"), "must be positive")?;
                        self.check(
                            film.iter().all(|&x| x > 0.0),
                            || at(loc, "film_back_mm"),
                            "sizes must be positive",
                        )?;
                        2.0 * (0.5 * film[1] / f.0).atan().to_degrees()
                    }
                    (None, None) => defaults::DEFAULT_YFOV_DEG,
                };
                self.check(
                    yfov_deg > 0.0 && yfov_deg < 180.0,
                    || {
                        at(
                            loc,
                            if c.yfov_deg.is_some() {
                                "yfov_deg"
                            } else {
                                "focal_length_mm"
                            },
                        )
                    },
                    &format!("the field of view must be between 0 and 180 degrees, got {yfov_deg}"),
                )?;
                Projection::Perspective { yfov_deg }
            }
            RawCameraKind::Orthographic => {
                for (present, field) in [
                    (c.yfov_deg.is_some(), "yfov_deg"),
                    (c.focal_length_mm.is_some(), "focal_length_mm"),
                    (c.film_back_mm.is_some(), "film_back_mm"),
                ] {
                    if present {
                        return Err(self.err(at(loc, field), "belongs to perspective cameras"));
                    }
                }
                let ymag = c.ymag.map_or(1.0, |y| y.0);
                self.check(ymag > 0.0, || at(loc, "ymag"), "must be positive")?;
                Projection::Orthographic { ymag }
            }
        };
        let near = c.near.map_or(d.near, |n| n.0);
        let far = c.far.map_or(d.far, |n| n.0);
        self.check(
            near > 0.0,
            || at(loc, "near"),
            &format!("must be positive, got {near}"),
        )?;
        self.check(
            far > near,
            || at(loc, "far"),
            &format!("must be greater than near ({near}), got {far}"),
        )?;
        let camera_to_world = match c.look_at {
            Some(l) => {
                if c.transform.is_some() || c.transform_samples.is_some() {
                    return Err(self.err(
                        loc,
                        "give one of `look_at`, `transform` and `transform_samples`",
                    ));
                }
                vec![TimeSample {
                    time: 0.0,
                    value: self.look_at(l, &at(loc, "look_at"))?,
                }]
            }
            None => self.transform_samples(c.transform, c.transform_samples, loc)?,
        };
        if let Some(f) = c.fstop {
            self.check(f.0 > 0.0, || at(loc, "fstop"), "must be positive")?;
        }
        if let Some(f) = c.focus_distance {
            self.check(f.0 > 0.0, || at(loc, "focus_distance"), "must be positive")?;
        }
        let shutter = c.shutter.map_or(d.shutter, |s| [s[0].0, s[1].0]);
        self.check(
            shutter[1] >= shutter[0],
            || at(loc, "shutter"),
            &format!("the close time must not be before the open time, got {shutter:?}"),
        )?;
        Ok(Camera {
            projection,
            near,
            far,
            camera_to_world,
            fstop: c.fstop.map(|n| n.0),
            focus_distance: c.focus_distance.map(|n| n.0),
            focal_length_mm: c.focal_length_mm.map(|n| n.0),
            shutter,
        })
    }

    fn look_at(&self, l: RawLookAt, loc: &str) -> Res<Mat4> {
        let eye = v3(l.eye);
        let target = v3(l.target);
        let up = l.up.map_or(Vec3::Y, v3);
        let forward = target - eye;
        self.check(
            forward.length_squared() > 0.0,
            || at(loc, "target"),
            "the target must differ from the eye",
        )?;
        self.check(
            forward.normalize().cross(up).length_squared() > 1e-12,
            || at(loc, "up"),
            "the up vector must not be zero or parallel to the view direction",
        )?;
        let m = glam::camera::rh::view::look_at_mat4(eye, target, up.normalize()).inverse();
        self.check(
            m.is_finite(),
            || loc.to_string(),
            "the view cannot be built from these points",
        )?;
        Ok(m)
    }

    fn transform_samples(
        &self,
        single: Option<RawTransform>,
        samples: Option<Vec<RawTransform>>,
        loc: &str,
    ) -> Res<TimeSamples<Mat4>> {
        match (single, samples) {
            (Some(_), Some(_)) => Err(self.err(
                loc,
                "give either `transform` or `transform_samples`, not both",
            )),
            (None, None) => Ok(vec![TimeSample {
                time: 0.0,
                value: Mat4::IDENTITY,
            }]),
            (Some(t), None) => Ok(vec![TimeSample {
                time: 0.0,
                value: self.transform(t, &at(loc, "transform"), false)?,
            }]),
            (None, Some(list)) => {
                let sloc = at(loc, "transform_samples");
                if list.is_empty() {
                    return Err(self.err(sloc, "needs at least one sample"));
                }
                let mut out: TimeSamples<Mat4> = Vec::with_capacity(list.len());
                for (i, t) in list.into_iter().enumerate() {
                    let tloc = idx(&sloc, i);
                    let time = t.time.map(|n| n.0);
                    let value = self.transform(t, &tloc, true)?;
                    let time = time.unwrap_or_default();
                    if let Some(prev) = out.last() {
                        if time <= prev.time {
                            return Err(self.err(
                                at(&tloc, "time"),
                                format!("sample times must increase: {time} follows {}", prev.time),
                            ));
                        }
                    }
                    out.push(TimeSample { time, value });
                }
                Ok(out)
            }
        }
    }

    fn transform(&self, t: RawTransform, loc: &str, timed: bool) -> Res<Mat4> {
        match (timed, t.time.is_some()) {
            (false, true) => {
                return Err(self.err(
                    at(loc, "time"),
                    "`time` belongs in the entries of `transform_samples`",
                ))
            }
            (true, false) => return Err(self.err(loc, "missing field `time`")),
            _ => {}
        }
        let trs = t.translation.is_some()
            || t.rotation.is_some()
            || t.rotate_deg.is_some()
            || t.scale.is_some();
        let m = if let Some(m) = t.matrix {
            if trs {
                return Err(self.err(
                    loc,
                    "give either `matrix` or translation/rotation/rotate_deg/scale, not both",
                ));
            }
            Mat4::from_cols_array(&m.map(|n| n.0))
        } else {
            let rotation = match (t.rotation, t.rotate_deg) {
                (Some(_), Some(_)) => {
                    return Err(self.err(loc, "give either `rotation` or `rotate_deg`, not both"))
                }
                (Some(q), None) => {
                    let q = Quat::from_xyzw(q[0].0, q[1].0, q[2].0, q[3].0);
                    let len = q.length();
                    self.check(
                        (len - 1.0).abs() <= 1e-3,
                        || at(loc, "rotation"),
                        &format!(
                            "a rotation quaternion [x, y, z, w] must have length 1, not {len}"
                        ),
                    )?;
                    q.normalize()
                }
                (None, Some(r)) => {
                    let axis = v3(r.axis);
                    self.check(
                        axis.length_squared() > 0.0 && axis.normalize().is_finite(),
                        || at(&at(loc, "rotate_deg"), "axis"),
                        "the rotation axis must not be zero",
                    )?;
                    Quat::from_axis_angle(axis.normalize(), r.angle.0.to_radians())
                }
                (None, None) => Quat::IDENTITY,
            };
            let translation = t.translation.map_or(Vec3::ZERO, v3);
            let scale = t.scale.map_or(Vec3::ONE, v3);
            Mat4::from_scale_rotation_translation(scale, rotation, translation)
        };
        let det = m.determinant();
        self.check(
            m.is_finite() && det.is_finite() && det != 0.0,
            || loc.to_string(),
            "the transform is singular or not finite (it must be invertible)",
        )?;
        Ok(m)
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

    fn light(&self, l: RawLight, loc: &str) -> Res<Light> {
        let (type_name, allowed): (&str, &[&str]) = match l.kind {
            RawLightKind::Point => ("point", &["position", "power_w", "color"]),
            RawLightKind::Spot => (
                "spot",
                &[
                    "position",
                    "direction",
                    "power_w",
                    "outer_deg",
                    "inner_deg",
                    "color",
                ],
            ),
            RawLightKind::Distant => ("distant", &["direction", "irradiance", "color"]),
        };
        let present = [
            ("position", l.position.is_some()),
            ("direction", l.direction.is_some()),
            ("power_w", l.power_w.is_some()),
            ("irradiance", l.irradiance.is_some()),
            ("outer_deg", l.outer_deg.is_some()),
            ("inner_deg", l.inner_deg.is_some()),
            ("color", l.color.is_some()),
        ];
        self.only_fields(&present, allowed, type_name, "light", loc)?;
        let color = self.color(l.color, Vec3::ONE, || at(loc, "color"))?;
        let position = |s: &Self| -> Res<Vec3> {
            l.position
                .map(v3)
                .ok_or_else(|| s.err(loc, format!("missing field `position` ({type_name} light)")))
        };
        let direction = |s: &Self| -> Res<Vec3> {
            let d = l.direction.map(v3).ok_or_else(|| {
                s.err(
                    loc,
                    format!("missing field `direction` ({type_name} light)"),
                )
            })?;
            s.check(
                d.length_squared() > 0.0,
                || at(loc, "direction"),
                "the direction must not be zero",
            )?;
            Ok(d)
        };
        let power = |s: &Self| -> Res<f32> {
            let p = l.power_w.map_or(DEFAULT_POWER_W, |n| n.0);
            s.check(p >= 0.0, || at(loc, "power_w"), "must not be negative")?;
            Ok(p)
        };
        Ok(match l.kind {
            RawLightKind::Point => Light::Point {
                position: position(self)?,
                power_w: power(self)?,
                color,
            },
            RawLightKind::Spot => {
                let outer_deg = l.outer_deg.map_or(DEFAULT_OUTER_DEG, |n| n.0);
                self.check(
                    outer_deg > 0.0 && outer_deg <= 90.0,
                    || at(loc, "outer_deg"),
                    &format!("the cone half-angle must be in (0, 90] degrees, got {outer_deg}"),
                )?;
                let inner_deg = l
                    .inner_deg
                    .map_or(outer_deg * DEFAULT_INNER_FRACTION, |n| n.0);
                self.check(
                    (0.0..=outer_deg).contains(&inner_deg),
                    || at(loc, "inner_deg"),
                    &format!("must be in [0, outer_deg = {outer_deg}] degrees, got {inner_deg}"),
                )?;
                Light::Spot {
                    position: position(self)?,
                    direction: direction(self)?,
                    power_w: power(self)?,
                    outer_deg,
                    inner_deg,
                    color,
                }
            }
            RawLightKind::Distant => {
                let irradiance = l.irradiance.map_or(DEFAULT_IRRADIANCE, |n| n.0);
                self.check(
                    irradiance >= 0.0,
                    || at(loc, "irradiance"),
                    "must not be negative",
                )?;
                Light::Distant {
                    direction: direction(self)?,
                    irradiance,
                    color,
                }
            }
        })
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

    fn material(&self, m: RawMaterial, loc: &str) -> Res<Material> {
        let (type_name, allowed): (&str, &[&str]) = match m.kind {
            RawMaterialKind::Constant => ("constant", &["color"]),
            RawMaterialKind::Matte => ("matte", &["color"]),
            RawMaterialKind::Plastic => (
                "plastic",
                &["color", "specular_color", "kd", "ks", "roughness"],
            ),
            RawMaterialKind::MetallicRoughness => (
                "metallic_roughness",
                &["base_color", "metallic", "roughness", "emissive"],
            ),
        };
        let present = [
            ("color", m.color.is_some()),
            ("specular_color", m.specular_color.is_some()),
            ("kd", m.kd.is_some()),
            ("ks", m.ks.is_some()),
            ("roughness", m.roughness.is_some()),
            ("base_color", m.base_color.is_some()),
            ("metallic", m.metallic.is_some()),
            ("emissive", m.emissive.is_some()),
        ];
        self.only_fields(&present, allowed, type_name, "material", loc)?;
        let unit = |v: Option<Num>, default: f32, field: &str| -> Res<f32> {
            let v = v.map_or(default, |n| n.0);
            self.check(
                (0.0..=1.0).contains(&v),
                || at(loc, field),
                &format!("must be between 0 and 1, got {v}"),
            )?;
            Ok(v)
        };
        let non_negative = |v: Option<Num>, default: f32, field: &str| -> Res<f32> {
            let v = v.map_or(default, |n| n.0);
            self.check(
                v >= 0.0,
                || at(loc, field),
                &format!("must not be negative, got {v}"),
            )?;
            Ok(v)
        };
        let model = match m.kind {
            RawMaterialKind::Constant => MaterialModel::Constant {
                color: self.color(m.color, Vec3::ONE, || at(loc, "color"))?,
            },
            RawMaterialKind::Matte => MaterialModel::Matte {
                color: self.color(m.color, Vec3::splat(DEFAULT_ALBEDO), || at(loc, "color"))?,
            },
            RawMaterialKind::Plastic => {
                let roughness = m.roughness.map_or(0.1, |n| n.0);
                self.check(
                    roughness > 0.0 && roughness <= 1.0,
                    || at(loc, "roughness"),
                    &format!("must be in (0, 1], got {roughness}"),
                )?;
                MaterialModel::Plastic {
                    color: self.color(m.color, Vec3::splat(DEFAULT_ALBEDO), || at(loc, "color"))?,
                    specular_color: self
                        .color(m.specular_color, Vec3::ONE, || at(loc, "specular_color"))?,
                    kd: non_negative(m.kd, 0.5, "kd")?,
                    ks: non_negative(m.ks, 0.5, "ks")?,
                    roughness,
                }
            }
            RawMaterialKind::MetallicRoughness => MaterialModel::MetallicRoughness {
                base_color: self.color(m.base_color, Vec3::splat(DEFAULT_ALBEDO), || {
                    at(loc, "base_color")
                })?,
                metallic: unit(m.metallic, 0.0, "metallic")?,
                roughness: unit(m.roughness, 0.5, "roughness")?,
                emissive: self.color(m.emissive, Vec3::ZERO, || at(loc, "emissive"))?,
            },
        };
        let opacity = m
            .opacity
            .map_or(Vec3::ONE, |o| Vec3::new(o.0[0].0, o.0[1].0, o.0[2].0));
        self.check(
            opacity.cmpge(Vec3::ZERO).all() && opacity.cmple(Vec3::ONE).all(),
            || at(loc, "opacity"),
            "opacity components must be between 0 and 1",
        )?;
        Ok(Material {
            name: m.name,
            model,
            opacity,
        })
    }

    fn object(
        &mut self,
        o: RawObject,
        loc: &str,
        index: usize,
        materials: &HashMap<String, usize>,
    ) -> Res<Object> {
        let material = self.material_ref(o.material.as_deref(), loc, materials)?;
        let object_to_world = self.transform_samples(o.transform, o.transform_samples, loc)?;
        let Some(primitive) = o.primitive else {
            return Err(self.err(
                loc,
                "missing field `primitive` (or `include` to place an asset file)",
            ));
        };
        let primitive = self.primitive(primitive, &at(loc, "primitive"))?;
        Ok(Object {
            name: o.name.unwrap_or_else(|| format!("object{index}")),
            material,
            object_to_world,
            primitive,
        })
    }

    /// Resolves an object's `material` name to its index in the scene's own materials.
    fn material_ref(
        &self,
        name: Option<&str>,
        loc: &str,
        materials: &HashMap<String, usize>,
    ) -> Res<Option<usize>> {
        Ok(match name {
            None => None,
            Some(name) => Some(*materials.get(name).ok_or_else(|| {
                let mut known: Vec<&str> = materials.keys().map(String::as_str).collect();
                known.sort_unstable();
                self.err(
                    at(loc, "material"),
                    format!(
                        "unknown material `{name}` (defined: {})",
                        if known.is_empty() {
                            "none".to_string()
                        } else {
                            known.join(", ")
                        }
                    ),
                )
            })?),
        })
    }

    /// Places an asset file (`include`): its objects are appended to `objects`, placed by the
    /// entry's transform and named `<name>/<asset object>`, and its materials to `materials`
    /// (indices remapped) unless the entry's `material` overrides them all. The asset's camera,
    /// lights and options are not used.
    fn include(
        &mut self,
        o: RawObject,
        loc: &str,
        index: usize,
        names: &HashMap<String, usize>,
        materials: &mut Vec<Material>,
        objects: &mut Vec<Object>,
    ) -> Res<()> {
        let file = o.include.unwrap_or_default();
        let iloc = at(loc, "include");
        if o.primitive.is_some() {
            return Err(self.err(
                loc,
                "give either `include` (an asset file) or `primitive`, not both",
            ));
        }
        if file.is_empty() {
            return Err(self.err(iloc, "the include path must not be empty"));
        }
        let material = self.material_ref(o.material.as_deref(), loc, names)?;
        let timed = o.transform_samples.is_some();
        let placement = self.transform_samples(o.transform, o.transform_samples, loc)?;
        let path = self.dir.join(&file);
        let asset = if is_native(&path) {
            let key = file_key(&path);
            if let Some(start) = self.chain.iter().position(|k| *k == key) {
                let cycle: Vec<String> = self.chain[start..]
                    .iter()
                    .chain([&key])
                    .map(|k| k.display().to_string())
                    .collect();
                return Err(self.err(iloc, format!("include cycle: {}", cycle.join(" includes "))));
            }
            patches::read_text(&path).and_then(|text| parse_in(&text, &path, self.chain.clone()))
        } else {
            // Warnings about what the asset reader skipped have nowhere to go from here.
            crate::load_scene_with(&path, &crate::LoadOptions::default()).map(|(s, _)| s)
        }
        .map_err(|e| self.err(&iloc, format!("cannot read `{file}`: {e}")))?;
        let prefix = o.name.unwrap_or_else(|| format!("object{index}"));
        let offset = materials.len();
        if material.is_none() {
            materials.extend(asset.materials);
        }
        objects.reserve(asset.objects.len());
        for a in asset.objects {
            let object_to_world = if timed {
                // One sample per placement time; the asset's own motion is not kept.
                let first = a
                    .object_to_world
                    .first()
                    .map_or(Mat4::IDENTITY, |s| s.value);
                placement
                    .iter()
                    .map(|p| TimeSample {
                        time: p.time,
                        value: p.value * first,
                    })
                    .collect()
            } else {
                a.object_to_world
                    .iter()
                    .map(|s| TimeSample {
                        time: s.time,
                        value: placement[0].value * s.value,
                    })
                    .collect()
            };
            objects.push(Object {
                name: format!("{prefix}/{}", a.name),
                material: material.or(a.material.map(|m| m + offset)),
                object_to_world,
                primitive: a.primitive,
            });
        }
        Ok(())
    }

    fn primitive(&mut self, p: RawPrimitive, loc: &str) -> Res<Primitive> {
        use RawPrimitiveKind as K;
        let allowed: &[&str] = match p.kind {
            K::BicubicPatches => &["basis", "u_basis", "v_basis", "points"],
            K::BicubicPatchMesh => &[
                "basis", "u_basis", "v_basis", "nu", "nv", "u_wrap", "v_wrap", "points",
            ],
            K::BilinearPatches => &["points"],
            K::PolygonMesh => &[
                "points",
                "face_vertex_counts",
                "face_vertex_indices",
                "normals",
                "st",
            ],
            K::PatchFile => &["path"],
        };
        let present = [
            ("basis", p.basis.is_some()),
            ("u_basis", p.u_basis.is_some()),
            ("v_basis", p.v_basis.is_some()),
            ("nu", p.nu.is_some()),
            ("nv", p.nv.is_some()),
            ("u_wrap", p.u_wrap.is_some()),
            ("v_wrap", p.v_wrap.is_some()),
            ("points", p.points.is_some()),
            ("face_vertex_counts", p.face_vertex_counts.is_some()),
            ("face_vertex_indices", p.face_vertex_indices.is_some()),
            ("normals", p.normals.is_some()),
            ("st", p.st.is_some()),
            ("path", p.path.is_some()),
        ];
        self.only_fields(&present, allowed, p.kind.name(), "primitive", loc)?;
        let (u_basis, v_basis) = match (p.basis, p.u_basis, p.v_basis) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                return Err(self.err(loc, "give either `basis` or `u_basis`/`v_basis`, not both"))
            }
            (Some(b), None, None) => (Basis::from(b), Basis::from(b)),
            (None, u, v) => (
                u.map_or(Basis::Bezier, Basis::from),
                v.map_or(Basis::Bezier, Basis::from),
            ),
        };
        let kind = p.kind;
        let required = |field: &str| {
            self.err(
                loc,
                format!("missing field `{field}` ({} primitive)", kind.name()),
            )
        };
        match p.kind {
            K::BicubicPatches => {
                let ploc = at(loc, "points");
                let points_raw = p.points.ok_or_else(|| required("points"))?;
                let points = self.array(points_raw, &ploc)?;
                self.check(
                    !points.is_empty() && points.len() % 16 == 0,
                    || ploc.clone(),
                    &format!(
                        "bicubic patches need a positive multiple of 16 points, got {}",
                        points.len()
                    ),
                )?;
                Ok(Primitive::BicubicPatches {
                    u_basis,
                    v_basis,
                    points,
                })
            }
            K::BicubicPatchMesh => {
                let nu = p.nu.ok_or_else(|| required("nu"))? as usize;
                let nv = p.nv.ok_or_else(|| required("nv"))? as usize;
                let u_wrap = p.u_wrap.unwrap_or(false);
                let v_wrap = p.v_wrap.unwrap_or(false);
                patch_mesh_patches(nu, u_basis, u_wrap).map_err(|m| self.err(at(loc, "nu"), m))?;
                patch_mesh_patches(nv, v_basis, v_wrap).map_err(|m| self.err(at(loc, "nv"), m))?;
                let ploc = at(loc, "points");
                let points_raw = p.points.ok_or_else(|| required("points"))?;
                let points = self.array(points_raw, &ploc)?;
                // nu and nv are u32, so the product fits in u64.
                let want = nu as u64 * nv as u64;
                self.check(
                    points.len() as u64 == want,
                    || ploc.clone(),
                    &format!(
                        "a {nu} × {nv} mesh needs {want} points, got {}",
                        points.len()
                    ),
                )?;
                Ok(Primitive::BicubicPatchMesh {
                    u_basis,
                    v_basis,
                    nu,
                    nv,
                    u_wrap,
                    v_wrap,
                    points,
                })
            }
            K::BilinearPatches => {
                let ploc = at(loc, "points");
                let points_raw = p.points.ok_or_else(|| required("points"))?;
                let points = self.array(points_raw, &ploc)?;
                self.check(
                    !points.is_empty() && points.len() % 4 == 0,
                    || ploc.clone(),
                    &format!(
                        "bilinear patches need a positive multiple of 4 points, got {}",
                        points.len()
                    ),
                )?;
                Ok(Primitive::BilinearPatches { points })
            }
            K::PolygonMesh => {
                let points_raw = p.points.ok_or_else(|| required("points"))?;
                let counts_raw = p
                    .face_vertex_counts
                    .ok_or_else(|| required("face_vertex_counts"))?;
                let indices_raw = p
                    .face_vertex_indices
                    .ok_or_else(|| required("face_vertex_indices"))?;
                let ploc = at(loc, "points");
                let points = self.array(points_raw, &ploc)?;
                self.check(!points.is_empty(), || ploc.clone(), "a mesh needs points")?;
                let cloc = at(loc, "face_vertex_counts");
                let face_vertex_counts = self.array(counts_raw, &cloc)?;
                self.check(
                    !face_vertex_counts.is_empty(),
                    || cloc.clone(),
                    "a mesh needs at least one face",
                )?;
                let mut total: u64 = 0;
                for (i, &c) in face_vertex_counts.iter().enumerate() {
                    self.check(
                        c >= 3,
                        || idx(&cloc, i),
                        &format!("a face needs at least 3 vertices, got {c}"),
                    )?;
                    total += u64::from(c);
                }
                let iloc = at(loc, "face_vertex_indices");
                let face_vertex_indices = self.array(indices_raw, &iloc)?;
                self.check(
                    face_vertex_indices.len() as u64 == total,
                    || iloc.clone(),
                    &format!(
                        "the face vertex counts add up to {total} but there are {} indices",
                        face_vertex_indices.len()
                    ),
                )?;
                for (i, &v) in face_vertex_indices.iter().enumerate() {
                    self.check(
                        (v as usize) < points.len(),
                        || idx(&iloc, i),
                        &format!(
                            "vertex index {v} is out of range: there are {} points",
                            points.len()
                        ),
                    )?;
                }
                let normals = match p.normals {
                    None => None,
                    Some(n) => {
                        let nloc = at(loc, "normals");
                        let normals = self.array(n, &nloc)?;
                        self.check(
                            normals.len() == points.len(),
                            || nloc.clone(),
                            &format!(
                                "needs one normal per point ({}), got {}",
                                points.len(),
                                normals.len()
                            ),
                        )?;
                        Some(normals)
                    }
                };
                let st = match p.st {
                    None => None,
                    Some(s) => {
                        let sloc = at(loc, "st");
                        let st = self.array(s, &sloc)?;
                        self.check(
                            st.len() == points.len(),
                            || sloc.clone(),
                            &format!(
                                "needs one st pair per point ({}), got {}",
                                points.len(),
                                st.len()
                            ),
                        )?;
                        Some(st)
                    }
                };
                Ok(Primitive::PolygonMesh {
                    points,
                    face_vertex_counts,
                    face_vertex_indices,
                    normals,
                    st,
                })
            }
            K::PatchFile => {
                let rel = p.path.ok_or_else(|| required("path"))?;
                if rel.is_empty() {
                    return Err(self.err(at(loc, "path"), "the path must not be empty"));
                }
                let points = patches::read_patch_file(&self.dir.join(&rel))?;
                Ok(Primitive::BicubicPatches {
                    u_basis: Basis::Bezier,
                    v_basis: Basis::Bezier,
                    points,
                })
            }
        }
    }

    /// Resolves an array: inline as is, or a checked slice of a cached buffer file.
    fn array<T: Elem>(&mut self, a: Array<T>, loc: &str) -> Res<Vec<T>> {
        let r = match a {
            Array::Inline(v) => return Ok(v),
            Array::Buffer(r) => r,
        };
        if r.buffer.is_empty() {
            return Err(self.err(at(loc, "buffer"), "the buffer path must not be empty"));
        }
        let path = self.dir.join(&r.buffer);
        if !self.buffers.contains_key(&path) {
            let bytes = std::fs::read(&path).map_err(|source| ImportError::Io {
                path: path.clone(),
                source,
            })?;
            self.buffers.insert(path.clone(), bytes);
        }
        let bytes = &self.buffers[&path];
        let len = bytes.len() as u64;
        if r.byte_offset > len {
            return Err(self.err(
                at(loc, "byte_offset"),
                format!(
                    "byte_offset {} is past the end of buffer `{}` ({len} bytes)",
                    r.byte_offset, r.buffer
                ),
            ));
        }
        let available = (len - r.byte_offset) / T::BYTES as u64;
        if r.count > available {
            return Err(self.err(
                at(loc, "count"),
                format!(
                    "count {} of {} elements ({} bytes each) from byte_offset {} does not fit \
                     in buffer `{}` ({len} bytes; room for {available})",
                    r.count,
                    T::WHAT,
                    T::BYTES,
                    r.byte_offset,
                    r.buffer
                ),
            ));
        }
        // Both now fit in the file, so in memory.
        let start = r.byte_offset as usize;
        let end = start + r.count as usize * T::BYTES;
        let mut out = Vec::with_capacity(r.count as usize);
        for (i, chunk) in bytes[start..end].chunks_exact(T::BYTES).enumerate() {
            match T::from_le(chunk) {
                Some(v) => out.push(v),
                None => {
                    return Err(self.err(
                        idx(loc, i),
                        format!(
                            "element {i} read from buffer `{}` at byte {} is not finite \
                             (NaN or infinity)",
                            r.buffer,
                            start + i * T::BYTES
                        ),
                    ))
                }
            }
        }
        Ok(out)
    }
}

/// Power of a point or spot light that gives none, in watts.
pub const DEFAULT_POWER_W: f32 = 100.0;
/// Irradiance of a distant light that gives none, in W/m².
pub const DEFAULT_IRRADIANCE: f32 = 1.0;
/// Cone half-angle of a spot light that gives none, in degrees.
pub const DEFAULT_OUTER_DEG: f32 = 30.0;
/// A spot light's `inner_deg` defaults to this fraction of `outer_deg` (Blender's default spot
/// blend of 0.15).
pub const DEFAULT_INNER_FRACTION: f32 = 0.85;
/// Diffuse colour of matte, plastic and metallic-roughness materials that give none (Blender's
/// default surface).
pub const DEFAULT_ALBEDO: f32 = 0.8;

/// The width, in pixels, a pixel filter gets when the file names only its type: each shape's
/// natural support (box 1, triangle 2, gaussian 2 as RenderMan, Catmull-Rom and Mitchell 4,
/// Blackman-Harris 1.5 as Cycles). It exists so a bare `{"type": ...}` is well defined.
pub fn default_filter_width(kind: FilterKind) -> f32 {
    match kind {
        FilterKind::Box => 1.0,
        FilterKind::Triangle | FilterKind::Gaussian => 2.0,
        FilterKind::CatmullRom | FilterKind::Mitchell => 4.0,
        FilterKind::BlackmanHarris => 3.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patch_mesh_rule() {
        assert_eq!(patch_mesh_patches(4, Basis::Bezier, false), Ok(1));
        assert_eq!(patch_mesh_patches(13, Basis::Bezier, false), Ok(4));
        assert!(patch_mesh_patches(12, Basis::Bezier, false).is_err());
        assert!(patch_mesh_patches(3, Basis::BSpline, false).is_err());
        assert_eq!(patch_mesh_patches(7, Basis::BSpline, false), Ok(4));
        assert_eq!(patch_mesh_patches(8, Basis::CatmullRom, true), Ok(8));
        assert_eq!(patch_mesh_patches(6, Basis::Hermite, true), Ok(3));
        assert!(patch_mesh_patches(5, Basis::Hermite, true).is_err());
        assert!(patch_mesh_patches(0, Basis::BSpline, true).is_err());
        assert_eq!(patch_mesh_patches(8, Basis::Power, false), Ok(2));
    }

    #[test]
    fn num_rejects_overflow() {
        let e = serde_json::from_str::<Num>("1e39").unwrap_err().to_string();
        assert!(e.contains("not finite"), "{e}");
        assert_eq!(serde_json::from_str::<Num>("2").unwrap(), Num(2.0));
    }

    #[test]
    fn splat_forms() {
        let s: Splat<u32, 2> = serde_json::from_str("3").unwrap();
        assert_eq!(s.0, [3, 3]);
        let s: Splat<u32, 2> = serde_json::from_str("[2, 5]").unwrap();
        assert_eq!(s.0, [2, 5]);
        assert!(serde_json::from_str::<Splat<u32, 2>>("[2]").is_err());
        assert!(serde_json::from_str::<Splat<u32, 2>>("[2, 3, 4]").is_err());
        assert!(serde_json::from_str::<Splat<u32, 2>>("-1").is_err());
        assert!(serde_json::from_str::<Splat<u32, 2>>("1.5").is_err());
        let s: Splat<Num, 3> = serde_json::from_str("0.5").unwrap();
        assert_eq!(s.0, [Num(0.5); 3]);
    }
}
