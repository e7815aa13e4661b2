//! `reyes info`: describes a scene or asset file as the renderer will see it.

use std::path::Path;

use reyes::scene::Scene;
use reyes_importers::usd;
use reyes_scene::time::{seconds_to_frame, FRAMES_PER_SECOND};
use reyes_scene::{Primitive, SceneDescription};

use super::args::AssetArgs;
use super::render::load;

/// `reyes info`: prints what a scene file holds (options, camera, lights, materials, objects and
/// the primitives they make; for glTF also the file's contents, cameras and animations) without
/// rendering it.
pub fn run_info(file: &Path, asset: &AssetArgs) -> Result<(), String> {
    let options = asset.load_options()?;
    let (desc, stage) = if usd::is_usd(file) {
        let usd_options = usd::UsdOptions {
            frame: options.frame,
            camera: options.camera.as_ref().map(usd::camera_arg),
            shutter: None,
        };
        let (desc, report) = usd::read(file, &usd_options).map_err(|e| e.to_string())?;
        for w in &report.warnings {
            eprintln!("warning: {}: {w}", file.display());
        }
        (desc, Some(report))
    } else {
        (load(file, &options)?, None)
    };
    println!("{}", file.display());
    for line in stage.iter().flat_map(usd::describe) {
        println!("{line}");
    }
    print_description(&desc);
    let built = Scene::build(&desc).map_err(|e| format!("{}: {e}", file.display()))?;
    for w in &built.warnings {
        eprintln!("warning: {}: {w}", file.display());
    }
    print_objects(&desc, &built);
    let is_gltf = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"));
    if is_gltf {
        print_gltf_contents(file)?;
    }
    print_primitive_kinds(&built);
    Ok(())
}

/// The description's options, camera, lights and materials, and the object count that heads
/// [`print_objects`]' list.
fn print_description(desc: &SceneDescription) {
    let o = &desc.options;
    println!(
        "options: {}×{}, pixel samples {}×{}, shading rate {}, bucket size {}, max grid size {}, filter {:?} {}×{}",
        o.resolution[0],
        o.resolution[1],
        o.pixel_samples[0],
        o.pixel_samples[1],
        o.shading_rate,
        o.bucket_size,
        o.max_grid_size,
        o.pixel_filter.kind,
        o.pixel_filter.width[0],
        o.pixel_filter.width[1]
    );
    let c = &desc.camera;
    println!(
        "camera: {:?}, near {} far {}, shutter {:?}{}",
        c.projection,
        c.near,
        c.far,
        c.shutter,
        c.fstop.map(|f| format!(", f/{f}")).unwrap_or_default()
    );
    println!("lights: {}", desc.lights.len());
    for l in &desc.lights {
        println!("  {l:?}");
    }
    println!("materials: {}", desc.materials.len());
    for m in &desc.materials {
        println!("  {}: {:?}", m.name, m.model);
        for (slot, t) in m.textures.iter() {
            println!("    {slot} texture: {} (uv set {})", t.image, t.uv_set);
        }
    }
    println!("objects: {}", desc.objects.len());
}

/// One line per object: its primitive type and size, how many primitives the renderer made of
/// it, its material and its transform samples.
fn print_objects(desc: &SceneDescription, built: &Scene) {
    let mut counts = vec![0usize; desc.objects.len()];
    for p in &built.primitives {
        counts[p.attributes().object as usize] += 1;
    }
    for (obj, count) in desc.objects.iter().zip(counts) {
        let material = obj
            .material
            .map(|m| desc.materials[m].name.clone())
            .unwrap_or_else(|| "default".into());
        let size = match &obj.primitive {
            Primitive::PolygonMesh {
                points,
                face_vertex_counts,
                ..
            } => format!(
                " ({} faces, {} points)",
                face_vertex_counts.len(),
                points.len()
            ),
            Primitive::SubdivisionMesh(m) => format!(
                " ({} faces, {} points)",
                m.face_vertex_counts.len(),
                m.points.len()
            ),
            _ => String::new(),
        };
        println!(
            "  {}: {}{size} → {} primitives, material {}, {} transform sample(s)",
            obj.name,
            obj.primitive.type_name(),
            count,
            material,
            obj.object_to_world.len()
        );
    }
}

/// What a glTF file holds beyond the scene read from it: node, mesh, skin, image and texture
/// counts, extensions, every camera (for `--camera`) and every animation's range (for
/// `--frame`).
fn print_gltf_contents(file: &Path) -> Result<(), String> {
    let inv = reyes_importers::gltf::inventory(file).map_err(|e| e.to_string())?;
    println!(
        "file: {} nodes, {} meshes, {} skins, {} images, {} textures",
        inv.nodes, inv.meshes, inv.skins, inv.images, inv.textures
    );
    if !inv.extensions_used.is_empty() {
        println!("extensions used: {}", inv.extensions_used.join(", "));
    }
    println!("cameras in the file: {}", inv.cameras.len());
    for c in &inv.cameras {
        println!("  {c}");
    }
    let ranges = reyes_importers::gltf::animation_ranges(file).map_err(|e| e.to_string())?;
    println!("animations: {}", ranges.len());
    for (name, start, end) in ranges {
        println!(
            "  {name}: {start:.3} s to {end:.3} s (frames {:.1} to {:.1} at {FRAMES_PER_SECOND} fps)",
            seconds_to_frame(start),
            seconds_to_frame(end)
        );
    }
    Ok(())
}

/// The closing line: how many of the renderer's primitives are bicubic and bilinear patches.
fn print_primitive_kinds(built: &Scene) {
    let (mut bicubic, mut bilinear) = (0, 0);
    for p in &built.primitives {
        match p {
            reyes::primitives::Primitive::Bicubic(_) => bicubic += 1,
            reyes::primitives::Primitive::Bilinear(_) => bilinear += 1,
        }
    }
    println!("primitives: {bicubic} bicubic patches, {bilinear} bilinear patches");
}
