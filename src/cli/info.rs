//! `reyes info`: describes a scene or asset file as the renderer will see it, as readable text
//! or (`--json`) as one JSON object for scripts. Both come from one [`Summary`], so they say
//! the same things.

use std::path::Path;

use glam::{Mat4, Vec3};
use reyes::scene::Scene;
use reyes_importers::files::References;
use reyes_importers::{usd, usd_cache};
use reyes_scene::basis::patch_mesh_patches;
use reyes_scene::time::{seconds_to_frame, FRAMES_PER_SECOND};
use reyes_scene::{
    Camera, FilterKind, Light, Material, MaterialModel, Object, Options, Primitive, Projection,
    SceneDescription,
};
use serde::Serialize;

use super::args::AssetArgs;
use super::render::load;
use super::Failure;

/// `reyes info`: prints what a scene file holds (camera, lights, materials, objects, options and
/// the primitives they make; for USD also the stage's facts, for glTF the file's contents,
/// cameras and animations) without rendering it; with `json`, the same as one JSON object.
pub fn run_info(file: &Path, asset: &AssetArgs, json: bool) -> Result<(), Failure> {
    let options = asset.load_options().map_err(Failure::Usage)?;
    let (desc, stage) = if usd::is_usd(file) {
        // The frame goes with the job, as a render's does, so both find the same cached frame.
        let usd_options = usd::UsdOptions {
            frame: None,
            camera: options.camera.as_ref().map(usd::camera_arg),
            shutter: None,
            max_objects: Some(options.budget.max_objects),
        };
        let job = usd::UsdJob {
            frame: options.frame,
            shutter_seconds: None,
        };
        let cache = options.usd_cache.as_deref();
        let (desc, report) = usd_cache::read_batch(cache, file, &usd_options, &[job])
            .map_err(|e| e.to_string())?
            .remove(0);
        for w in &report.warnings {
            eprintln!("warning: {}: {w}", file.display());
        }
        (desc, Some(report))
    } else {
        (load(file, &options)?, None)
    };
    let built = Scene::build(&desc).map_err(|e| format!("{}: {e}", file.display()))?;
    for w in &built.warnings {
        eprintln!("warning: {}: {w}", file.display());
    }
    let is_gltf = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"));
    let summary = Summary {
        file: file.display().to_string(),
        usd: stage.iter().flat_map(usd::describe).collect(),
        camera: CameraSummary::of(&desc.camera),
        lights: desc.lights.iter().map(LightSummary::of).collect(),
        materials: desc.materials.iter().map(MaterialSummary::of).collect(),
        objects: objects(&desc, &built),
        options: OptionsSummary::of(&desc.options),
        primitives: PrimitiveCounts::of(&built),
        gltf: if is_gltf {
            Some(GltfSummary::of(file, options.references)?)
        } else {
            None
        },
    };
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).expect("the summary serialises")
        );
    } else {
        for line in summary.lines() {
            println!("{line}");
        }
    }
    Ok(())
}

/// Everything `reyes info` says about a file. Lengths are in metres and angles in degrees, as
/// the scene format gives them; the field names carry the units for scripts.
#[derive(Serialize)]
struct Summary {
    /// The file, as given on the command line.
    file: String,
    /// USD only: the stage's time codes, frame rate, upAxis, metersPerUnit and cameras, one
    /// line each (empty for other formats).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    usd: Vec<String>,
    /// The camera rendered through.
    camera: CameraSummary,
    /// The lights, in the scene's order.
    lights: Vec<LightSummary>,
    /// The materials, in the scene's order.
    materials: Vec<MaterialSummary>,
    /// The objects, in the scene's order.
    objects: Vec<ObjectSummary>,
    /// The render options.
    options: OptionsSummary,
    /// What the renderer made of the objects.
    primitives: PrimitiveCounts,
    /// glTF only: what the file holds beyond the scene read from it.
    #[serde(skip_serializing_if = "Option::is_none")]
    gltf: Option<GltfSummary>,
}

