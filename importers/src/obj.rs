//! Wavefront OBJ (+ MTL) → scene description.
//!
//! Geometry is parsed by `tobj` with triangulation off (quads stay quads) and a single index
//! (a vertex is split where its texture coordinates or normals differ between faces). Before
//! `tobj` sees the text, this module checks every line itself so that bad input (a face naming an
//! absent vertex, a coordinate that is not a finite number, a face without vertices) is reported
//! with its line number and can never reach code that would panic. Materials come from the MTL
//! libraries the file names, parsed here (see [`read_with`] for the mapping). OpenSubdiv's
//! subdivision tag lines (`t crease …`) are ignored by the geometry reader and parsed by
//! [`read_tags`].

use std::cell::RefCell;
use std::collections::{BTreeMap, HashSet};
use std::io::Cursor;
use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};

use crate::defaults;
use crate::scene::{
    static_samples, Channel, ImageSource, InterpolateBoundary, Material, MaterialModel,
    MaterialTextures, Object, Options, Primitive, SceneDescription, TextureRef, Wrap,
};
use crate::subdivision;
use crate::ImportError;

/// How [`read_with`] places the file's geometry in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjOptions {
    /// The file is Z-up (as Blender's and many CAD exports are): turn it into the Y-up world with
    /// [`defaults::z_up_to_y_up`]. `false` (the default) takes the file as Y-up.
    pub up_z: bool,
    /// Uniform scale from file units to metres (1 by default); must be finite and positive.
    pub scale: f32,
}

impl Default for ObjOptions {
    /// Y-up, one file unit is one metre.
    fn default() -> Self {
        ObjOptions {
            up_z: false,
            scale: 1.0,
        }
    }
}

/// OpenSubdiv's subdivision tags from an OBJ file's `t` lines
/// (`t name nint/nfloat/nstring ints… floats… strings…`).
///
/// Vertex indices are 0-based indices into the file's `v` lines and face indices 0-based indices
/// into its faces, as OpenSubdiv writes them; they refer to the file's positions, not to the
/// vertices of [`read`]'s meshes (which are split where texture coordinates differ).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SubdivisionTags {
    /// Sharp edges: the two vertex indices of each edge and its sharpness.
    pub creases: Vec<([u32; 2], f32)>,
    /// Sharp vertices: vertex index and sharpness.
    pub corners: Vec<(u32, f32)>,
    /// Faces that are holes (not rendered, but shaping their neighbours).
    pub holes: Vec<u32>,
    /// The boundary interpolation rule as OpenSubdiv's files and RenderMan number it (0 none,
    /// 1 edges and corners, 2 edges only), when the file gives one.
    pub interpolate_boundary: Option<u32>,
}

/// Reads an OBJ file (and the MTL files it names) into a scene description, Y-up at scale 1.
/// Warnings (a missing MTL file, ignored texture maps) are dropped; use [`read_with`] to see them.
pub fn read(path: &Path) -> Result<SceneDescription, ImportError> {
    read_with(path, &ObjOptions::default()).map(|(scene, _)| scene)
}

