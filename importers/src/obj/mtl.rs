//! MTL libraries: parsed here (not by `tobj`, which is handed the names only) into scene
//! materials with their texture maps.

use super::at_line;
use super::check::{finite, normalise};
use crate::files::{self, References};
use crate::scene::{
    AlphaMode, Channel, ImageSource, Material, MaterialModel, MaterialTextures, TextureRef, Wrap,
};
use crate::ImportError;
use glam::Vec3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The materials of the MTL libraries an OBJ file names, in the order `tobj` merges them.
pub(super) struct Libraries {
    /// The OBJ file, for messages.
    pub(super) obj_path: PathBuf,
    /// Every library's materials, in load order.
    pub(super) materials: Vec<Material>,
    /// The first library that could not be parsed: the whole read fails with it.
    pub(super) error: Option<ImportError>,
    /// Libraries that could not be read, texture maps ignored, ...
    pub(super) warnings: Vec<String>,
    /// The folder tree libraries and maps must stay in (the OBJ file's folder), unless
    /// external files are allowed.
    pub(super) confinement: Confinement,
}

/// Where the files an OBJ names may be: inside `root`'s tree, unless `references` allows any.
#[derive(Clone)]
pub(super) struct Confinement {
    /// The OBJ file's folder.
    pub(super) root: PathBuf,
    /// Whether files outside it are read.
    pub(super) references: References,
}

impl Confinement {
    /// The file `name` refers to from folder `from`, or why it is not read.
    fn resolve(&self, from: &Path, name: &str) -> Result<PathBuf, String> {
        files::confine(&self.root, from, name, self.references)
    }
}

impl Libraries {
    /// Loads library `name` (as the OBJ names it) for `tobj`: our own parse, handed to `tobj`
    /// as names only.
    pub(super) fn load(&mut self, name: &Path) -> tobj::MTLLoadResult {
        let root = self.confinement.root.clone();
        let full = match self.confinement.resolve(&root, &name.to_string_lossy()) {
            Ok(full) => full,
            Err(e) => {
                self.warnings.push(format!(
                    "{}: material library {e}; its materials are replaced by the default",
                    self.obj_path.display()
                ));
                return Err(tobj::LoadError::OpenFileFailed);
            }
        };
        let full = full.as_path();
        let text = match files::read_text_lossy(full, files::Kind::Text) {
            Ok(text) => text,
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
        match parse_mtl(&text, full, &self.confinement, &mut self.warnings) {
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
        // A dissolve below 1 or a dissolve map blends, as Blender's OBJ importer reads them.
        let blend = opacity < 1.0 || self.textures.opacity.is_some();
        Material {
            opacity: Vec3::splat(opacity.clamp(0.0, 1.0)),
            alpha_mode: if blend {
                AlphaMode::Blend
            } else {
                AlphaMode::Opaque
            },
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
    confinement: &Confinement,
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
            match texture_map(m, &lower, line[keyword.len()..].trim(), path, confinement) {
                Ok(true) => continue,
                Ok(false) => {}
                Err(e) => {
                    warnings.push(format!("{}: line {n}: {keyword} {e}", path.display()));
                    continue;
                }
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
/// material's slot; returns whether the keyword is one this reader maps, or why its file is
/// not read (outside the OBJ's folder).
fn texture_map(
    m: &mut RawMaterial,
    keyword: &str,
    rest: &str,
    mtl: &Path,
    confinement: &Confinement,
) -> Result<bool, String> {
    let slot = match keyword {
        "map_kd" => &mut m.textures.base_color,
        "map_ks" => &mut m.textures.specular,
        "bump" | "map_bump" | "norm" => &mut m.textures.normal,
        "map_d" => &mut m.textures.opacity,
        _ => return Ok(false),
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
        return Ok(true);
    }
    let dir = mtl.parent().unwrap_or(Path::new(""));
    texture.image = ImageSource::File(confinement.resolve(dir, &file.replace('\\', "/"))?);
    if let Some(scale) = bump_scale {
        m.textures.normal_scale = scale;
    }
    *slot = Some(texture);
    Ok(true)
}