/// The camera: projection, placement, clipping, shutter and lens.
#[derive(Serialize)]
struct CameraSummary {
    /// `"perspective"` or `"orthographic"`.
    projection: &'static str,
    /// Perspective: the full vertical field of view.
    #[serde(skip_serializing_if = "Option::is_none")]
    vertical_fov_deg: Option<f32>,
    /// Orthographic: the height of the view volume (twice glTF's `ymag`).
    #[serde(skip_serializing_if = "Option::is_none")]
    ortho_height_m: Option<f32>,
    /// Where the camera is, at the shutter's opening.
    position_m: [f32; 3],
    /// The unit direction it looks along (its −Z axis).
    look_direction: [f32; 3],
    /// Near clipping distance.
    near_m: f32,
    /// Far clipping distance.
    far_m: f32,
    /// Shutter open and close in seconds, when the shutter is open for a while (motion blur).
    #[serde(skip_serializing_if = "Option::is_none")]
    shutter_s: Option<[f32; 2]>,
    /// Lens f-stop (depth of field); absent for a pinhole.
    #[serde(skip_serializing_if = "Option::is_none")]
    fstop: Option<f32>,
    /// Distance to the plane in focus.
    #[serde(skip_serializing_if = "Option::is_none")]
    focus_distance_m: Option<f32>,
    /// Lens focal length.
    #[serde(skip_serializing_if = "Option::is_none")]
    focal_length_mm: Option<f32>,
}

impl CameraSummary {
    /// The summary of `c`, placed where it is at its first transform sample.
    fn of(c: &Camera) -> CameraSummary {
        let m = c
            .camera_to_world
            .first()
            .map_or(Mat4::IDENTITY, |s| s.value);
        let (vertical_fov_deg, ortho_height_m) = match c.projection {
            Projection::Perspective { yfov_deg } => (Some(yfov_deg), None),
            Projection::Orthographic { ymag } => (None, Some(2.0 * ymag)),
        };
        CameraSummary {
            projection: match c.projection {
                Projection::Perspective { .. } => "perspective",
                Projection::Orthographic { .. } => "orthographic",
            },
            vertical_fov_deg,
            ortho_height_m,
            position_m: m.w_axis.truncate().to_array(),
            look_direction: direction(m, Vec3::NEG_Z),
            near_m: c.near,
            far_m: c.far,
            shutter_s: (c.shutter[1] > c.shutter[0]).then_some(c.shutter),
            fstop: c.fstop,
            focus_distance_m: c.focus_distance,
            focal_length_mm: c.focal_length_mm,
        }
    }

    /// The camera line, and a line each for the shutter and the lens when there are any.
    fn lines(&self) -> Vec<String> {
        let view = match (self.vertical_fov_deg, self.ortho_height_m) {
            (Some(fov), _) => format!("{} vertical field of view", deg(fov)),
            (_, Some(h)) => format!("view {} m high", num(h)),
            _ => String::new(),
        };
        let mut lines = vec![format!(
            "camera: {}, {view}, at {} m looking along {}, near {} m, far {} m",
            self.projection,
            vec3(self.position_m),
            vec3(self.look_direction),
            num(self.near_m),
            num(self.far_m)
        )];
        if let Some([open, close]) = self.shutter_s {
            lines.push(format!(
                "  shutter: {} s to {} s (frames {} to {} at {FRAMES_PER_SECOND} fps)",
                num(open),
                num(close),
                num(seconds_to_frame(open)),
                num(seconds_to_frame(close))
            ));
        }
        if self.fstop.is_some() || self.focus_distance_m.is_some() {
            let mut lens = Vec::new();
            if let Some(f) = self.fstop {
                lens.push(format!("f/{}", num(f)));
            }
            if let Some(d) = self.focus_distance_m {
                lens.push(format!("focused at {} m", num(d)));
            }
            if let Some(f) = self.focal_length_mm {
                lens.push(format!("focal length {} mm", num(f)));
            }
            lines.push(format!("  lens: {}", lens.join(", ")));
        }
        lines
    }
}