/// Reads an OBJ file (and the MTL files it names) into a scene description placed by `options`,
/// with the warnings met on the way.
///
/// Each `o`/`g` group (split further where `usemtl` changes) becomes one object with a
/// [`Primitive::PolygonMesh`] holding the faces as written (no triangulation), per-vertex normals
/// when the file has them for every vertex (otherwise none, and the renderer shades each face
/// flat) and `st` from the texture coordinates when every vertex has them, turned to the scene
/// description's convention (t = 1 − v: OBJ's v = 0 is the bottom of the image, glTF's the top).
/// Points and lines (`f` with fewer than three vertices, `l`) are ignored with a warning.
///
/// Materials: `Kd` (0.8 when absent) gives [`MaterialModel::Matte`] when `Ks` is absent or black
/// and [`MaterialModel::Plastic`] (kd = ks = 1) otherwise; a non-black `Ke` gives
/// [`MaterialModel::MetallicRoughness`] with that emission, base colour `Kd` and metallic 0.
/// Roughness is 2/(`Ns`+2) clamped to [0.01, 1]; opacity is `d`, else 1 − `Tr`, else 1.
/// Texture maps, as Blender's OBJ importer reads them: `map_Kd` is the colour (base colour)
/// texture, `map_Ks` the specular colour (it makes the material plastic), `bump`, `map_Bump`
/// and `norm` a tangent-space normal map (`-bm` its scale), `map_d` the opacity (its alpha
/// channel when the image has one, else red; `-imfchan` picks another). Paths are relative to
/// the MTL file; the options `-s` (scale), `-o` (offset) and `-clamp on` are applied, others
/// skipped. Other maps (`map_Ka`, `map_Ns`, `disp`, `decal`, `refl`, ...) are ignored with one
/// warning per keyword and library. A library that cannot be read is a warning and its
/// materials are missing; objects without a (known) material get none.
///
/// The camera is [`defaults::auto_camera`] over the scene's bound, the lights
/// [`defaults::default_lights`], the options [`Options::default`].
pub fn read_with(
    path: &Path,
    options: &ObjOptions,
) -> Result<(SceneDescription, Vec<String>), ImportError> {
    if !(options.scale.is_finite() && options.scale > 0.0) {
        return Err(invalid(
            path,
            "options",
            format!(
                "the scale must be a finite positive number, not {}",
                options.scale
            ),
        ));
    }
    let text = read_text(path)?;
    let clean = normalise(&text);
    let mut warnings = Vec::new();
    let summary = check(&clean, path, &mut warnings)?;
    if summary.faces == 0 {
        return Err(invalid(
            path,
            "file",
            "the file has no faces (a polygon needs three or more vertices)".to_string(),
        ));
    }

    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let libraries = RefCell::new(Libraries {
        obj_path: path.to_path_buf(),
        materials: Vec::new(),
        error: None,
        warnings: Vec::new(),
    });
    // The update keeps this compiling when tobj's optional features add fields.
    #[allow(clippy::needless_update)]
    let load_options = tobj::LoadOptions {
        single_index: true,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let loaded = tobj::load_obj_buf(&mut Cursor::new(clean.as_bytes()), &load_options, |name| {
        libraries.borrow_mut().load(&dir.join(name))
    });
    let libraries = libraries.into_inner();
    if let Some(error) = libraries.error {
        return Err(error);
    }
    let (models, _) = loaded.map_err(|e| invalid(path, "file", e.to_string()))?;
    warnings.extend(libraries.warnings);
    let materials = libraries.materials;

    let names: HashSet<&str> = materials.iter().map(|m| m.name.as_str()).collect();
    let mut reported = HashSet::new();
    for (name, line) in &summary.usemtl {
        if !names.contains(name.as_str()) && reported.insert(name.as_str()) {
            warnings.push(format!(
                "{}: line {line}: material `{name}` is not defined; the default is used",
                path.display()
            ));
        }
    }

    let mut object_to_world = Mat4::from_scale(Vec3::splat(options.scale));
    if options.up_z {
        object_to_world *= defaults::z_up_to_y_up();
    }
    let stem = path
        .file_stem()
        .map_or_else(|| "obj".to_string(), |s| s.to_string_lossy().into_owned());
    let mut objects = Vec::new();
    for model in models {
        let name = if model.name.is_empty() {
            stem.clone()
        } else {
            model.name
        };
        let mesh = model.mesh;
        if mesh.indices.is_empty() {
            continue;
        }
        let material = mesh.material_id.filter(|&m| m < materials.len());
        let primitive = mesh_primitive(mesh, &name, path, &mut warnings)?;
        objects.push(Object {
            material,
            name,
            object_to_world: static_samples(object_to_world),
            primitive,
        });
    }
    if objects.is_empty() {
        return Err(invalid(path, "file", "the file has no faces".to_string()));
    }
    // Subdivision tags make the meshes cages; tags that cannot be read leave them polygons.
    match parse_tags(&clean, path) {
        Ok(tags) if tags != SubdivisionTags::default() => {
            objects = tagged_cages(objects, &tags, &file_positions(&clean), &mut warnings);
        }
        Ok(_) => {}
        Err(e) => warnings.push(format!("{e}; the subdivision tags are ignored")),
    }

    let options = Options::default();
    let (min, max) = defaults::world_bound(&objects).unwrap_or((Vec3::ZERO, Vec3::ZERO));
    let aspect = options.resolution[0] as f32 / options.resolution[1] as f32;
    let scene = SceneDescription {
        camera: defaults::auto_camera(min, max, aspect),
        options,
        lights: defaults::default_lights(),
        materials,
        objects,
    };
    Ok((scene, warnings))
}

/// Reads the subdivision tags (`t crease`, `t corner`, `t hole`, `t interpolateboundary`) of an
/// OBJ file written in OpenSubdiv's format; other tags (`creasemethod`, `smoothtriangles`, …)
/// are skipped. A malformed tag, or one naming a vertex or face the file lacks, is an
/// [`ImportError::Invalid`] with its line number.
pub fn read_tags(path: &Path) -> Result<SubdivisionTags, ImportError> {
    let text = read_text(path)?;
    parse_tags(&normalise(&text), path)
}

fn invalid(path: &Path, location: &str, message: String) -> ImportError {
    ImportError::Invalid {
        path: path.to_path_buf(),
        location: location.to_string(),
        message,
    }
}

fn at_line(path: &Path, line: usize, message: String) -> ImportError {
    invalid(path, &format!("line {line}"), message)
}

fn read_text(path: &Path) -> Result<String, ImportError> {
    let bytes = std::fs::read(path).map_err(|source| ImportError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// The text with comments cut, each line trimmed and its keyword followed by one space, line
/// for line (so line numbers stay), which is the form `tobj` parses reliably (it splits
/// `usemtl`/`mtllib` at the first space and has no trailing comments).
fn normalise(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        if let Some((keyword, rest)) = line.split_once(char::is_whitespace) {
            out.push_str(keyword);
            out.push(' ');
            let rest = rest.trim();
            // Vertex colours are not used, and tobj rejects a file where only some vertices
            // have them: keep x y z (and w).
            let words = rest.split_whitespace().count();
            if keyword == "v" && words == 6 {
                let xyz: Vec<&str> = rest.split_whitespace().take(3).collect();
                out.push_str(&xyz.join(" "));
            } else {
                out.push_str(rest);
            }
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

/// What [`check`] learned about a file.
struct Summary {
    /// Polygons (faces of three or more vertices).
    faces: usize,
    /// Every `usemtl` name with its line number.
    usemtl: Vec<(String, usize)>,
}

/// Parses a number, requiring it to be finite.
fn finite(word: Option<&str>, what: &str, path: &Path, line: usize) -> Result<f32, ImportError> {
    let word = word.ok_or_else(|| at_line(path, line, format!("{what} is missing")))?;
    let value: f32 = word
        .parse()
        .map_err(|_| at_line(path, line, format!("{what} `{word}` is not a number")))?;
    if !value.is_finite() {
        return Err(at_line(
            path,
            line,
            format!("{what} `{word}` is not a finite number"),
        ));
    }
    Ok(value)
}

/// Checks every line `tobj` will interpret, so that it only sees input it handles without
/// error or panic, and reports problems with line numbers.
fn check(text: &str, path: &Path, warnings: &mut Vec<String>) -> Result<Summary, ImportError> {
    // Totals first: OBJ allows a face to name (by positive index) an element defined later.
    let (mut total_v, mut total_vt, mut total_vn) = (0usize, 0usize, 0usize);
    for line in text.lines() {
        match line.split_whitespace().next() {
            Some("v") => total_v += 1,
            Some("vt") => total_vt += 1,
            Some("vn") => total_vn += 1,
            _ => {}
        }
    }
    let (mut seen_v, mut seen_vt, mut seen_vn) = (0usize, 0usize, 0usize);
    let mut summary = Summary {
        faces: 0,
        usemtl: Vec::new(),
    };
    let mut small_faces = 0usize;
    let mut lines = 0usize;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                for axis in ["x", "y", "z"] {
                    finite(words.next(), &format!("vertex {axis}"), path, n)?;
                }
                let rest: Vec<&str> = words.take(4).collect();
                match rest.len() {
                    0 => {}
                    1 => {
                        let w = finite(Some(rest[0]), "vertex w", path, n)?;
                        if w == 0.0 {
                            return Err(at_line(path, n, "vertex w is zero".to_string()));
                        }
                    }
                    3 => {
                        for word in rest {
                            finite(Some(word), "vertex colour", path, n)?;
                        }
                    }
                    _ => {
                        return Err(at_line(
                            path,
                            n,
                            "a vertex has 3 coordinates, optionally followed by w or an RGB \
                             colour"
                                .to_string(),
                        ))
                    }
                }
                seen_v += 1;
            }
            Some("vt") => {
                finite(words.next(), "texture coordinate u", path, n)?;
                finite(words.next(), "texture coordinate v", path, n)?;
                seen_vt += 1;
            }
            Some("vn") => {
                for axis in ["x", "y", "z"] {
                    finite(words.next(), &format!("normal {axis}"), path, n)?;
                }
                seen_vn += 1;
            }
            Some(keyword @ ("f" | "l")) => {
                let mut count = 0usize;
                for token in words {
                    count += 1;
                    let mut parts = token.split('/');
                    let kinds = [
                        ("vertex", total_v, seen_v, true),
                        ("texture coordinate", total_vt, seen_vt, false),
                        ("normal", total_vn, seen_vn, false),
                    ];
                    for (kind, total, seen, required) in kinds {
                        let part = parts.next().unwrap_or("");
                        if part.is_empty() {
                            if required {
                                return Err(at_line(path, n, format!("`{token}` names no vertex")));
                            }
                            continue;
                        }
                        let index: i64 = part.parse().map_err(|_| {
                            at_line(path, n, format!("`{token}` is not a vertex reference"))
                        })?;
                        // Faces naming texture coordinates or normals the file lacks are
                        // accepted (the control cages do it); tobj then ignores those parts.
                        if keyword == "l" || (!required && total == 0) {
                            continue;
                        }
                        let valid = match index {
                            0 => false,
                            i if i > 0 => (i as u64) <= total as u64,
                            i => i.unsigned_abs() <= seen as u64,
                        };
                        if !valid {
                            let have = if index < 0 { seen } else { total };
                            return Err(at_line(
                                path,
                                n,
                                format!(
                                    "a face refers to {kind} {index}, but the file has {have} \
                                     {kind}{} {}",
                                    if have == 1 { "" } else { "s" },
                                    if index < 0 { "before it" } else { "in all" }
                                ),
                            ));
                        }
                    }
                    if parts.next().is_some() {
                        return Err(at_line(
                            path,
                            n,
                            format!("`{token}` has more than three indices"),
                        ));
                    }
                }
                if keyword == "l" {
                    lines += 1;
                } else if count == 0 {
                    return Err(at_line(path, n, "a face has no vertices".to_string()));
                } else if count < 3 {
                    small_faces += 1;
                } else {
                    summary.faces += 1;
                }
            }
            Some("usemtl") => {
                let name = line.split_once(' ').map_or("", |(_, r)| r.trim());
                if name.is_empty() {
                    return Err(at_line(path, n, "usemtl names no material".to_string()));
                }
                summary.usemtl.push((name.to_string(), n));
            }
            _ => {}
        }
    }
    if small_faces > 0 {
        warnings.push(format!(
            "{}: {small_faces} face(s) with fewer than three vertices ignored",
            path.display()
        ));
    }
    if lines > 0 {
        warnings.push(format!("{}: {lines} line(s) (`l`) ignored", path.display()));
    }
    Ok(summary)
}

/// The materials of the MTL libraries an OBJ file names, in the order `tobj` merges them.
struct Libraries {
    obj_path: PathBuf,
    materials: Vec<Material>,
    error: Option<ImportError>,
    warnings: Vec<String>,
}

impl Libraries {
    /// Loads one library for `tobj`: our own parse, handed to `tobj` as names only.
    fn load(&mut self, full: &Path) -> tobj::MTLLoadResult {
        let text = match std::fs::read(full) {
            Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
            Err(e) => {
                self.warnings.push(format!(
                    "{}: material library {} could not be read ({e}); its materials are \
                     replaced by the default",
                    self.obj_path.display(),
                    full.display()
                ));
                return Err(tobj::LoadError::OpenFileFailed);
            }
        };
        match parse_mtl(&text, full, &mut self.warnings) {
            Ok(materials) => {
                let map = materials
                    .iter()
                    .enumerate()
                    .map(|(i, m)| (m.name.clone(), i))
                    .collect();
                let names = materials
                    .iter()
                    .map(|m| tobj::Material {
                        name: m.name.clone(),
                        ..Default::default()
                    })
                    .collect();
                self.materials.extend(materials);
                Ok((names, map))
            }
            Err(e) => {
                self.error.get_or_insert(e);
                Err(tobj::LoadError::MaterialParseError)
            }
        }
    }
}

/// One `newmtl` block's values as written.
#[derive(Default)]
struct RawMaterial {
    name: String,
    kd: Option<Vec3>,
    ks: Option<Vec3>,
    ke: Option<Vec3>,
    ns: Option<f32>,
    d: Option<f32>,
    tr: Option<f32>,
    textures: MaterialTextures,
}

impl RawMaterial {
    fn into_material(self) -> Material {
        let color = self.kd.unwrap_or(Vec3::splat(0.8)).max(Vec3::ZERO);
        let roughness = (2.0 / (self.ns.unwrap_or(0.0).max(0.0) + 2.0)).clamp(0.01, 1.0);
        let ks = self.ks.unwrap_or(Vec3::ZERO).max(Vec3::ZERO);
        let ke = self.ke.unwrap_or(Vec3::ZERO).max(Vec3::ZERO);
        let model = if ke != Vec3::ZERO {
            MaterialModel::MetallicRoughness {
                base_color: color,
                metallic: 0.0,
                roughness,
                emissive: ke,
            }
        } else if ks != Vec3::ZERO || self.textures.specular.is_some() {
            MaterialModel::Plastic {
                color,
                specular_color: if self.ks.is_some() { ks } else { Vec3::ONE },
                kd: 1.0,
                ks: 1.0,
                roughness,
            }
        } else {
            MaterialModel::Matte { color }
        };
        let opacity = self.d.or(self.tr.map(|t| 1.0 - t)).unwrap_or(1.0);
        Material {
            opacity: Vec3::splat(opacity.clamp(0.0, 1.0)),
            textures: self.textures,
            ..Material::new(self.name, model)
        }
    }
}

/// Parses an MTL library. Numbers that are not finite are errors naming the line; texture maps
/// and colour forms other than RGB are warnings.
fn parse_mtl(
    text: &str,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<Vec<Material>, ImportError> {
    let mut materials = Vec::new();
    let mut current: Option<RawMaterial> = None;
    let mut maps: BTreeMap<String, usize> = BTreeMap::new();
    for (i, line) in normalise(text).lines().enumerate() {
        let n = i + 1;
        let mut words = line.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        if keyword == "newmtl" {
            let name = line[keyword.len()..].trim();
            if name.is_empty() {
                return Err(at_line(path, n, "newmtl names no material".to_string()));
            }
            if let Some(m) = current.take() {
                materials.push(m.into_material());
            }
            current = Some(RawMaterial {
                name: name.to_string(),
                ..Default::default()
            });
            continue;
        }
        let lower = keyword.to_ascii_lowercase();
        if let Some(m) = current.as_mut() {
            if texture_map(m, &lower, line[keyword.len()..].trim(), path) {
                continue;
            }
        }
        if lower.starts_with("map_")
            || matches!(lower.as_str(), "bump" | "disp" | "decal" | "refl" | "norm")
        {
            *maps.entry(keyword.to_string()).or_default() += 1;
            continue;
        }
        let Some(m) = current.as_mut() else {
            continue;
        };
        match keyword {
            "Kd" | "Ks" | "Ke" => {
                let words: Vec<&str> = words.take(4).collect();
                let colour = match words.as_slice() {
                    [first, ..] if first.parse::<f32>().is_err() => {
                        warnings.push(format!(
                            "{}: line {n}: `{keyword} {first}` colours are not supported; \
                             ignored",
                            path.display()
                        ));
                        continue;
                    }
                    [r] => Vec3::splat(finite(Some(r), keyword, path, n)?),
                    [r, g, b] => Vec3::new(
                        finite(Some(r), keyword, path, n)?,
                        finite(Some(g), keyword, path, n)?,
                        finite(Some(b), keyword, path, n)?,
                    ),
                    _ => {
                        return Err(at_line(
                            path,
                            n,
                            format!("{keyword} needs one or three numbers"),
                        ))
                    }
                };
                match keyword {
                    "Kd" => m.kd = Some(colour),
                    "Ks" => m.ks = Some(colour),
                    _ => m.ke = Some(colour),
                }
            }
            "Ns" => m.ns = Some(finite(words.next(), keyword, path, n)?),
            "d" => {
                // `d -halo 0.5` is an old form; take its number.
                let word = words.find(|w| !w.starts_with('-') || w.parse::<f32>().is_ok());
                m.d = Some(finite(word, keyword, path, n)?);
            }
            "Tr" => m.tr = Some(finite(words.next(), keyword, path, n)?),
            _ => {}
        }
    }
    if let Some(m) = current {
        materials.push(m.into_material());
    }
    for (keyword, count) in maps {
        warnings.push(format!(
            "{}: `{keyword}` ({count} time{}) ignored: texture maps are not supported",
            path.display(),
            if count == 1 { "" } else { "s" }
        ));
    }
    Ok(materials)
}

/// Reads a texture map line (`keyword` lower-cased, `rest` its options and file name) into the
/// material's slot; returns whether the keyword is one this reader maps.
fn texture_map(m: &mut RawMaterial, keyword: &str, rest: &str, mtl: &Path) -> bool {
    let slot = match keyword {
        "map_kd" => &mut m.textures.base_color,
        "map_ks" => &mut m.textures.specular,
        "bump" | "map_bump" | "norm" => &mut m.textures.normal,
        "map_d" => &mut m.textures.opacity,
        _ => return false,
    };
    let words: Vec<&str> = rest.split_whitespace().collect();
    let mut texture = TextureRef::new(ImageSource::File(PathBuf::new()));
    let mut bump_scale = None;
    let mut i = 0;
    let numbers = |from: usize, most: usize| {
        words[from..]
            .iter()
            .take(most)
            .map_while(|w| w.parse::<f32>().ok().filter(|x| x.is_finite()))
            .collect::<Vec<f32>>()
    };
    while i < words.len() && words[i].starts_with('-') && words[i].len() > 1 {
        let option = words[i].to_ascii_lowercase();
        i += 1;
        match option.as_str() {
            "-s" | "-o" | "-t" => {
                let v = numbers(i, 3);
                i += v.len();
                let xy = glam::Vec2::new(
                    v.first().copied().unwrap_or(0.0),
                    v.get(1).copied().unwrap_or(0.0),
                );
                match option.as_str() {
                    "-s" => texture.scale = xy,
                    "-o" => texture.offset = xy,
                    _ => {}
                }
            }
            "-mm" => i += numbers(i, 2).len(),
            "-bm" => {
                let v = numbers(i, 1);
                i += v.len();
                bump_scale = v.first().copied();
            }
            "-clamp" => {
                if words.get(i).is_some_and(|w| w.eq_ignore_ascii_case("on")) {
                    texture.wrap = [Wrap::Clamp; 2];
                }
                i += 1;
            }
            "-imfchan" => {
                texture.channel = match words.get(i).map(|w| w.to_ascii_lowercase()).as_deref() {
                    Some("r") => Some(Channel::R),
                    Some("g") => Some(Channel::G),
                    Some("b") => Some(Channel::B),
                    Some("m") | Some("l") | Some("z") => Some(Channel::A),
                    _ => None,
                };
                i += 1;
            }
            // Options with one word of argument: -blendu, -blendv, -cc, -boost, -texres, -type.
            _ => i += 1,
        }
    }
    let file = words.get(i..).unwrap_or_default().join(" ");
    if file.is_empty() {
        return true;
    }
    let dir = mtl.parent().unwrap_or(Path::new(""));
    texture.image = ImageSource::File(dir.join(file.replace('\\', "/")));
    if let Some(scale) = bump_scale {
        m.textures.normal_scale = scale;
    }
    *slot = Some(texture);
    true
}

/// Turns one `tobj` mesh into a polygon mesh, checking what `tobj` produced.
fn mesh_primitive(
    mesh: tobj::Mesh,
    name: &str,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<Primitive, ImportError> {
    let location = format!("object `{name}`");
    let bad = |message: &str| invalid(path, &location, message.to_string());
    if mesh.positions.len() % 3 != 0 {
        return Err(bad("positions are not triples"));
    }
    let points: Vec<Vec3> = mesh
        .positions
        .chunks_exact(3)
        .map(|p| Vec3::new(p[0], p[1], p[2]))
        .collect();
    if !points.iter().all(|p| p.is_finite()) {
        return Err(bad("a vertex position is not finite"));
    }
    let face_vertex_counts = if mesh.face_arities.is_empty() {
        if mesh.indices.len() % 3 != 0 {
            return Err(bad("triangle indices are not triples"));
        }
        vec![3; mesh.indices.len() / 3]
    } else {
        mesh.face_arities
    };
    let total: u64 = face_vertex_counts.iter().map(|&c| u64::from(c)).sum();
    if total != mesh.indices.len() as u64 || face_vertex_counts.iter().any(|&c| c < 3) {
        return Err(bad("face sizes do not match the face vertex indices"));
    }
    if mesh.indices.iter().any(|&i| i as usize >= points.len()) {
        return Err(bad("a face refers to a vertex that does not exist"));
    }
    let normals = if mesh.normals.is_empty() {
        None
    } else if mesh.normals.len() == mesh.positions.len() {
        Some(
            mesh.normals
                .chunks_exact(3)
                .map(|n| Vec3::new(n[0], n[1], n[2]))
                .collect(),
        )
    } else {
        warnings.push(format!(
            "{}: {location}: only some vertices have normals; the object is shaded flat",
            path.display()
        ));
        None
    };
    let st = if mesh.texcoords.is_empty() {
        None
    } else if mesh.texcoords.len() == 2 * points.len() {
        Some(
            mesh.texcoords
                .chunks_exact(2)
                .map(|t| [t[0], 1.0 - t[1]])
                .collect(),
        )
    } else {
        warnings.push(format!(
            "{}: {location}: only some vertices have texture coordinates; they are dropped",
            path.display()
        ));
        None
    };
    Ok(Primitive::PolygonMesh {
        points,
        face_vertex_counts,
        face_vertex_indices: mesh.indices,
        normals,
        st,
        st_indices: None,
        st1: None,
        colors: None,
    })
}

/// The positions of the `v` lines of normalised text, parsed as `tobj` parses them (unparsable
/// ones, already reported by [`check`], are NaN and match nothing).
fn file_positions(text: &str) -> Vec<Vec3> {
    text.lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|rest| {
            let mut w = rest
                .split_whitespace()
                .map(|x| x.parse::<f32>().unwrap_or(f32::NAN));
            let mut next = || w.next().unwrap_or(f32::NAN);
            Vec3::new(next(), next(), next())
        })
        .collect()
}

/// The objects as Catmull-Clark cages carrying the file's subdivision tags. Tags name the
/// file's vertices and faces; the objects' vertices are `tobj`'s (split where texture
/// coordinates differ), so each object is welded by position ([`subdivision::cage_from_polygons`])
/// and a tag vertex is found by its position, a tag face by counting faces through the objects.
fn tagged_cages(
    objects: Vec<Object>,
    tags: &SubdivisionTags,
    positions: &[Vec3],
    warnings: &mut Vec<String>,
) -> Vec<Object> {
    let mut first_face = 0u32;
    let mut out = Vec::with_capacity(objects.len());
    for mut object in objects {
        let Primitive::PolygonMesh {
            points,
            face_vertex_counts,
            face_vertex_indices,
            st,
            ..
        } = &object.primitive
        else {
            out.push(object);
            continue;
        };
        let mut w = Vec::new();
        let welded = subdivision::cage_from_polygons(
            points,
            face_vertex_counts,
            face_vertex_indices,
            st.as_deref(),
            &mut w,
        );
        warnings.extend(
            w.into_iter()
                .map(|m| format!("object `{}`: {m}", object.name)),
        );
        let by_position: std::collections::HashMap<[u32; 3], u32> = points
            .iter()
            .zip(&welded.vertex_map)
            .map(|(p, &v)| ((*p + Vec3::ZERO).to_array().map(f32::to_bits), v))
            .collect();
        let vertex = |file_index: u32| {
            positions
                .get(file_index as usize)
                .and_then(|p| by_position.get(&(*p + Vec3::ZERO).to_array().map(f32::to_bits)))
                .copied()
        };
        let faces = face_vertex_counts.len() as u32;
        let mut mesh = welded.mesh;
        mesh.creases = tags
            .creases
            .iter()
            .filter_map(|&([a, b], s)| Some(([vertex(a)?, vertex(b)?], s)))
            .collect();
        mesh.corners = tags
            .corners
            .iter()
            .filter_map(|&(v, s)| Some((vertex(v)?, s)))
            .collect();
        mesh.holes = tags
            .holes
            .iter()
            .filter(|&&f| f >= first_face && f < first_face + faces)
            .filter_map(|&f| welded.face_map[(f - first_face) as usize])
            .collect();
        if let Some(rule) = tags.interpolate_boundary {
            mesh.interpolate_boundary = match rule {
                0 => InterpolateBoundary::None,
                2 => InterpolateBoundary::EdgeOnly,
                _ => InterpolateBoundary::EdgeAndCorner,
            };
        }
        first_face += faces;
        if mesh.face_vertex_counts.is_empty() {
            continue;
        }
        object.primitive = Primitive::SubdivisionMesh(mesh);
        out.push(object);
    }
    out
}

/// Parses the `t` lines of normalised OBJ text.
fn parse_tags(text: &str, path: &Path) -> Result<SubdivisionTags, ImportError> {
    let (mut vertices, mut faces) = (0u64, 0u64);
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => vertices += 1,
            Some("f") if words.count() >= 3 => faces += 1,
            _ => {}
        }
    }
    let mut tags = SubdivisionTags::default();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let mut words = line.split_whitespace();
        if words.next() != Some("t") {
            continue;
        }
        let name = words
            .next()
            .ok_or_else(|| at_line(path, n, "a tag has no name".to_string()))?;
        let counts = words.next().unwrap_or("");
        let counts: Vec<usize> = counts
            .split('/')
            .map(str::parse)
            .collect::<Result<_, _>>()
            .ok()
            .filter(|c: &Vec<usize>| c.len() == 3)
            .ok_or_else(|| {
                at_line(
                    path,
                    n,
                    format!("tag `{name}` needs its argument counts as nint/nfloat/nstring"),
                )
            })?;
        let args: Vec<&str> = words.collect();
        let announced = counts
            .iter()
            .try_fold(0u64, |sum, &c| sum.checked_add(c as u64));
        if announced != Some(args.len() as u64) {
            return Err(at_line(
                path,
                n,
                format!(
                    "tag `{name}` announces {}/{}/{} arguments but has {}",
                    counts[0],
                    counts[1],
                    counts[2],
                    args.len()
                ),
            ));
        }
        let (ints, rest) = args.split_at(counts[0]);
        let floats = &rest[..counts[1]];
        let ints: Vec<u32> = ints
            .iter()
            .map(|w| w.parse::<u32>())
            .collect::<Result<_, _>>()
            .map_err(|_| {
                at_line(
                    path,
                    n,
                    format!("tag `{name}`: an index is not a non-negative integer"),
                )
            })?;
        let floats: Vec<f32> = floats
            .iter()
            .map(|w| finite(Some(w), &format!("tag `{name}` value"), path, n))
            .collect::<Result<_, _>>()?;
        let check_range = |what: &str, index: u32, count: u64| {
            if u64::from(index) < count {
                Ok(())
            } else {
                Err(at_line(
                    path,
                    n,
                    format!("tag `{name}` names {what} {index}, but the file has {count}"),
                ))
            }
        };
        // One value for every element, or one for each.
        let value = |k: usize, elements: usize| -> Result<f32, ImportError> {
            match floats.len() {
                1 => Ok(floats[0]),
                l if l == elements => Ok(floats[k]),
                l => Err(at_line(
                    path,
                    n,
                    format!("tag `{name}` has {l} values for {elements} elements"),
                )),
            }
        };
        match name {
            "crease" => {
                if ints.is_empty() || ints.len() % 2 != 0 {
                    return Err(at_line(
                        path,
                        n,
                        "a crease needs pairs of vertex indices".to_string(),
                    ));
                }
                let edges = ints.len() / 2;
                for (k, pair) in ints.chunks_exact(2).enumerate() {
                    check_range("vertex", pair[0], vertices)?;
                    check_range("vertex", pair[1], vertices)?;
                    tags.creases.push(([pair[0], pair[1]], value(k, edges)?));
                }
            }
            "corner" => {
                for (k, &v) in ints.iter().enumerate() {
                    check_range("vertex", v, vertices)?;
                    tags.corners.push((v, value(k, ints.len())?));
                }
            }
            "hole" => {
                for &f in &ints {
                    check_range("face", f, faces)?;
                    tags.holes.push(f);
                }
            }
            "interpolateboundary" => {
                let &[rule] = ints.as_slice() else {
                    return Err(at_line(
                        path,
                        n,
                        "interpolateboundary needs one integer".to_string(),
                    ));
                };
                tags.interpolate_boundary = Some(rule);
            }
            _ => {}
        }
    }
    Ok(tags)
}
