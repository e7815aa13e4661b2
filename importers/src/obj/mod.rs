//! Wavefront OBJ (+ MTL) → scene description.
//!
//! Geometry is parsed by `tobj` with triangulation off (quads stay quads) and a single index
//! (a vertex is split where its texture coordinates or normals differ between faces). Before
//! `tobj` sees the text, this module checks every line itself so that bad input (a face naming an
//! absent vertex, a coordinate that is not a finite number, a face without vertices) is reported
//! with its line number and can never reach code that would panic. Materials come from the MTL
//! libraries the file names, parsed here (see [`read_with`] for the mapping). OpenSubdiv's
//! subdivision tag lines (`t crease …`) are ignored by the geometry reader and parsed by
//! [`read_tags`]. MTL libraries and texture maps must lie inside the OBJ file's folder tree
//! unless [`ObjOptions::references`] allows more ([`crate::files::confine`]); refused ones are
//! warnings.

mod check;
mod mtl;
mod tags;

use std::cell::RefCell;
use std::collections::HashSet;
use std::io::Cursor;
use std::path::Path;

use glam::{Mat4, Vec3};

use crate::defaults;
use crate::files::{self, References};
use crate::scene::{static_samples, Material, Object, Options, Primitive, SceneDescription};
use crate::ImportError;
use check::{check, normalise};
use mtl::{Confinement, Libraries};
use tags::{file_positions, parse_tags, tagged_cages};

/// How [`read_with`] places the file's geometry in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjOptions {
    /// The file is Z-up (as Blender's and many CAD exports are): turn it into the Y-up world with
    /// [`defaults::z_up_to_y_up`]. `false` (the default) takes the file as Y-up.
    pub up_z: bool,
    /// Uniform scale from file units to metres (1 by default); must be finite and positive.
    pub scale: f32,
    /// Whether `mtllib` and texture maps may name files outside the OBJ's folder tree
    /// (`--allow-external-files`); by default they may not.
    pub references: References,
}

impl Default for ObjOptions {
    /// Y-up, one file unit is one metre.
    fn default() -> Self {
        ObjOptions {
            up_z: false,
            scale: 1.0,
            references: References::Confined,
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
///
/// [`MaterialModel::Matte`]: crate::scene::MaterialModel::Matte
/// [`MaterialModel::Plastic`]: crate::scene::MaterialModel::Plastic
/// [`MaterialModel::MetallicRoughness`]: crate::scene::MaterialModel::MetallicRoughness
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

    let (models, materials) = load_models(&clean, path, options.references, &mut warnings)?;
    warn_undefined_materials(&summary.usemtl, &materials, path, &mut warnings);
    let objects = objects(models, materials.len(), options, path, &mut warnings)?;
    let objects = with_tags(objects, &clean, path, &mut warnings);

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

/// Has `tobj` read the checked, normalised text into its models, with the materials of the
/// MTL libraries the file names (parsed by [`Libraries`]); a library that does not parse is
/// the error.
fn load_models(
    clean: &str,
    path: &Path,
    references: References,
    warnings: &mut Vec<String>,
) -> Result<(Vec<tobj::Model>, Vec<Material>), ImportError> {
    let root = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let libraries = RefCell::new(Libraries {
        obj_path: path.to_path_buf(),
        materials: Vec::new(),
        error: None,
        warnings: Vec::new(),
        confinement: Confinement { root, references },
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
        libraries.borrow_mut().load(name)
    });
    let libraries = libraries.into_inner();
    if let Some(error) = libraries.error {
        return Err(error);
    }
    let (models, _) = loaded.map_err(|e| invalid(path, "file", e.to_string()))?;
    warnings.extend(libraries.warnings);
    Ok((models, libraries.materials))
}

/// Warns once for each `usemtl` name (with the line that first names it) that no library
/// defines.
fn warn_undefined_materials(
    usemtl: &[(String, usize)],
    materials: &[Material],
    path: &Path,
    warnings: &mut Vec<String>,
) {
    let names: HashSet<&str> = materials.iter().map(|m| m.name.as_str()).collect();
    let mut reported = HashSet::new();
    for (name, line) in usemtl {
        if !names.contains(name.as_str()) && reported.insert(name.as_str()) {
            warnings.push(format!(
                "{}: line {line}: material `{name}` is not defined; the default is used",
                path.display()
            ));
        }
    }
}

/// One object per `tobj` model with faces, named by the model (or the file stem), placed by
/// `options`; a material index past the `materials` known is dropped.
fn objects(
    models: Vec<tobj::Model>,
    materials: usize,
    options: &ObjOptions,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<Vec<Object>, ImportError> {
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
        let material = mesh.material_id.filter(|&m| m < materials);
        let primitive = mesh_primitive(mesh, &name, path, warnings)?;
        objects.push(Object {
            material,
            name,
            object_to_world: static_samples(object_to_world),
            deformation: Vec::new(),
            primitive,
        });
    }
    if objects.is_empty() {
        return Err(invalid(path, "file", "the file has no faces".to_string()));
    }
    Ok(objects)
}

/// The objects as Catmull-Clark cages when the text has subdivision tags; tags that cannot be
/// read are a warning and leave them polygons.
fn with_tags(
    objects: Vec<Object>,
    clean: &str,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Vec<Object> {
    match parse_tags(clean, path) {
        Ok(tags) if tags != SubdivisionTags::default() => {
            tagged_cages(objects, &tags, &file_positions(clean), warnings)
        }
        Ok(_) => objects,
        Err(e) => {
            warnings.push(format!("{e}; the subdivision tags are ignored"));
            objects
        }
    }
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
    files::read_text_lossy(path, files::Kind::Scene)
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