/// One light: its type, strength with units, colour, placement and shadows.
#[derive(Serialize)]
struct LightSummary {
    /// As the scene format names it: `"point"`, `"spot"`, `"distant"`, `"rect"`, `"disk"`,
    /// `"dome"`.
    #[serde(rename = "type")]
    kind: &'static str,
    /// Emitted power (point, spot, rect, disk).
    #[serde(skip_serializing_if = "Option::is_none")]
    power_w: Option<f32>,
    /// Irradiance on a surface facing the light (distant).
    #[serde(skip_serializing_if = "Option::is_none", rename = "irradiance_w_m2")]
    irradiance: Option<f32>,
    /// Multiplier of the colour, as Blender's background strength (dome).
    #[serde(skip_serializing_if = "Option::is_none")]
    strength: Option<f32>,
    /// Linear RGB tint (dome: radiance before strength).
    color: [f32; 3],
    /// Where it is (point, spot, rect, disk).
    #[serde(skip_serializing_if = "Option::is_none")]
    position_m: Option<[f32; 3]>,
    /// The unit direction the light travels or faces (spot, distant, rect, disk).
    #[serde(skip_serializing_if = "Option::is_none")]
    direction: Option<[f32; 3]>,
    /// Radius of the emitting sphere (point, spot; absent for a point) or of the disk.
    #[serde(skip_serializing_if = "Option::is_none")]
    radius_m: Option<f32>,
    /// Width and height (rect).
    #[serde(skip_serializing_if = "Option::is_none")]
    size_m: Option<[f32; 2]>,
    /// Spot: the cone's half-angle (zero light beyond).
    #[serde(skip_serializing_if = "Option::is_none")]
    outer_deg: Option<f32>,
    /// Spot: Blender's spot_blend, the fraction of the cone's cosine range its edge softens over.
    #[serde(skip_serializing_if = "Option::is_none")]
    blend: Option<f32>,
    /// Dome: the lat-long image.
    #[serde(skip_serializing_if = "Option::is_none")]
    texture: Option<String>,
    /// Whether the scene casts shadows from it.
    shadows: bool,
}

impl LightSummary {
    /// The summary of `l`.
    fn of(l: &Light) -> LightSummary {
        let mut s = LightSummary {
            kind: "",
            power_w: None,
            irradiance: None,
            strength: None,
            color: [1.0; 3],
            position_m: None,
            direction: None,
            radius_m: None,
            size_m: None,
            outer_deg: None,
            blend: None,
            texture: None,
            shadows: true,
        };
        let radius = |r: f32| (r > 0.0).then_some(r);
        match l {
            Light::Point {
                position,
                power_w,
                color,
                radius: r,
                shadows,
            } => {
                s.kind = "point";
                (s.power_w, s.color, s.shadows) = (Some(*power_w), color.to_array(), *shadows);
                (s.position_m, s.radius_m) = (Some(position.to_array()), radius(*r));
            }
            Light::Spot {
                position,
                direction,
                power_w,
                outer_deg,
                blend,
                color,
                radius: r,
                shadows,
            } => {
                s.kind = "spot";
                (s.power_w, s.color, s.shadows) = (Some(*power_w), color.to_array(), *shadows);
                (s.position_m, s.radius_m) = (Some(position.to_array()), radius(*r));
                s.direction = Some(direction.normalize_or_zero().to_array());
                (s.outer_deg, s.blend) = (Some(*outer_deg), Some(*blend));
            }
            Light::Distant {
                direction,
                irradiance,
                color,
                shadows,
            } => {
                s.kind = "distant";
                (s.irradiance, s.color, s.shadows) =
                    (Some(*irradiance), color.to_array(), *shadows);
                s.direction = Some(direction.normalize_or_zero().to_array());
            }
            Light::Rect {
                transform,
                width,
                height,
                power_w,
                color,
                shadows,
            } => {
                s.kind = "rect";
                (s.power_w, s.color, s.shadows) = (Some(*power_w), color.to_array(), *shadows);
                s.position_m = Some(transform.w_axis.truncate().to_array());
                s.direction = Some(direction(*transform, Vec3::NEG_Z));
                s.size_m = Some([*width, *height]);
            }
            Light::Disk {
                transform,
                radius: r,
                power_w,
                color,
                shadows,
            } => {
                s.kind = "disk";
                (s.power_w, s.color, s.shadows) = (Some(*power_w), color.to_array(), *shadows);
                s.position_m = Some(transform.w_axis.truncate().to_array());
                s.direction = Some(direction(*transform, Vec3::NEG_Z));
                s.radius_m = Some(*r);
            }
            Light::Dome {
                color,
                strength,
                texture,
                shadows,
                ..
            } => {
                s.kind = "dome";
                (s.strength, s.color, s.shadows) = (Some(*strength), color.to_array(), *shadows);
                s.texture = texture.as_ref().map(|t| t.display().to_string());
            }
        }
        s
    }

    /// The light's line.
    fn line(&self) -> String {
        let mut parts = vec![format!("{} light", self.kind)];
        if let Some(p) = self.power_w {
            parts.push(format!("{} W", num(p)));
        }
        if let Some(e) = self.irradiance {
            parts.push(format!("{} W/m²", num(e)));
        }
        if let Some(s) = self.strength {
            parts.push(format!("strength {}", num(s)));
        }
        parts.push(format!("colour {}", vec3(self.color)));
        if let Some(p) = self.position_m {
            parts.push(format!("at {} m", vec3(p)));
        }
        if let Some(d) = self.direction {
            let verb = if self.kind == "distant" {
                "travelling along"
            } else {
                "pointing along"
            };
            parts.push(format!("{verb} {}", vec3(d)));
        }
        if let (Some(outer), Some(blend)) = (self.outer_deg, self.blend) {
            parts.push(format!("cone {}, blend {}", deg(outer), num(blend)));
        }
        if let Some([w, h]) = self.size_m {
            parts.push(format!("{} × {} m", num(w), num(h)));
        }
        if let Some(r) = self.radius_m {
            parts.push(format!("radius {} m", num(r)));
        }
        if let Some(t) = &self.texture {
            parts.push(format!("texture {t}"));
        }
        parts.push(
            if self.shadows {
                "shadows"
            } else {
                "no shadows"
            }
            .into(),
        );
        format!("  {}", parts.join(", "))
    }
}

/// One material: its model and colours, and the textures it reads.
#[derive(Serialize)]
struct MaterialSummary {
    /// The name objects use.
    name: String,
    /// As the scene format names it: `"constant"`, `"matte"`, `"plastic"`,
    /// `"metallic_roughness"`.
    model: &'static str,
    /// The model's colour (constant, matte, plastic) or base colour (metallic-roughness),
    /// linear RGB.
    color: [f32; 3],
    /// Plastic: the highlight colour.
    #[serde(skip_serializing_if = "Option::is_none")]
    specular_color: Option<[f32; 3]>,
    /// Metallic-roughness: emitted radiance, when not black.
    #[serde(skip_serializing_if = "Option::is_none")]
    emissive: Option<[f32; 3]>,
    /// Plastic: diffuse weight.
    #[serde(skip_serializing_if = "Option::is_none")]
    kd: Option<f32>,
    /// Plastic: specular weight.
    #[serde(skip_serializing_if = "Option::is_none")]
    ks: Option<f32>,
    /// Plastic and metallic-roughness: roughness.
    #[serde(skip_serializing_if = "Option::is_none")]
    roughness: Option<f32>,
    /// Metallic-roughness: metallic.
    #[serde(skip_serializing_if = "Option::is_none")]
    metallic: Option<f32>,
    /// Linear opacity, when not opaque.
    #[serde(skip_serializing_if = "Option::is_none")]
    opacity: Option<[f32; 3]>,
    /// The texture maps, by slot.
    textures: Vec<TextureSummary>,
}

/// A texture a material reads.
#[derive(Serialize)]
struct TextureSummary {
    /// The material slot (`base_color`, `normal`, ..., `displacement`).
    slot: &'static str,
    /// The image: a path, or a name marked `(embedded)`.
    image: String,
    /// Which texture coordinate set it reads.
    uv_set: u32,
}

impl MaterialSummary {
    /// The summary of `m`.
    fn of(m: &Material) -> MaterialSummary {
        let mut s = MaterialSummary {
            name: m.name.clone(),
            model: "",
            color: [0.0; 3],
            specular_color: None,
            emissive: None,
            kd: None,
            ks: None,
            roughness: None,
            metallic: None,
            opacity: (m.opacity != Vec3::ONE).then_some(m.opacity.to_array()),
            textures: m
                .textures
                .iter()
                .chain(
                    m.displacement
                        .iter()
                        .filter_map(|d| d.texture.as_ref().map(|t| ("displacement", t))),
                )
                .map(|(slot, t)| TextureSummary {
                    slot,
                    image: t.image.to_string(),
                    uv_set: t.uv_set,
                })
                .collect(),
        };
        match m.model {
            MaterialModel::Constant { color } => (s.model, s.color) = ("constant", color.into()),
            MaterialModel::Matte { color } => (s.model, s.color) = ("matte", color.into()),
            MaterialModel::Plastic {
                color,
                specular_color,
                kd,
                ks,
                roughness,
            } => {
                (s.model, s.color) = ("plastic", color.into());
                s.specular_color = Some(specular_color.into());
                (s.kd, s.ks, s.roughness) = (Some(kd), Some(ks), Some(roughness));
            }
            MaterialModel::MetallicRoughness {
                base_color,
                metallic,
                roughness,
                emissive,
            } => {
                (s.model, s.color) = ("metallic_roughness", base_color.into());
                (s.metallic, s.roughness) = (Some(metallic), Some(roughness));
                s.emissive = (emissive != Vec3::ZERO).then_some(emissive.into());
            }
        }
        s
    }

    /// The material's line, and one per texture.
    fn lines(&self) -> Vec<String> {
        let colour = if self.model == "metallic_roughness" {
            "base colour"
        } else {
            "colour"
        };
        let mut parts = vec![
            self.model.replace('_', "-"),
            format!("{colour} {}", vec3(self.color)),
        ];
        let named = [
            ("specular colour", self.specular_color),
            ("emissive", self.emissive),
            ("opacity", self.opacity),
        ];
        for (name, c) in named {
            if let Some(c) = c {
                parts.push(format!("{name} {}", vec3(c)));
            }
        }
        let scalars = [
            ("kd", self.kd),
            ("ks", self.ks),
            ("metallic", self.metallic),
            ("roughness", self.roughness),
        ];
        for (name, v) in scalars {
            if let Some(v) = v {
                parts.push(format!("{name} {}", num(v)));
            }
        }
        let mut lines = vec![format!("  {}: {}", self.name, parts.join(", "))];
        for t in &self.textures {
            lines.push(format!(
                "    {} texture: {} (uv set {})",
                t.slot, t.image, t.uv_set
            ));
        }
        lines
    }
}

/// One object: its primitive, its size, and what the renderer made of it.
#[derive(Serialize)]
struct ObjectSummary {
    /// The object's name.
    name: String,
    /// The primitive type, as [`Primitive::type_name`] says it (`"polygon mesh"`, ...).
    primitive: &'static str,
    /// Points: vertices of a mesh or cage, control points of patches.
    points: usize,
    /// Faces of a polygon or subdivision mesh.
    #[serde(skip_serializing_if = "Option::is_none")]
    faces: Option<usize>,
    /// Patches of a patch primitive.
    #[serde(skip_serializing_if = "Option::is_none")]
    patches: Option<usize>,
    /// World-space bound of the points (for patches, of the control points) at the first
    /// transform sample, as its lowest and highest corners.
    #[serde(skip_serializing_if = "Option::is_none")]
    bound_m: Option<[[f32; 3]; 2]>,
    /// The material's name (`"default"` for the default surface).
    material: String,
    /// How many object-to-world samples it has (more than one: it moves).
    transform_samples: usize,
    /// How many deformation samples it has (its points over time; none: rigid).
    point_samples: usize,
    /// How many primitives the renderer made of it.
    renderer_primitives: usize,
}

/// The summaries of the description's objects, with the renderer's primitive counts.
fn objects(desc: &SceneDescription, built: &Scene) -> Vec<ObjectSummary> {
    let mut counts = vec![0usize; desc.objects.len()];
    for p in &built.primitives {
        counts[p.attributes().object as usize] += 1;
    }
    desc.objects
        .iter()
        .zip(counts)
        .map(|(obj, count)| ObjectSummary::of(obj, desc, count))
        .collect()
}

impl ObjectSummary {
    /// The summary of `obj`, which the renderer made `count` primitives of.
    fn of(obj: &Object, desc: &SceneDescription, count: usize) -> ObjectSummary {
        let (points, faces, patches) = match &obj.primitive {
            Primitive::PolygonMesh {
                points,
                face_vertex_counts,
                ..
            } => (points, Some(face_vertex_counts.len()), None),
            Primitive::SubdivisionMesh(m) => (&m.points, Some(m.face_vertex_counts.len()), None),
            Primitive::BicubicPatches { points, .. } => (points, None, Some(points.len() / 16)),
            Primitive::BilinearPatches { points } => (points, None, Some(points.len() / 4)),
            Primitive::BicubicPatchMesh {
                u_basis,
                v_basis,
                nu,
                nv,
                u_wrap,
                v_wrap,
                points,
            } => {
                let along = |n, basis, wrap| patch_mesh_patches(n, basis, wrap).unwrap_or(0);
                let n = along(*nu, *u_basis, *u_wrap) * along(*nv, *v_basis, *v_wrap);
                (points, None, Some(n))
            }
        };
        let to_world = obj
            .object_to_world
            .first()
            .map_or(Mat4::IDENTITY, |s| s.value);
        let bound = points
            .iter()
            .map(|&p| to_world.transform_point3(p))
            .fold(None, |b: Option<(Vec3, Vec3)>, p| {
                Some(b.map_or((p, p), |(lo, hi)| (lo.min(p), hi.max(p))))
            });
        ObjectSummary {
            name: obj.name.clone(),
            primitive: obj.primitive.type_name(),
            points: points.len(),
            faces,
            patches,
            bound_m: bound.map(|(lo, hi)| [lo.to_array(), hi.to_array()]),
            material: obj
                .material
                .and_then(|m| desc.materials.get(m))
                .map_or_else(|| "default".into(), |m| m.name.clone()),
            transform_samples: obj.object_to_world.len(),
            point_samples: obj.deformation.len(),
            renderer_primitives: count,
        }
    }

    /// The object's line.
    fn line(&self) -> String {
        let mut parts = vec![self.primitive.to_string()];
        if let Some(f) = self.faces {
            parts.push(format!("{f} faces"));
        }
        if let Some(p) = self.patches {
            parts.push(format!("{p} patches"));
        }
        parts.push(format!("{} points", self.points));
        if let Some([lo, hi]) = self.bound_m {
            parts.push(format!("bound {} to {} m", vec3(lo), vec3(hi)));
        }
        parts.push(format!("material {}", self.material));
        if self.transform_samples > 1 {
            parts.push(format!(
                "moving ({} transform samples)",
                self.transform_samples
            ));
        }
        if self.point_samples > 0 {
            parts.push(format!("deforming ({} point samples)", self.point_samples));
        }
        format!(
            "  {}: {} → {} primitives",
            self.name,
            parts.join(", "),
            self.renderer_primitives
        )
    }
}

/// The render options a user sets most: image size, sampling, dicing and the pixel filter.
#[derive(Serialize)]
struct OptionsSummary {
    /// Image width and height in pixels.
    resolution: [u32; 2],
    /// Stratified samples per pixel in x and y.
    pixel_samples: [u32; 2],
    /// Target micropolygon area in pixels.
    shading_rate: f32,
    /// The pixel filter.
    pixel_filter: FilterSummary,
    /// Bucket edge in pixels.
    bucket_size: u32,
    /// Most micropolygons per grid.
    max_grid_size: u32,
    /// The images the scene asks for (the command line may choose others).
    outputs: Vec<String>,
}

/// The pixel filter, named as the scene format names it.
#[derive(Serialize)]
struct FilterSummary {
    /// `"box"`, `"triangle"`, `"gaussian"`, `"catmull-rom"`, `"mitchell"`, `"blackman-harris"`.
    #[serde(rename = "type")]
    kind: &'static str,
    /// Total width in x and y, in pixels.
    width: [f32; 2],
}

/// The scene format's name of a filter shape (also what `reyes render --filter` takes).
pub fn filter_name(kind: FilterKind) -> &'static str {
    match kind {
        FilterKind::Box => "box",
        FilterKind::Triangle => "triangle",
        FilterKind::Gaussian => "gaussian",
        FilterKind::CatmullRom => "catmull-rom",
        FilterKind::Mitchell => "mitchell",
        FilterKind::BlackmanHarris => "blackman-harris",
    }
}

impl OptionsSummary {
    /// The summary of `o`.
    fn of(o: &Options) -> OptionsSummary {
        OptionsSummary {
            resolution: o.resolution,
            pixel_samples: o.pixel_samples,
            shading_rate: o.shading_rate,
            pixel_filter: FilterSummary {
                kind: filter_name(o.pixel_filter.kind),
                width: o.pixel_filter.width,
            },
            bucket_size: o.bucket_size,
            max_grid_size: o.max_grid_size,
            outputs: o
                .outputs
                .iter()
                .map(|out| out.path.display().to_string())
                .collect(),
        }
    }

    /// The options' line, and the outputs' when the scene names any.
    fn lines(&self) -> Vec<String> {
        let [fw, fh] = self.pixel_filter.width;
        let width = if fw == fh {
            num(fw)
        } else {
            format!("{}×{}", num(fw), num(fh))
        };
        let mut lines = vec![format!(
            "options: {}×{} pixels, {}×{} pixel samples, shading rate {}, {} filter {width} pixels wide, bucket size {}, max grid size {}",
            self.resolution[0],
            self.resolution[1],
            self.pixel_samples[0],
            self.pixel_samples[1],
            num(self.shading_rate),
            self.pixel_filter.kind,
            self.bucket_size,
            self.max_grid_size
        )];
        if !self.outputs.is_empty() {
            lines.push(format!("  outputs: {}", self.outputs.join(", ")));
        }
        lines
    }
}

/// How many of the renderer's primitives are bicubic and bilinear patches.
#[derive(Serialize)]
struct PrimitiveCounts {
    /// Bicubic patches (patch primitives and subdivision surfaces' patches).
    bicubic_patches: usize,
    /// Bilinear patches (polygons and bilinear patch primitives).
    bilinear_patches: usize,
}

impl PrimitiveCounts {
    /// The counts of the built scene.
    fn of(built: &Scene) -> PrimitiveCounts {
        let (mut bicubic_patches, mut bilinear_patches) = (0, 0);
        for p in &built.primitives {
            match p {
                reyes::primitives::Primitive::Bicubic(_) => bicubic_patches += 1,
                reyes::primitives::Primitive::Bilinear(_) => bilinear_patches += 1,
            }
        }
        PrimitiveCounts {
            bicubic_patches,
            bilinear_patches,
        }
    }
}

/// What a glTF file holds beyond the scene read from it: node, mesh, skin, image and texture
/// counts, extensions, every camera (for `--camera`) and every animation's range (for
/// `--frame`).
#[derive(Serialize)]
struct GltfSummary {
    /// Nodes in the file (all scenes).
    nodes: usize,
    /// Meshes.
    meshes: usize,
    /// Skins.
    skins: usize,
    /// Images.
    images: usize,
    /// Textures.
    textures: usize,
    /// The extensions the file declares it uses.
    extensions_used: Vec<String>,
    /// Every camera, as `[index] name (projection)`.
    cameras: Vec<String>,
    /// Every animation's name and time range.
    animations: Vec<AnimationSummary>,
}

/// One glTF animation's range.
#[derive(Serialize)]
struct AnimationSummary {
    /// The animation's name.
    name: String,
    /// Its first key, in seconds.
    start_s: f32,
    /// Its last key, in seconds.
    end_s: f32,
}

impl GltfSummary {
    /// Reads the file's inventory and animation ranges.
    fn of(file: &Path, references: References) -> Result<GltfSummary, String> {
        let inv = reyes_importers::gltf::inventory(file, references).map_err(|e| e.to_string())?;
        let ranges = reyes_importers::gltf::GltfFile::open_with(file, references)
            .and_then(|f| f.animation_ranges())
            .map_err(|e| e.to_string())?;
        Ok(GltfSummary {
            nodes: inv.nodes,
            meshes: inv.meshes,
            skins: inv.skins,
            images: inv.images,
            textures: inv.textures,
            extensions_used: inv.extensions_used,
            cameras: inv.cameras,
            animations: ranges
                .into_iter()
                .map(|(name, start_s, end_s)| AnimationSummary {
                    name,
                    start_s,
                    end_s,
                })
                .collect(),
        })
    }

    /// The file's lines, as `reyes info` has always printed them.
    fn lines(&self) -> Vec<String> {
        let mut lines = vec![format!(
            "file: {} nodes, {} meshes, {} skins, {} images, {} textures",
            self.nodes, self.meshes, self.skins, self.images, self.textures
        )];
        if !self.extensions_used.is_empty() {
            lines.push(format!(
                "extensions used: {}",
                self.extensions_used.join(", ")
            ));
        }
        lines.push(format!("cameras in the file: {}", self.cameras.len()));
        lines.extend(self.cameras.iter().map(|c| format!("  {c}")));
        lines.push(format!("animations: {}", self.animations.len()));
        for a in &self.animations {
            lines.push(format!(
                "  {}: {:.3} s to {:.3} s (frames {:.1} to {:.1} at {FRAMES_PER_SECOND} fps)",
                a.name,
                a.start_s,
                a.end_s,
                seconds_to_frame(a.start_s),
                seconds_to_frame(a.end_s)
            ));
        }
        lines
    }
}

impl Summary {
    /// The readable text: the file, then USD's stage facts, camera, lights, materials, objects,
    /// options, glTF's contents and the primitive counts, a section each.
    fn lines(&self) -> Vec<String> {
        let mut lines = vec![self.file.clone()];
        lines.extend(self.usd.iter().cloned());
        lines.extend(self.camera.lines());
        lines.push(format!("lights: {}", self.lights.len()));
        lines.extend(self.lights.iter().map(LightSummary::line));
        lines.push(format!("materials: {}", self.materials.len()));
        lines.extend(self.materials.iter().flat_map(MaterialSummary::lines));
        lines.push(format!("objects: {}", self.objects.len()));
        lines.extend(self.objects.iter().map(ObjectSummary::line));
        lines.extend(self.options.lines());
        if let Some(g) = &self.gltf {
            lines.extend(g.lines());
        }
        lines.push(format!(
            "primitives: {} bicubic patches, {} bilinear patches",
            self.primitives.bicubic_patches, self.primitives.bilinear_patches
        ));
        lines
    }
}

/// The unit direction `m` turns `v` to (zero if it collapses it), for look and light
/// directions.
fn direction(m: Mat4, v: Vec3) -> [f32; 3] {
    m.transform_vector3(v).normalize_or_zero().to_array()
}

/// A number as people write it: at most three decimals, no trailing zeros (`37.8`, `0.1`, `2`).
fn num(x: f32) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// An angle in degrees: `37.8°`.
fn deg(x: f32) -> String {
    format!("{}°", num(x))
}

/// A point, direction or colour: `(0, 1.5, -6.2)`.
fn vec3(v: [f32; 3]) -> String {
    format!("({}, {}, {})", num(v[0]), num(v[1]), num(v[2]))
}
