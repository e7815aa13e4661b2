//! The glTF reader against the shared Khronos and Blender sample files, and against broken
//! copies of them.

mod common;

use std::f32::consts::{FRAC_1_SQRT_2, PI};
use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use reyes_importers::gltf::{self, AnimationChoice, CameraChoice, GltfOptions};
use reyes_importers::scene::{
    AlphaMode, ImageSource, Light, MaterialModel, Primitive, Projection, SceneDescription, Wrap,
};
use reyes_importers::{defaults, ImportError, LoadOptions};

fn assets() -> PathBuf {
    common::shared_path("assets/gltf")
}

fn asset(rel: &str) -> PathBuf {
    assets().join(rel)
}

fn load(rel: &str) -> SceneDescription {
    let path = asset(rel);
    gltf::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn json(rel: &str) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(asset(rel)).unwrap()).unwrap()
}

/// A polygon mesh's points, face vertex counts, face vertex indices, normals and st.
type MeshView<'a> = (
    &'a [Vec3],
    &'a [u32],
    &'a [u32],
    &'a [Vec3],
    Option<&'a [[f32; 2]]>,
);

fn mesh(p: &Primitive) -> MeshView<'_> {
    match p {
        Primitive::PolygonMesh {
            points,
            face_vertex_counts,
            face_vertex_indices,
            normals,
            st,
            ..
        } => (
            points,
            face_vertex_counts,
            face_vertex_indices,
            normals.as_deref().expect("normals"),
            st.as_deref(),
        ),
        other => panic!("not a mesh: {other:?}"),
    }
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-5 * (1.0 + a.abs().max(b.abs()))
}

fn close3(a: Vec3, b: Vec3) -> bool {
    (a - b).length() <= 1e-5 * (1.0 + a.length().max(b.length()))
}

/// The node matrices of a glTF file or of the JSON chunk of a GLB file.
fn node_matrix(rel: &str, node: usize) -> Vec<f32> {
    let bytes = std::fs::read(asset(rel)).unwrap();
    let doc: serde_json::Value = if bytes.starts_with(b"glTF") {
        let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        serde_json::from_slice(&bytes[20..20 + len]).unwrap()
    } else {
        serde_json::from_slice(&bytes).unwrap()
    };
    doc["nodes"][node]["matrix"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap() as f32)
        .collect()
}

#[test]
fn box_gltf_and_glb_agree_and_apply_the_node_matrix() {
    if common::shared("assets").is_none() {
        return;
    }
    let a = load("khronos/Box/glTF/Box.gltf");
    let b = load("khronos/Box/glTF-Binary/Box.glb");
    // The shared copies (from google/draco's test data) differ in node 0's matrix: the .gltf
    // translates by (0, 0, 2), the .glb turns Z-up into Y-up. Everything else is the same.
    assert_eq!(a.objects.len(), b.objects.len());
    for (oa, ob) in a.objects.iter().zip(&b.objects) {
        assert_eq!(oa.name, ob.name);
        assert_eq!(oa.material, ob.material);
        assert_eq!(oa.primitive, ob.primitive);
    }
    assert_eq!(a.materials, b.materials);
    assert_eq!(a.lights, b.lights);
    assert_eq!(a.options, b.options);
    for (scene, rel) in [
        (&a, "khronos/Box/glTF/Box.gltf"),
        (&b, "khronos/Box/glTF-Binary/Box.glb"),
    ] {
        // Node 0's matrix (column-major in the file) places node 1's mesh.
        let m = node_matrix(rel, 0);
        let object = &scene.objects[0];
        let (points, _, _, _, _) = mesh(&object.primitive);
        assert_eq!(object.object_to_world.len(), 1);
        assert_eq!(object.object_to_world[0].time, 0.0);
        let world = object.object_to_world[0].value;
        assert!(world.abs_diff_eq(Mat4::from_cols_slice(&m), 1e-6), "{rel}");
        let p = points[0];
        let by_hand = Vec3::new(
            m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12],
            m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13],
            m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14],
        );
        assert!(close3(world.transform_point3(p), by_hand), "{rel}");
    }
    // The .gltf's translation: the first vertex (-0.5, -0.5, 0.5) lands at z = 2.5.
    let world = a.objects[0].object_to_world[0].value;
    assert!(close3(
        world.transform_point3(Vec3::new(-0.5, -0.5, 0.5)),
        Vec3::new(-0.5, -0.5, 2.5)
    ));
    // The .glb's turn: (x, y, z) → (x, z, −y).
    let world = b.objects[0].object_to_world[0].value;
    assert!(close3(
        world.transform_point3(Vec3::new(-0.5, -0.5, 0.5)),
        Vec3::new(-0.5, 0.5, 0.5)
    ));

    let object = &a.objects[0];
    assert_eq!(object.name, "node1/Mesh/0");
    let (points, counts, indices, normals, st) = mesh(&object.primitive);
    // From the file: 36 indices (12 triangles) over 24 vertices, with normals.
    assert_eq!(points.len(), 24);
    assert_eq!(normals.len(), 24);
    assert_eq!(counts.len(), 12);
    assert!(counts.iter().all(|&c| c == 3));
    assert_eq!(indices.len(), 36);
    assert!(st.is_none());
    for p in points {
        assert!(p.abs().max_element() <= 0.5 + 1e-6);
    }
    // The material: "Red", base colour (0.8, 0, 0), metallic 0, default roughness 1.
    assert_eq!(a.materials.len(), 1);
    assert_eq!(object.material, Some(0));
    assert_eq!(a.materials[0].name, "Red");
    match a.materials[0].model {
        MaterialModel::MetallicRoughness {
            base_color,
            metallic,
            roughness,
            emissive,
        } => {
            assert!(close3(base_color, Vec3::new(0.8, 0.0, 0.0)));
            assert_eq!(metallic, 0.0);
            assert_eq!(roughness, 1.0);
            assert_eq!(emissive, Vec3::ZERO);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(a.materials[0].opacity, Vec3::ONE);
    assert_eq!(a.options, reyes_importers::scene::Options::default());
}

#[test]
fn box_without_camera_or_lights_gets_the_auto_camera_and_default_lights() {
    if common::shared("assets").is_none() {
        return;
    }
    let scene = load("khronos/Box/glTF/Box.gltf");
    let (min, max) = defaults::world_bound(&scene.objects).unwrap();
    assert_eq!(scene.camera, defaults::auto_camera(min, max, 640.0 / 480.0));
    assert_eq!(scene.lights, defaults::default_lights());
}

#[test]
fn box_textured_loads_its_texture_and_sampler_from_every_variant() {
    if common::shared("assets").is_none() {
        return;
    }
    let (scene, warnings) =
        gltf::read_with_warnings(&asset("khronos/BoxTextured/glTF-Embedded/BoxTextured.gltf"))
            .unwrap();
    let (points, counts, _, _, st) = mesh(&scene.objects[0].primitive);
    assert_eq!(points.len(), 24);
    assert_eq!(counts.len(), 12);
    let st = st.expect("TEXCOORD_0");
    assert_eq!(st.len(), 24);
    assert!(st.iter().all(|t| t[0].is_finite() && t[1].is_finite()));
    assert!(warnings.is_empty(), "{warnings:?}");
    let png = std::fs::read(asset("khronos/BoxTextured/glTF/CesiumLogoFlat.png")).unwrap();
    let texture = |scene: &SceneDescription| {
        scene.materials[0]
            .textures
            .base_color
            .clone()
            .expect("base colour texture")
    };
    let t = texture(&scene);
    // This file's sampler repeats (wrapS = wrapT = 10497).
    assert_eq!(t.wrap, [Wrap::Repeat; 2]);
    assert_eq!(t.uv_set, 0);
    // The data: URI decodes to the very bytes of the separate file (padded to 4 bytes, as
    // buffers are), as does the .glb's view.
    let same_bytes = |image: &ImageSource| match image {
        ImageSource::Embedded { bytes, .. } => {
            bytes.starts_with(&png) && bytes.len() - png.len() < 4
        }
        ImageSource::File(_) => false,
    };
    assert!(same_bytes(&t.image));
    let glb = load("khronos/BoxTextured/glTF-Binary/BoxTextured.glb");
    assert!(same_bytes(&texture(&glb).image));
    let external = load("khronos/BoxTextured/glTF/BoxTextured.gltf");
    assert_eq!(
        texture(&external).image,
        ImageSource::File(asset("khronos/BoxTextured/glTF/CesiumLogoFlat.png"))
    );
    // That one's sampler: wrapS 33648 (mirrored repeat), wrapT 33071 (clamp to edge).
    assert_eq!(texture(&external).wrap, [Wrap::Mirror, Wrap::Clamp]);
    // Apart from where the image lives, the three files are the same scene.
    let mut same = [scene, glb, external];
    for s in &mut same {
        s.materials[0].textures.base_color = None;
    }
    assert_eq!(same[0], same[1]);
    assert_eq!(same[0], same[2]);
}

#[test]
fn duck_has_the_files_camera() {
    if common::shared("assets").is_none() {
        return;
    }
    let scene = load("khronos/Duck/glTF/Duck.gltf");
    let camera = &json("khronos/Duck/glTF/Duck.gltf")["cameras"][0]["perspective"];
    let yfov = camera["yfov"].as_f64().unwrap() as f32;
    match scene.camera.projection {
        Projection::Perspective { yfov_deg } => assert!(close(yfov_deg, yfov.to_degrees())),
        other => panic!("{other:?}"),
    }
    assert_eq!(scene.camera.near, 1.0);
    assert_eq!(scene.camera.far, 10000.0);
    // Node 1 (the camera) under node 0, which scales by 0.01: the eye moves, the scale is
    // dropped from the camera's frame.
    let m = scene.camera.camera_to_world[0].value;
    let eye = m.transform_point3(Vec3::ZERO);
    assert!(
        close3(eye, 0.01 * Vec3::new(400.113, 463.264, -431.078)),
        "{eye}"
    );
    assert!(close(m.determinant(), 1.0));
    // It looks at the duck, near the origin.
    let ahead = m.transform_vector3(Vec3::NEG_Z);
    assert!(ahead.dot(-eye.normalize()) > 0.9);
    let duck = &scene.objects[0];
    let (points, _, _, _, st) = mesh(&duck.primitive);
    assert_eq!(points.len(), 2399);
    assert_eq!(st.unwrap().len(), 2399);
}

#[test]
fn non_indexed_triangles_get_flat_normals_and_strips_keep_their_facing() {
    let dir = tempfile::tempdir().unwrap();
    // A bent strip of 4 vertices: two triangles that are not coplanar.
    let points = [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 1.0],
    ];
    // Non-indexed TRIANGLES: 2 triangles of 3 own vertices each.
    let tris = [
        points[0], points[1], points[2], points[2], points[1], points[3],
    ];
    let path = write_gltf(dir.path(), "tris", &tris, None, 4);
    let scene = gltf::read(&path).unwrap();
    let (pts, counts, indices, normals, _) = mesh(&scene.objects[0].primitive);
    assert_eq!(pts.len(), 6);
    assert_eq!(counts, &[3, 3]);
    assert_eq!(indices, &[0, 1, 2, 3, 4, 5]);
    for t in 0..2 {
        let [a, b, c] = [pts[3 * t], pts[3 * t + 1], pts[3 * t + 2]];
        let face = (b - a).cross(c - a).normalize();
        for v in 0..3 {
            assert!(close3(normals[3 * t + v], face), "{t} {v}");
        }
    }
    assert!(!close3(normals[0], normals[3]));

    // The same two triangles as a strip: the second is wound (1, 3, 2) so both face +Z-ish.
    let path = write_gltf(dir.path(), "strip", &points, None, 5);
    let scene = gltf::read(&path).unwrap();
    let (pts, counts, indices, normals, _) = mesh(&scene.objects[0].primitive);
    assert_eq!(pts.len(), 4);
    assert_eq!(counts, &[3, 3]);
    assert_eq!(indices, &[0, 1, 2, 1, 3, 2]);
    for t in indices.chunks(3) {
        let n = (pts[t[1] as usize] - pts[t[0] as usize])
            .cross(pts[t[2] as usize] - pts[t[0] as usize]);
        assert!(n.z > 0.0);
    }
    // Shared vertices 1 and 2 get smooth (averaged) normals.
    assert!(normals[1].z > 0.0 && normals[1].x < 0.0);

    // A fan around vertex 0: (1, 2, 0), (2, 3, 0).
    let path = write_gltf(dir.path(), "fan", &points, Some(&[0, 1, 3, 2]), 6);
    let scene = gltf::read(&path).unwrap();
    let (_, counts, indices, _, _) = mesh(&scene.objects[0].primitive);
    assert_eq!(counts, &[3, 3]);
    assert_eq!(indices, &[1, 3, 0, 3, 2, 0]);
}

#[test]
fn triangle_without_normals_gets_computed_ones() {
    if common::shared("assets").is_none() {
        return;
    }
    let scene = load("khronos/Triangle/glTF/Triangle.gltf");
    let (points, counts, _, normals, _) = mesh(&scene.objects[0].primitive);
    assert_eq!(points.len(), 3);
    assert_eq!(counts, &[3]);
    for n in normals {
        assert!(close3(*n, Vec3::Z), "{n}");
    }
    assert_eq!(scene.objects[0].material, None);
    assert!(scene.materials.is_empty());
}

#[test]
fn cameras_sample_perspective_and_orthographic() {
    if common::shared("assets").is_none() {
        return;
    }
    let path = asset("khronos/Cameras/glTF/Cameras.gltf");
    let scene = gltf::read(&path).unwrap();
    match scene.camera.projection {
        Projection::Perspective { yfov_deg } => assert!(close(yfov_deg, 0.7f32.to_degrees())),
        other => panic!("{other:?}"),
    }
    assert_eq!((scene.camera.near, scene.camera.far), (0.01, 100.0));
    let eye = scene.camera.camera_to_world[0]
        .value
        .transform_point3(Vec3::ZERO);
    assert!(close3(eye, Vec3::new(0.5, 0.5, 3.0)));

    let options = GltfOptions {
        camera: Some(CameraChoice::Index(1)),
        ..Default::default()
    };
    let (ortho, _) = gltf::read_with_options(&path, &options).unwrap();
    assert_eq!(
        ortho.camera.projection,
        Projection::Orthographic { ymag: 1.0 }
    );
    assert_eq!((ortho.camera.near, ortho.camera.far), (0.01, 100.0));
    let options = GltfOptions {
        camera: Some(CameraChoice::Index(7)),
        ..Default::default()
    };
    let err = gltf::read_with_options(&path, &options).unwrap_err();
    assert!(err.to_string().contains("cameras[7]"), "{err}");
    // Scene 0 is the only scene.
    assert_eq!(gltf::read_scene(&path, Some(0)).unwrap(), scene);
    let err = gltf::read_scene(&path, Some(1)).unwrap_err();
    assert!(err.to_string().contains("Cameras.gltf"), "{err}");
}

#[test]
fn cameras_are_chosen_by_camera_or_node_name() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut doc = json("khronos/Cameras/glTF/Cameras.gltf");
    doc["cameras"][1]["name"] = "Side.001".into();
    doc["nodes"][2]["name"] = "Side".into();
    std::fs::copy(
        asset("khronos/Cameras/glTF/simpleSquare.bin"),
        dir.path().join("simpleSquare.bin"),
    )
    .unwrap();
    let path = dir.path().join("named.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let ortho = Projection::Orthographic { ymag: 1.0 };
    for name in ["Side", "Side.001"] {
        let options = GltfOptions {
            camera: Some(CameraChoice::parse(name)),
            ..Default::default()
        };
        let (scene, _) = gltf::read_with_options(&path, &options).unwrap();
        assert_eq!(scene.camera.projection, ortho, "{name}");
    }
    assert_eq!(CameraChoice::parse("1"), CameraChoice::Index(1));
    let options = GltfOptions {
        camera: Some(CameraChoice::parse("Front")),
        ..Default::default()
    };
    let err = gltf::read_with_options(&path, &options).unwrap_err();
    assert!(err.to_string().contains("camera `Front`"), "{err}");
}

#[test]
fn khr_lights_punctual_are_converted_as_blender_does() {
    if common::shared("assets").is_none() {
        return;
    }
    let (scene, warnings) =
        gltf::read_with_warnings(&asset("other/draco-sphere_lights/sphere_lights.gltf")).unwrap();
    assert_eq!(scene.lights.len(), 4, "{:?}", scene.lights);
    // Node 1 carries the spot (light 0) and is rotated; node 2 (directional, light 2) and node
    // 3 (spot, light 3) are its children, node 4 (point, light 1) is node 3's child. All sit at
    // the origin.
    let q =
        glam::Quat::from_xyzw(-0.139_590_8, -0.659_006_4, -0.126_327_9, 0.728_193_8).normalize();
    let down = q * Vec3::NEG_Z;
    let watts = |cd: f32| cd * 4.0 * PI / 683.0;
    match scene.lights[0].clone() {
        Light::Spot {
            position,
            direction,
            power_w,
            outer_deg,
            blend,
            color,
            radius,
            shadows,
        } => {
            // Punctual: no radius, and shadows as Blender's importer leaves them (on).
            assert_eq!(radius, 0.0);
            assert!(shadows);
            assert!(close3(position, Vec3::ZERO));
            assert!(close3(direction, down), "{direction} {down}");
            assert!(close(power_w, watts(3.0)));
            assert!(close(power_w, 0.055_195));
            assert!(close(outer_deg, 0.8f32.to_degrees()));
            // Blender's importer: spot_blend = 1 − inner / outer.
            assert!(close(blend, 1.0 - 0.2 / 0.8));
            assert!(close3(color, Vec3::new(0.72, 0.71, 1.0)));
        }
        other => panic!("{other:?}"),
    }
    match scene.lights[1].clone() {
        Light::Distant {
            direction,
            irradiance,
            color,
            shadows,
        } => {
            assert!(shadows);
            assert!(close3(direction, down));
            // No intensity: 1 lux.
            assert!(close(irradiance, 1.0 / 683.0));
            assert!(close3(color, Vec3::splat(0.9)));
        }
        other => panic!("{other:?}"),
    }
    match scene.lights[2].clone() {
        Light::Spot {
            power_w,
            outer_deg,
            blend,
            color,
            ..
        } => {
            // Every default: 1 cd, cone 0 to π/4, white.
            assert!(close(power_w, watts(1.0)));
            assert!(close(outer_deg, 45.0));
            assert_eq!(blend, 1.0);
            assert_eq!(color, Vec3::ONE);
        }
        other => panic!("{other:?}"),
    }
    match scene.lights[3].clone() {
        Light::Point {
            position,
            power_w,
            color,
            radius,
            ..
        } => {
            assert_eq!(radius, 0.0);
            assert!(close3(position, Vec3::ZERO));
            assert!(close(power_w, watts(5.0)));
            assert!(close(power_w, 0.091_991_6));
            assert!(close3(color, Vec3::new(0.9, 0.97, 1.0)));
        }
        other => panic!("{other:?}"),
    }
    assert!(!scene.objects.is_empty());
    // Its textures are kept: base colour and normal maps.
    assert!(scene
        .materials
        .iter()
        .any(|m| m.textures.base_color.is_some()));
    assert!(scene.materials.iter().any(|m| m.textures.normal.is_some()));
    assert!(
        !warnings.iter().any(|w| w.contains("Texture")),
        "{warnings:?}"
    );
}

#[test]
fn alpha_blend_gives_opacity() {
    if common::shared("assets").is_none() {
        return;
    }
    let scene = load("blender-io-tests/01_alpha_blend/01_alpha_blend.gltf");
    let doc = json("blender-io-tests/01_alpha_blend/01_alpha_blend.gltf");
    for (i, m) in doc["materials"].as_array().unwrap().iter().enumerate() {
        let Some(material) = scene
            .materials
            .iter()
            .find(|s| Some(s.name.as_str()) == m["name"].as_str())
        else {
            continue;
        };
        let alpha = m["pbrMetallicRoughness"]["baseColorFactor"][3]
            .as_f64()
            .unwrap_or(1.0) as f32;
        let want = if m["alphaMode"] == "BLEND" || m["alphaMode"] == "MASK" {
            alpha
        } else {
            1.0
        };
        assert!(close3(material.opacity, Vec3::splat(want)), "material {i}");
    }
}

/// Every sample file loads or fails with an error; nothing panics.
#[test]
fn every_sample_file_loads_or_fails_cleanly() {
    if common::shared("assets").is_none() {
        return;
    }
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if matches!(
                path.extension().and_then(|e| e.to_str()),
                Some("gltf" | "glb")
            ) {
                out.push(path);
            }
        }
    }
    let mut files = Vec::new();
    walk(&assets(), &mut files);
    files.sort();
    assert!(files.len() >= 20, "{files:?}");
    let mut loaded = 0;
    for file in &files {
        let result = std::panic::catch_unwind(|| gltf::read_with_warnings(file));
        match result {
            Ok(Ok((scene, _))) => {
                loaded += 1;
                assert!(scene.camera.camera_to_world[0].value.is_finite());
                assert!(!scene.lights.is_empty());
                for object in &scene.objects {
                    let (points, counts, indices, normals, st) = mesh(&object.primitive);
                    assert_eq!(indices.len(), 3 * counts.len());
                    assert!(indices.iter().all(|&i| (i as usize) < points.len()));
                    assert_eq!(normals.len(), points.len());
                    assert!(st.is_none_or(|st| st.len() == points.len()));
                    if let Some(m) = object.material {
                        assert!(m < scene.materials.len());
                    }
                }
            }
            Ok(Err(e)) => {
                let text = e.to_string();
                let name = file.file_name().unwrap().to_string_lossy();
                assert!(text.contains(name.as_ref()), "{text}");
            }
            Err(_) => panic!("{} panicked", file.display()),
        }
    }
    // Every shared sample is valid glTF and loads.
    assert_eq!(loaded, files.len());
}

fn assert_names(err: ImportError, file: &Path, words: &[&str]) {
    let text = err.to_string();
    let name = file.file_name().unwrap().to_string_lossy();
    assert!(text.contains(name.as_ref()), "{text}");
    for w in words {
        assert!(text.contains(w), "{text} lacks {w}");
    }
}

#[test]
fn malformed_glb_files_are_errors() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let glb = std::fs::read(asset("khronos/Box/glTF-Binary/Box.glb")).unwrap();
    for len in [0, 3, 12, 20, 100, glb.len() / 2, glb.len() - 4] {
        let path = dir.path().join(format!("truncated{len}.glb"));
        std::fs::write(&path, &glb[..len]).unwrap();
        let err = gltf::read(&path).unwrap_err();
        assert_names(err, &path, &[]);
    }
    let mut wrong = glb.clone();
    wrong[..4].copy_from_slice(b"glTX");
    let path = dir.path().join("magic.glb");
    std::fs::write(&path, &wrong).unwrap();
    assert_names(gltf::read(&path).unwrap_err(), &path, &[]);
    let err = gltf::read(&dir.path().join("absent.glb")).unwrap_err();
    assert!(matches!(err, ImportError::Io { .. }));
    assert!(err.to_string().contains("absent.glb"));
}

/// Box.gltf and its buffer copied into a temporary folder, with the JSON edited.
fn edited_box(dir: &Path, name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> PathBuf {
    let mut doc = json("khronos/Box/glTF/Box.gltf");
    edit(&mut doc);
    std::fs::copy(asset("khronos/Box/glTF/Box0.bin"), dir.join("Box0.bin")).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    path
}

#[test]
fn malformed_gltf_files_are_errors() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();

    let path = d.join("bad_json.gltf");
    std::fs::write(&path, b"{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [").unwrap();
    assert_names(gltf::read(&path).unwrap_err(), &path, &["JSON"]);

    let path = edited_box(d, "missing_bin.gltf", |doc| {
        doc["buffers"][0]["uri"] = "nowhere.bin".into();
    });
    assert_names(
        gltf::read(&path).unwrap_err(),
        &path,
        &["buffers[0]", "nowhere.bin"],
    );

    let path = edited_box(d, "short_bin.gltf", |doc| {
        doc["buffers"][0]["byteLength"] = 100_000.into();
    });
    assert_names(gltf::read(&path).unwrap_err(), &path, &["buffers[0]"]);

    let path = edited_box(d, "accessor_range.gltf", |doc| {
        doc["accessors"][2]["count"] = 1000.into();
    });
    assert_names(
        gltf::read(&path).unwrap_err(),
        &path,
        &["meshes[0].primitives[0]"],
    );

    let path = edited_box(d, "accessor_offset.gltf", |doc| {
        doc["accessors"][1]["byteOffset"] = 10_000.into();
    });
    assert_names(gltf::read(&path).unwrap_err(), &path, &[]);

    let path = edited_box(d, "dangling.gltf", |doc| {
        doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 17.into();
    });
    assert_names(gltf::read(&path).unwrap_err(), &path, &[]);

    let path = edited_box(d, "wrong_type.gltf", |doc| {
        doc["accessors"][2]["type"] = "VEC2".into();
    });
    assert_names(
        gltf::read(&path).unwrap_err(),
        &path,
        &["meshes[0].primitives[0]"],
    );

    let path = edited_box(d, "required.gltf", |doc| {
        doc["extensionsUsed"] = serde_json::json!(["KHR_draco_mesh_compression", "EXT_foo"]);
        doc["extensionsRequired"] = serde_json::json!(["KHR_draco_mesh_compression"]);
    });
    assert_names(
        gltf::read(&path).unwrap_err(),
        &path,
        &["extensionsRequired", "KHR_draco_mesh_compression"],
    );

    let path = edited_box(d, "used.gltf", |doc| {
        doc["extensionsUsed"] = serde_json::json!(["EXT_foo", "KHR_texture_transform"]);
        doc["extensionsRequired"] = serde_json::json!(["KHR_texture_transform"]);
    });
    let (_, warnings) = gltf::read_with_warnings(&path).unwrap();
    assert!(
        warnings.iter().any(|w| w.contains("EXT_foo")),
        "{warnings:?}"
    );

    let path = edited_box(d, "cycle.gltf", |doc| {
        doc["nodes"][1]["children"] = serde_json::json!([0]);
    });
    assert_names(gltf::read(&path).unwrap_err(), &path, &[]);
}

#[test]
fn bad_indices_and_positions_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let points = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let path = write_gltf(dir.path(), "past", &points, Some(&[0, 1, 3]), 4);
    assert_names(
        gltf::read(&path).unwrap_err(),
        &path,
        &["meshes[0].primitives[0].indices", "3"],
    );
    let nan = [[0.0f32, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let path = write_gltf(dir.path(), "nan", &nan, None, 4);
    assert_names(
        gltf::read(&path).unwrap_err(),
        &path,
        &["meshes[0].primitives[0].attributes.POSITION", "not finite"],
    );
    let inf = [
        [0.0f32, 0.0, f32::INFINITY],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let path = write_gltf(dir.path(), "inf", &inf, None, 4);
    assert_names(gltf::read(&path).unwrap_err(), &path, &["not finite"]);
}

#[test]
fn points_lines_and_empty_meshes_are_skipped_with_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let points = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    for mode in [0, 1, 2, 3] {
        let path = write_gltf(dir.path(), &format!("mode{mode}"), &points, None, mode);
        let (scene, warnings) = gltf::read_with_warnings(&path).unwrap();
        assert!(scene.objects.is_empty());
        assert!(
            warnings.iter().any(|w| w.contains("skipped")),
            "{warnings:?}"
        );
        // Nothing to frame: the auto camera still comes out finite.
        assert!(scene.camera.camera_to_world[0].value.is_finite());
    }
    // Two triangle vertices: no triangle.
    let path = write_gltf(dir.path(), "short", &points[..2], None, 4);
    let (scene, warnings) = gltf::read_with_warnings(&path).unwrap();
    assert!(scene.objects.is_empty());
    assert!(
        warnings.iter().any(|w| w.contains("no triangles")),
        "{warnings:?}"
    );
}

/// Writes a one-mesh glTF with an external buffer: `points` as POSITION, optional u16
/// `indices`, primitive `mode`.
fn write_gltf(
    dir: &Path,
    name: &str,
    points: &[[f32; 3]],
    indices: Option<&[u16]>,
    mode: u32,
) -> PathBuf {
    let mut bin = Vec::new();
    for p in points {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let positions_len = bin.len();
    let mut views =
        vec![serde_json::json!({"buffer": 0, "byteOffset": 0, "byteLength": positions_len})];
    let finite: Vec<[f32; 3]> = points
        .iter()
        .map(|p| p.map(|c| if c.is_finite() { c } else { 0.0 }))
        .collect();
    let min: Vec<f32> = (0..3)
        .map(|k| finite.iter().map(|p| p[k]).fold(f32::INFINITY, f32::min))
        .collect();
    let max: Vec<f32> = (0..3)
        .map(|k| {
            finite
                .iter()
                .map(|p| p[k])
                .fold(f32::NEG_INFINITY, f32::max)
        })
        .collect();
    let mut accessors = vec![serde_json::json!({
        "bufferView": 0, "componentType": 5126, "count": points.len(), "type": "VEC3",
        "min": min, "max": max
    })];
    let mut primitive = serde_json::json!({"attributes": {"POSITION": 0}, "mode": mode});
    if let Some(indices) = indices {
        for i in indices {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        views.push(serde_json::json!({
            "buffer": 0, "byteOffset": positions_len, "byteLength": 2 * indices.len()
        }));
        accessors.push(serde_json::json!({
            "bufferView": 1, "componentType": 5123, "count": indices.len(), "type": "SCALAR"
        }));
        primitive["indices"] = 1.into();
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let bin_name = format!("{name}.bin");
    std::fs::write(dir.join(&bin_name), &bin).unwrap();
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [primitive]}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"uri": bin_name, "byteLength": bin.len()}]
    });
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
    path
}

#[test]
fn materials_emissive_strength_alpha_modes_and_sharing() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = edited_box(dir.path(), "materials.gltf", |doc| {
        doc["extensionsUsed"] = serde_json::json!(["KHR_materials_emissive_strength"]);
        doc["materials"] = serde_json::json!([
            {"name": "unused"},
            {
                "name": "glow",
                "pbrMetallicRoughness": {
                    "baseColorFactor": [0.1, 0.2, 0.3, 0.25],
                    "metallicFactor": 0.75,
                    "roughnessFactor": 0.125
                },
                "emissiveFactor": [1.0, 0.5, 0.25],
                "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}},
                "alphaMode": "BLEND"
            },
            {
                "name": "masked",
                "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.25]},
                "alphaMode": "MASK"
            }
        ]);
        let primitive = doc["meshes"][0]["primitives"][0].clone();
        let mut second = primitive.clone();
        second["material"] = 2.into();
        let mut third = primitive.clone();
        third["material"] = 1.into();
        let mut bare = primitive.clone();
        bare.as_object_mut().unwrap().remove("material");
        let mut first = primitive;
        first["material"] = 1.into();
        doc["meshes"][0]["primitives"] = serde_json::json!([first, second, third, bare]);
    });
    let (scene, warnings) = gltf::read_with_warnings(&path).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    let names: Vec<&str> = scene.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "node1/Mesh/0",
            "node1/Mesh/1",
            "node1/Mesh/2",
            "node1/Mesh/3"
        ]
    );
    let materials: Vec<Option<usize>> = scene.objects.iter().map(|o| o.material).collect();
    // Only the materials used, in order of first use, shared between primitives.
    assert_eq!(materials, [Some(0), Some(1), Some(0), None]);
    assert_eq!(scene.materials.len(), 2);
    let glow = &scene.materials[0];
    assert_eq!(glow.name, "glow");
    assert_eq!(glow.opacity, Vec3::splat(0.25));
    assert_eq!(
        glow.model,
        MaterialModel::MetallicRoughness {
            base_color: Vec3::new(0.1, 0.2, 0.3),
            metallic: 0.75,
            roughness: 0.125,
            emissive: Vec3::new(4.0, 2.0, 1.0),
        }
    );
    assert_eq!(glow.alpha_mode, AlphaMode::Blend);
    let masked = &scene.materials[1];
    assert_eq!(masked.name, "masked");
    assert_eq!(masked.opacity, Vec3::splat(0.25));
    assert_eq!(masked.alpha_mode, AlphaMode::Mask);
    assert_eq!(masked.alpha_cutoff, 0.5);
    assert!(!masked.double_sided);
}

#[test]
fn textures_are_kept_and_load_scene_dispatches_here() {
    if common::shared("assets").is_none() {
        return;
    }
    let path = asset("khronos/InterpolationTest/glTF/InterpolationTest.gltf");
    let (scene, warnings) = gltf::read_with_warnings(&path).unwrap();
    assert!(scene.materials.len() > 1);
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(reyes_importers::load_scene(&path).unwrap(), scene);
    let glb = asset("khronos/Duck/glTF-Binary/Duck.glb");
    let duck = gltf::read(&glb).unwrap();
    assert_eq!(reyes_importers::load_scene(&glb).unwrap(), duck);
    // The Duck's texture lives in the .glb's binary chunk.
    let base = duck.materials[0].textures.base_color.as_ref().unwrap();
    assert!(
        matches!(&base.image, ImageSource::Embedded { bytes, .. } if bytes.starts_with(b"\x89PNG"))
    );
}

#[test]
fn a_file_without_scenes_reads_its_root_nodes() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = edited_box(dir.path(), "no_scene.gltf", |doc| {
        let doc = doc.as_object_mut().unwrap();
        doc.remove("scene");
        doc.remove("scenes");
    });
    let (scene, warnings) = gltf::read_with_warnings(&path).unwrap();
    assert_eq!(scene, load("khronos/Box/glTF/Box.gltf"));
    assert!(
        warnings.iter().any(|w| w.contains("no scene")),
        "{warnings:?}"
    );
}

#[test]
fn an_infinite_perspective_gets_a_far_plane() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut doc = json("khronos/Cameras/glTF/Cameras.gltf");
    doc["cameras"][0]["perspective"]
        .as_object_mut()
        .unwrap()
        .remove("zfar");
    std::fs::copy(
        asset("khronos/Cameras/glTF/simpleSquare.bin"),
        dir.path().join("simpleSquare.bin"),
    )
    .unwrap();
    let path = dir.path().join("infinite.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let scene = gltf::read(&path).unwrap();
    assert_eq!(scene.camera.near, 0.01);
    assert_eq!(scene.camera.far, gltf::INFINITE_FAR);
}

// ---------------------------------------------------------------------------------------------
// Animation.

/// Reads `rel` evaluated at `times` with every animation playing.
fn at_times(rel: &str, times: &[f32]) -> SceneDescription {
    at_times_path(&asset(rel), times, Some(AnimationChoice::All))
}

fn at_times_path(
    path: &Path,
    times: &[f32],
    animation: Option<AnimationChoice>,
) -> SceneDescription {
    let options = GltfOptions {
        times: times.to_vec(),
        animation,
        ..Default::default()
    };
    gltf::read_with_options(path, &options)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .0
}

/// The world matrix at sample `i` of the first object whose node is named `node`.
fn world_of(scene: &SceneDescription, node: &str, i: usize) -> Mat4 {
    let prefix = format!("{node}/");
    let object = scene
        .objects
        .iter()
        .find(|o| o.name.starts_with(&prefix))
        .unwrap_or_else(|| panic!("no object of node {node}"));
    object.object_to_world[i].value
}

/// The node's static translation (zero when absent) from the file's JSON.
fn json_translation(doc: &serde_json::Value, node: usize) -> Vec3 {
    match doc["nodes"][node]["translation"].as_array() {
        Some(t) => Vec3::new(
            t[0].as_f64().unwrap() as f32,
            t[1].as_f64().unwrap() as f32,
            t[2].as_f64().unwrap() as f32,
        ),
        None => Vec3::ZERO,
    }
}

fn assert_mat(a: Mat4, b: Mat4, what: &str) {
    assert!(a.abs_diff_eq(b, 2e-5), "{what}:\n{a}\n!=\n{b}");
}

/// The Hermite basis of the glTF specification's appendix at `s`: (h00, h10, h01, h11).
fn hermite(s: f32) -> (f32, f32, f32, f32) {
    let (s2, s3) = (s * s, s * s * s);
    (
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    )
}

const INTERPOLATION: &str = "khronos/InterpolationTest/glTF/InterpolationTest.gltf";

#[test]
fn interpolation_test_scales() {
    if common::shared("assets").is_none() {
        return;
    }
    let doc = json(INTERPOLATION);
    // Scale keys (accessors 40/41, 44/45): 1, 0.5, 1, 0.5, 1 at these times.
    let keys = [0.041_666_668f32, 0.416_666_66, 0.875, 1.25, 1.666_666_6];
    let mid01 = 0.5 * (keys[0] + keys[1]);
    let quarter01 = keys[0] + 0.25 * (keys[1] - keys[0]);
    let t_step = 0.6; // between keys 1 and 2
    let times = [0.0, quarter01, mid01, t_step, keys[2], 3.0];
    let scene = at_times(INTERPOLATION, &times);
    let mut sorted = times.to_vec();
    sorted.sort_by(f32::total_cmp);
    let index = |t: f32| sorted.iter().position(|&x| x == t).unwrap();
    let scaled = |node: usize, s: f32| {
        Mat4::from_translation(json_translation(&doc, node)) * Mat4::from_scale(Vec3::splat(s))
    };
    // STEP (node 0, "Cube"): the earlier key's value; exactly at a key, that key's.
    for (t, s) in [
        (0.0, 1.0),
        (quarter01, 1.0),
        (t_step, 0.5),
        (keys[2], 1.0),
        (3.0, 1.0),
    ] {
        assert_mat(world_of(&scene, "Cube", index(t)), scaled(0, s), "step");
    }
    // LINEAR (node 3): halfway between 1 and 0.5 is 0.75; a quarter is 0.875.
    for (t, s) in [
        (0.0, 1.0),
        (quarter01, 0.875),
        (mid01, 0.75),
        (t_step, 0.5 + 0.5 * (t_step - keys[1]) / (keys[2] - keys[1])),
        (3.0, 1.0),
    ] {
        assert_mat(
            world_of(&scene, "Cube.001", index(t)),
            scaled(3, s),
            "linear",
        );
    }
    // CUBICSPLINE (node 4), zero tangents: h00·1 + h01·0.5.
    let cubic = |s: f32| {
        let (h00, _, h01, _) = hermite(s);
        h00 * 1.0 + h01 * 0.5
    };
    assert!(close(cubic(0.5), 0.75));
    assert!(close(cubic(0.25), 0.921_875));
    for (t, s) in [
        (0.0, 1.0),
        (quarter01, 0.921_875),
        (mid01, 0.75),
        (keys[2], 1.0),
        (3.0, 1.0),
    ] {
        assert_mat(
            world_of(&scene, "Cube.002", index(t)),
            scaled(4, s),
            "cubic",
        );
    }
}

#[test]
fn interpolation_test_rotations() {
    if common::shared("assets").is_none() {
        return;
    }
    let doc = json(INTERPOLATION);
    // Rotation keys (accessors 46..51): 0°, −45°, −90°, −135°, −180° about Z.
    let keys = [0.0f32, 0.416_666_66, 0.875, 1.25, 1.708_333_4];
    let mid12 = 0.5 * (keys[1] + keys[2]);
    let mid34 = 0.5 * (keys[3] + keys[4]);
    let mid01 = 0.5 * (keys[0] + keys[1]);
    let times = [mid01, mid12, 1.0, mid34, 5.0];
    let scene = at_times(INTERPOLATION, &times);
    let placed = |node: usize, q: glam::Quat| {
        Mat4::from_translation(json_translation(&doc, node)) * Mat4::from_quat(q)
    };
    let z = |deg: f32| glam::Quat::from_rotation_z(deg.to_radians());
    // STEP (node 5): between keys 2 and 3 the value of key 2.
    assert_mat(world_of(&scene, "Cube.003", 2), placed(5, z(-90.0)), "step");
    assert_mat(world_of(&scene, "Cube.003", 1), placed(5, z(-45.0)), "step");
    // LINEAR (node 7): slerp halfway between −45° and −90° is −67.5°, and between −135° and
    // −180° is −157.5°; after the end, −180°.
    assert_mat(
        world_of(&scene, "Cube.005", 1),
        placed(7, z(-67.5)),
        "slerp",
    );
    assert_mat(
        world_of(&scene, "Cube.005", 3),
        placed(7, z(-157.5)),
        "slerp",
    );
    assert_mat(
        world_of(&scene, "Cube.005", 4),
        placed(7, z(-180.0)),
        "slerp",
    );
    // CUBICSPLINE (node 6) halfway between keys 0 and 1, componentwise Hermite then
    // normalised: key 0 value (0,0,0,1), out-tangent (0,0,0,1); key 1 in-tangent
    // (0,0,−0.04789090,0.99885267), value (0,0,−0.38268346,0.92387956).
    let dt = keys[1] - keys[0];
    let (h00, h10, h01, h11) = hermite(0.5);
    let zc = h01 * -0.382_683_46 + h11 * dt * -0.047_890_9;
    let wc = h00 + h10 * dt + h01 * 0.923_879_56 + h11 * dt * 0.998_852_67;
    let q = glam::Quat::from_xyzw(0.0, 0.0, zc, wc).normalize();
    assert_mat(
        world_of(&scene, "Cube.004", 0),
        placed(6, q),
        "cubic rotation",
    );
}

#[test]
fn interpolation_test_translations() {
    if common::shared("assets").is_none() {
        return;
    }
    let doc = json(INTERPOLATION);
    let keys = [0.0f32, 0.416_666_66, 0.833_333_3, 1.25, 1.666_666_6];
    let step_keys = [0.0f32, 0.458_333_34, 0.833_333_3, 1.291_666_6, 1.708_333_4];
    let mid01 = 0.5 * (keys[0] + keys[1]);
    let mid12 = 0.5 * (keys[1] + keys[2]);
    let times = [mid01, 0.6, mid12, 9.0];
    let scene = at_times(INTERPOLATION, &times);
    let t = |x: f32, y: f32| Mat4::from_translation(Vec3::new(x, y, 0.0));
    // STEP (node 8): y = 6.665226, 10, 6, ...; 0.6 lies between step keys 1 and 2.
    assert!(step_keys[1] < 0.6 && 0.6 < step_keys[2]);
    assert_mat(world_of(&scene, "Cube.006", 1), t(0.0, 10.0), "step");
    assert_mat(world_of(&scene, "Cube.006", 0), t(0.0, 6.665_226_5), "step");
    assert_mat(world_of(&scene, "Cube.006", 3), t(0.0, 6.0), "step end");
    // LINEAR (node 10): y from 6.6210146 to 10 at keys 0 and 1.
    let x = -3.297_580_7;
    assert_mat(
        world_of(&scene, "Cube.009", 0),
        t(x, 0.5 * (6.621_014_6 + 10.0)),
        "linear",
    );
    assert_mat(world_of(&scene, "Cube.009", 3), t(x, 6.0), "linear end");
    // CUBICSPLINE (node 9), zero tangents: halfway between y = 10 and y = 6 is 8.
    let x = 3.305_18;
    assert_mat(world_of(&scene, "Cube.008", 2), t(x, 8.0), "cubic");
    let (h00, _, h01, _) = hermite(0.5);
    assert_mat(
        world_of(&scene, "Cube.008", 0),
        t(x, h00 * 6.640_117 + h01 * 10.0),
        "cubic",
    );
    // The translation replaces the node's own: the rest pose is not added.
    assert!(json_translation(&doc, 9).y != 0.0);
}

#[test]
fn box_animated_channels_of_different_lengths() {
    if common::shared("assets").is_none() {
        return;
    }
    // Node 0 (translation, keys 0, 1.25, 2.5, 3.708: y 0, 2.52, 2.52, 0) → node 1 → node 2
    // (the box; rotation keys 1.25, 2.5: identity to 180° about X).
    let times = [0.625, 1.875, 3.0, 5.0];
    let scene = at_times("khronos/BoxAnimated/glTF-Embedded/BoxAnimated.gltf", &times);
    let object = scene
        .objects
        .iter()
        .find(|o| o.name.starts_with("node2/"))
        .unwrap();
    let w = |i: usize| object.object_to_world[i].value;
    let x = |deg: f32| Mat4::from_rotation_x(deg.to_radians());
    let up = |y: f32| Mat4::from_translation(Vec3::new(0.0, y, 0.0));
    // Before the rotation's first key: its first value; halfway up the translation.
    assert_mat(w(0), up(1.26), "t = 0.625");
    // Both channels running: halfway through the rotation (the shorter arc from −identity to
    // (1, 0, 0, ~0) goes through +90°), translation held at 2.52.
    assert_mat(w(1), up(2.52) * x(90.0), "t = 1.875");
    // The rotation has ended (clamped at 180°), the translation comes down.
    let s = (3.0 - 2.5) / (3.708_33 - 2.5);
    assert_mat(w(2), up(2.52 * (1.0 - s)) * x(180.0), "t = 3");
    // After every key: the last values.
    assert_mat(w(3), x(180.0), "t = 5");
    // The static box (node 3) is the same at every time.
    let other = scene
        .objects
        .iter()
        .find(|o| o.name.starts_with("node3/"))
        .unwrap();
    assert_eq!(other.object_to_world.len(), 4);
    assert!(other
        .object_to_world
        .iter()
        .all(|s| s.value == other.object_to_world[0].value));
}

#[test]
fn animated_triangle_turns_about_z() {
    if common::shared("assets").is_none() {
        return;
    }
    let scene = at_times(
        "khronos/AnimatedTriangle/glTF-Embedded/AnimatedTriangle.gltf",
        &[0.125, 0.375, 0.5, 2.0],
    );
    let w = &scene.objects[0].object_to_world;
    let z = |deg: f32| Mat4::from_rotation_z(deg.to_radians());
    // Keys every 0.25 s: 0°, 90° (stored as 0.707, 0.707, not quite unit), 180°, 270°, 360°.
    assert_mat(w[0].value, z(45.0), "0.125");
    assert_mat(w[1].value, z(135.0), "0.375");
    assert_mat(w[2].value, z(180.0), "0.5");
    assert_mat(w[3].value, Mat4::IDENTITY, "after the end");
}

#[test]
fn blender_cubic_spline_rotate_and_translate() {
    if common::shared("assets").is_none() {
        return;
    }
    // Keys at 0, 1, 2 s with zero tangents: rotation identity, 90° about X, identity.
    let scene = at_times(
        "blender-io-tests/01_cs_rotate/01_cs_rotate.gltf",
        &[0.5, 1.0, 1.5, 4.0],
    );
    let w = &world_of(&scene, "Cube", 0);
    let (h00, _, h01, _) = hermite(0.5);
    let q =
        glam::Quat::from_xyzw(h01 * FRAC_1_SQRT_2, 0.0, 0.0, h00 + h01 * FRAC_1_SQRT_2).normalize();
    assert_mat(*w, Mat4::from_quat(q), "0.5 s");
    // That is 45° about X.
    assert_mat(*w, Mat4::from_rotation_x(PI / 4.0), "45°");
    assert_mat(
        world_of(&scene, "Cube", 1),
        Mat4::from_rotation_x(PI / 2.0),
        "1 s",
    );
    assert_mat(
        world_of(&scene, "Cube", 2),
        Mat4::from_rotation_x(PI / 4.0),
        "1.5 s",
    );
    assert_mat(world_of(&scene, "Cube", 3), Mat4::IDENTITY, "after the end");

    // Translation keys (0,0,0), (2,1,0), (0,0,0).
    let scene = at_times(
        "blender-io-tests/01_cs_translate/01_cs_translate.gltf",
        &[0.25, 0.5, 1.0, -1.0],
    );
    let t = |v: Vec3| Mat4::from_translation(v);
    let (_, _, h01, _) = hermite(0.25);
    assert!(close(h01, 0.156_25));
    assert_mat(
        world_of(&scene, "Cube", 0),
        Mat4::IDENTITY,
        "before the start",
    );
    assert_mat(
        world_of(&scene, "Cube", 1),
        t(Vec3::new(2.0, 1.0, 0.0) * h01),
        "0.25 s",
    );
    assert_mat(
        world_of(&scene, "Cube", 2),
        t(Vec3::new(1.0, 0.5, 0.0)),
        "0.5 s",
    );
    assert_mat(
        world_of(&scene, "Cube", 3),
        t(Vec3::new(2.0, 1.0, 0.0)),
        "1 s",
    );
}

#[test]
fn animation_ranges_name_and_bound_each_animation() {
    if common::shared("assets").is_none() {
        return;
    }
    let ranges = gltf::animation_ranges(&asset(INTERPOLATION)).unwrap();
    assert_eq!(ranges.len(), 9);
    assert_eq!(ranges[0].0, "Step Scale");
    assert!(close(ranges[0].1, 0.041_666_668) && close(ranges[0].2, 1.666_666_6));
    assert_eq!(ranges[3].0, "Step Rotation");
    assert!(close(ranges[3].1, 0.0) && close(ranges[3].2, 1.708_333_4));
    let ranges =
        gltf::animation_ranges(&asset("khronos/BoxAnimated/glTF-Embedded/BoxAnimated.gltf"))
            .unwrap();
    // Unnamed: animation0; over both channels (1.25–2.5 and 0–3.708).
    assert_eq!(ranges.len(), 1);
    assert_eq!(ranges[0].0, "animation0");
    assert!(
        close(ranges[0].1, 0.0) && close(ranges[0].2, 3.708_33),
        "{ranges:?}"
    );
    let ranges = gltf::animation_ranges(&asset(
        "khronos/AnimatedTriangle/glTF-Embedded/AnimatedTriangle.gltf",
    ))
    .unwrap();
    assert_eq!(ranges, [("animation0".to_string(), 0.0, 1.0)]);
    for file in [
        "blender-io-tests/01_cs_rotate/01_cs_rotate.gltf",
        "blender-io-tests/01_cs_translate/01_cs_translate.gltf",
    ] {
        let ranges = gltf::animation_ranges(&asset(file)).unwrap();
        assert_eq!(ranges, [("CubeAction".to_string(), 0.0, 2.0)]);
    }
    assert!(gltf::animation_ranges(&asset("khronos/Box/glTF/Box.gltf"))
        .unwrap()
        .is_empty());
}

#[test]
fn requested_times_give_sorted_samples_and_one_animation_can_be_chosen() {
    if common::shared("assets").is_none() {
        return;
    }
    let path = asset("blender-io-tests/01_cs_translate/01_cs_translate.gltf");
    let scene = at_times_path(&path, &[1.0, 0.0, 0.5, 0.5], Some(AnimationChoice::All));
    let times: Vec<f32> = scene.objects[0]
        .object_to_world
        .iter()
        .map(|s| s.time)
        .collect();
    assert_eq!(times, [0.0, 0.5, 1.0]);
    let camera_times: Vec<f32> = scene
        .camera
        .camera_to_world
        .iter()
        .map(|s| s.time)
        .collect();
    assert_eq!(camera_times, [0.0, 0.5, 1.0]);
    // The camera does not move.
    assert!(scene
        .camera
        .camera_to_world
        .iter()
        .all(|s| s.value == scene.camera.camera_to_world[0].value));
    // The default is one sample at time 0, as before.
    let scene = gltf::read(&path).unwrap();
    assert_eq!(scene.objects[0].object_to_world.len(), 1);
    assert_eq!(scene.objects[0].object_to_world[0].time, 0.0);
    // Only the "Step Scale" animation: the linear-scale cube stays at rest.
    let scene = at_times_path(
        &asset(INTERPOLATION),
        &[0.6],
        Some(AnimationChoice::Index(0)),
    );
    let doc = json(INTERPOLATION);
    assert_mat(
        world_of(&scene, "Cube.001", 0),
        Mat4::from_translation(json_translation(&doc, 3)),
        "not animated",
    );
    assert_mat(
        world_of(&scene, "Cube", 0),
        Mat4::from_scale(Vec3::splat(0.5)),
        "animated",
    );
    let options = GltfOptions {
        animation: Some(AnimationChoice::Index(99)),
        ..Default::default()
    };
    let err = gltf::read_with_options(&asset(INTERPOLATION), &options).unwrap_err();
    assert!(err.to_string().contains("animations[99]"), "{err}");
    let options = GltfOptions {
        times: vec![f32::NAN],
        ..Default::default()
    };
    assert!(gltf::read_with_options(&path, &options).is_err());
}

/// Reads `path` playing every animation, so a fault in any of them is met.
fn read_all(path: &Path) -> Result<SceneDescription, reyes_importers::ImportError> {
    let options = GltfOptions {
        animation: Some(AnimationChoice::All),
        ..Default::default()
    };
    gltf::read_with_options(path, &options).map(|(scene, _)| scene)
}

/// InterpolationTest copied into `dir` with its JSON edited and its buffer patched.
fn edited_interpolation(
    dir: &Path,
    name: &str,
    edit: impl FnOnce(&mut serde_json::Value, &mut Vec<u8>),
) -> PathBuf {
    let mut doc = json(INTERPOLATION);
    let mut bin = std::fs::read(asset("khronos/InterpolationTest/glTF/interpolation.bin")).unwrap();
    edit(&mut doc, &mut bin);
    std::fs::write(dir.join("interpolation.bin"), &bin).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    path
}

#[test]
fn invalid_samplers_are_errors_naming_the_sampler() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // Animation 5 ("Linear Rotation") reads its times from accessor 50: make key 2 earlier
    // than key 1.
    let path = edited_interpolation(dir.path(), "decreasing.gltf", |doc, bin| {
        let accessor = &doc["accessors"][50];
        let view = &doc["bufferViews"][accessor["bufferView"].as_u64().unwrap() as usize];
        let offset =
            view["byteOffset"].as_u64().unwrap_or(0) + accessor["byteOffset"].as_u64().unwrap_or(0);
        let at = offset as usize + 2 * 4;
        bin[at..at + 4].copy_from_slice(&0.1f32.to_le_bytes());
    });
    let err = read_all(&path).unwrap_err();
    assert_names(err, &path, &["animations[5].samplers[0]", "decrease"]);
    let err = gltf::animation_ranges(&path).unwrap_err();
    assert_names(err, &path, &["animations[5].samplers[0]"]);

    // Animation 2 ("CubicSpline Scale") given the 5-element output of the linear one: a cubic
    // spline needs 3 per key.
    let path = edited_interpolation(dir.path(), "count.gltf", |doc, _| {
        doc["animations"][2]["samplers"][0]["output"] = 41.into();
    });
    let err = read_all(&path).unwrap_err();
    assert_names(err, &path, &["animations[2].samplers[0]", "15"]);

    // Animation 8 ("Linear Translation"): 4 input times for 5 outputs.
    let path = edited_interpolation(dir.path(), "short_input.gltf", |doc, _| {
        let input = doc["animations"][8]["samplers"][0]["input"]
            .as_u64()
            .unwrap() as usize;
        doc["accessors"][input]["count"] = 4.into();
    });
    let err = read_all(&path).unwrap_err();
    assert_names(err, &path, &["animations[8].samplers[0]"]);

    // A rotation channel whose output is a VEC3.
    let path = edited_interpolation(dir.path(), "vec3.gltf", |doc, _| {
        doc["animations"][5]["samplers"][0]["output"] = 57.into();
    });
    let err = read_all(&path).unwrap_err();
    assert_names(err, &path, &["animations[5].samplers[0]"]);
}

// ---------------------------------------------------------------------------------------------
// Morph targets and skins, posed at every requested time.

#[test]
fn simple_morph_weights_from_the_animation_or_the_mesh() {
    if common::shared("assets").is_none() {
        return;
    }
    let rel = "khronos/SimpleMorph/glTF/SimpleMorph.gltf";
    // Base triangle (0,0,0), (1,0,0), (0.5,0.5,0); target 0 moves vertex 2 by (−1, 1, 0),
    // target 1 by (1, 1, 0). Weight keys at 0, 1, 2, 3, 4 s: (0,0), (0,1), (1,1), (1,0), (0,0).
    let (scene, warnings) = gltf::read_with_options(
        &asset(rel),
        &GltfOptions {
            times: vec![1.5, 2.0],
            ..Default::default()
        },
    )
    .unwrap();
    let (points, _, _, _, _) = mesh(&scene.objects[0].primitive);
    // At 1.5 s (the first time, the primitive's own shape): weights (0.5, 1).
    let by_hand =
        Vec3::new(0.5, 0.5, 0.0) + 0.5 * Vec3::new(-1.0, 1.0, 0.0) + Vec3::new(1.0, 1.0, 0.0);
    assert!(close3(points[2], by_hand), "{}", points[2]);
    assert!(close3(points[0], Vec3::ZERO));
    assert!(warnings.is_empty(), "{warnings:?}");
    // One deformation sample per time: at 2 s the weights are (1, 1).
    let d = &scene.objects[0].deformation;
    assert_eq!(d.iter().map(|s| s.time).collect::<Vec<_>>(), [1.5, 2.0]);
    assert_eq!(d[0].value.points, points);
    let at_two = Vec3::new(0.5, 0.5, 0.0) + Vec3::new(-1.0, 1.0, 0.0) + Vec3::new(1.0, 1.0, 0.0);
    assert!(
        close3(d[1].value.points[2], at_two),
        "{}",
        d[1].value.points[2]
    );
    assert!(close3(d[1].value.points[0], Vec3::ZERO));
    // At time 0 the animation gives (0, 0): the base shape, with no warning and, at one
    // time, no deformation.
    let (scene, warnings) = gltf::read_with_warnings(&asset(rel)).unwrap();
    let (points, _, _, _, _) = mesh(&scene.objects[0].primitive);
    assert!(close3(points[2], Vec3::new(0.5, 0.5, 0.0)));
    assert!(scene.objects[0].deformation.is_empty());
    assert!(
        !warnings.iter().any(|w| w.contains("morph")),
        "{warnings:?}"
    );
    // Without the animation, the mesh's weights (0.5, 0.5).
    let dir = tempfile::tempdir().unwrap();
    for bin in ["simpleMorphGeometry.bin", "simpleMorphAnimation.bin"] {
        std::fs::copy(
            asset(&format!("khronos/SimpleMorph/glTF/{bin}")),
            dir.path().join(bin),
        )
        .unwrap();
    }
    let mut doc = json(rel);
    doc.as_object_mut().unwrap().remove("animations");
    let path = dir.path().join("still.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let scene = gltf::read(&path).unwrap();
    let (points, _, _, _, _) = mesh(&scene.objects[0].primitive);
    let by_hand =
        Vec3::new(0.5, 0.5, 0.0) + 0.5 * Vec3::new(-1.0, 1.0, 0.0) + 0.5 * Vec3::new(1.0, 1.0, 0.0);
    assert!(close3(points[2], by_hand), "{}", points[2]);
}

#[test]
fn animated_morph_cube_at_a_key() {
    if common::shared("assets").is_none() {
        return;
    }
    let rel = "khronos/AnimatedMorphCube/glTF/AnimatedMorphCube.gltf";
    // Key 30 of the weights sampler is at 1.0000004 s with weights (0.683594, 0); vertex 5 is
    // (−0.01, −0.01, −0.01) and target 0 moves it by (0, 0.0189325, 0).
    let t = 1.000_000_4f32;
    let scene = at_times(rel, &[t]);
    let (points, _, _, normals, _) = mesh(&scene.objects[0].primitive);
    let base = Vec3::new(-0.009_999_993, -0.010_000_005, -0.01);
    let by_hand = base + 0.683_594 * Vec3::new(0.0, 0.018_932_53, 0.0);
    assert!(
        (points[5] - by_hand).length() < 1e-7,
        "{} {by_hand}",
        points[5]
    );
    // Its targets have no normal offsets.
    assert!(close3(normals[5], Vec3::NEG_Z));
    // Not skinned: the node's scale 100 and rotation still place it.
    let m = scene.objects[0].object_to_world[0].value;
    assert!(close(m.determinant(), 1.0e6));
}

#[test]
fn simple_skin_blends_its_joints() {
    if common::shared("assets").is_none() {
        return;
    }
    let rel = "khronos/SimpleSkin/glTF-Embedded/SimpleSkin.gltf";
    // Joints: node 1 (translation (0, 1, 0)) and its child node 2, whose rotation reaches 90°
    // about Z at 1 s. Both inverse bind matrices translate by (−0.5, −1, 0).
    let scene = at_times(rel, &[1.0]);
    let object = &scene.objects[0];
    assert_eq!(object.object_to_world[0].value, Mat4::IDENTITY);
    let (points, _, _, normals, _) = mesh(&object.primitive);
    let j0 = Mat4::from_translation(Vec3::Y) * Mat4::from_translation(Vec3::new(-0.5, -1.0, 0.0));
    let j1 = Mat4::from_translation(Vec3::Y)
        * Mat4::from_rotation_z(PI / 2.0)
        * Mat4::from_translation(Vec3::new(-0.5, -1.0, 0.0));
    // Vertex 8 (0, 2, 0): all joint 1 → (−1, 0.5, 0).
    assert!(
        close3(points[8], Vec3::new(-1.0, 0.5, 0.0)),
        "{}",
        points[8]
    );
    assert!(close3(
        points[8],
        j1.transform_point3(Vec3::new(0.0, 2.0, 0.0))
    ));
    // Vertex 4 (0, 1, 0): half each → ½(−0.5, 1, 0) + ½(0, 0.5, 0).
    let p = Vec3::new(0.0, 1.0, 0.0);
    let blended = 0.5 * j0.transform_point3(p) + 0.5 * j1.transform_point3(p);
    assert!(close3(blended, Vec3::new(-0.25, 0.75, 0.0)));
    assert!(close3(points[4], blended), "{}", points[4]);
    // Vertex 0 (0, 0, 0): all joint 0, which has not turned.
    assert!(close3(points[0], Vec3::new(-0.5, 0.0, 0.0)));
    // The normals are computed from the skinned shape, which stays in the z = 0 plane.
    assert!(normals.iter().all(|n| close(n.z.abs(), 1.0)));
    // At rest (time 0) every joint matrix is the same translation.
    let scene = gltf::read(&asset(rel)).unwrap();
    let (points, _, _, _, _) = mesh(&scene.objects[0].primitive);
    assert!(close3(points[8], Vec3::new(-0.5, 2.0, 0.0)));
}

#[test]
fn fox_walk_cycle_deforms_its_skin_and_loops() {
    if common::shared("assets").is_none() {
        return;
    }
    let path = asset("khronos/Fox/glTF-Binary/Fox.glb");
    let walk = 1; // animations: Survey, Walk, Run
    let points_at = |t: f32| {
        let scene = at_times_path(&path, &[t], Some(AnimationChoice::Index(walk)));
        let (points, ..) = mesh(&scene.objects[0].primitive);
        points.to_vec()
    };
    let (start, mid, end) = (points_at(0.0), points_at(0.354), points_at(0.708));
    let rest = {
        let scene = gltf::read(&path).unwrap();
        let (points, ..) = mesh(&scene.objects[0].primitive);
        points.to_vec()
    };
    let size = |p: &[Vec3]| {
        let (lo, hi) = p.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), q| {
            (lo.min(*q), hi.max(*q))
        });
        hi - lo
    };
    let largest_move = |a: &[Vec3], b: &[Vec3]| {
        a.iter()
            .zip(b)
            .map(|(p, q)| (*p - *q).length())
            .fold(0.0f32, f32::max)
    };
    let extent = size(&rest).max_element();
    // Half a stride apart the legs have swung: some vertices move by a tenth of the fox's size.
    assert!(
        largest_move(&start, &mid) > 0.1 * extent,
        "{}",
        largest_move(&start, &mid)
    );
    // The cycle loops: its first and last poses agree far more closely than mid-cycle ones.
    assert!(largest_move(&start, &end) < 0.2 * largest_move(&start, &mid));
    // Skinning moves limbs; it does not blow the mesh up.
    for p in [&start, &mid, &end] {
        let s = size(p);
        assert!(
            s.max_element() < 1.5 * extent && s.max_element() > 0.6 * extent,
            "{s}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// A shutter: samples at its ends, at the keys inside and along turning arcs.

/// BoxAnimated with a node 4 hung 2 m along +Z from the turning box (node 2), so that its
/// world position swings round an arc about node 2's X axis while node 2 turns.
fn box_animated_with_an_arm(dir: &Path) -> PathBuf {
    let rel = "khronos/BoxAnimated/glTF-Embedded/BoxAnimated.gltf";
    let mut doc = json(rel);
    doc["nodes"][2]["children"] = serde_json::json!([4]);
    let arm = serde_json::json!({"name": "arm", "mesh": 1, "translation": [0, 0, 2]});
    doc["nodes"].as_array_mut().unwrap().push(arm);
    let path = dir.join("BoxAnimatedArm.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    path
}

#[test]
fn a_shutter_samples_its_ends_the_keys_inside_and_the_arc_between() {
    let Some(_) = common::shared("assets") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = box_animated_with_an_arm(dir.path());
    // Node 0's translation has keys at 0, 1.25, 2.5 and 3.708 s; node 2's rotation turns from
    // identity (1.25 s) to 180° about X (2.5 s). A shutter over [1, 2] s holds the key at
    // 1.25 s and the turn, so it is sampled at its ends, the key and every 1/8 s between.
    let options = LoadOptions {
        shutter: Some([1.0, 2.0]),
        ..Default::default()
    };
    let (scene, warnings) = reyes_importers::load_scene_with(&path, &options).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(scene.camera.shutter, [1.0, 2.0]);
    let want: Vec<f32> = (0..=8).map(|i| 1.0 + i as f32 / 8.0).collect();
    let of = |prefix: &str| {
        scene
            .objects
            .iter()
            .find(|o| o.name.starts_with(prefix))
            .unwrap_or_else(|| panic!("no {prefix}"))
    };
    for object in [of("node2/"), of("arm/"), of("node3/")] {
        let times: Vec<f32> = object.object_to_world.iter().map(|s| s.time).collect();
        assert_eq!(times.len(), want.len(), "{}: {times:?}", object.name);
        for (t, w) in times.iter().zip(&want) {
            assert!((t - w).abs() < 1e-6, "{}: {times:?}", object.name);
        }
    }
    // The camera (made up for a file without one) is sampled at the same times.
    assert_eq!(scene.camera.camera_to_world.len(), want.len());

    let turned = |t: f32| PI * ((t - 1.25) / 1.25).max(0.0);
    let lift = |t: f32| 2.52 * (t / 1.25).min(1.0);
    let (boxed, arm) = (of("node2/"), of("arm/"));
    for (b, a) in boxed.object_to_world.iter().zip(&arm.object_to_world) {
        let t = b.time;
        // The box: lifted by node 0, turned about X by the rotation's interpolated angle.
        let want =
            Mat4::from_translation(Vec3::new(0.0, lift(t), 0.0)) * Mat4::from_rotation_x(turned(t));
        assert_mat(b.value, want, &format!("box at {t}"));
        // The arm swings round the arc: its offset from the box keeps its 2 m length and
        // turns with the box, (0, −2 sin theta, 2 cos theta).
        let offset = a.value.transform_point3(Vec3::ZERO) - b.value.transform_point3(Vec3::ZERO);
        assert!(close(offset.length(), 2.0), "arm at {t}: {offset}");
        let theta = turned(t);
        assert!(
            close3(
                offset,
                Vec3::new(0.0, -2.0 * theta.sin(), 2.0 * theta.cos())
            ),
            "arm at {t}: {offset}"
        );
    }
    // Consecutive samples are at most 1/8 of the shutter apart, so the arm's chord between two
    // samples stays within 1.2 % of its radius of the arc (18° steps at most).
    for pair in arm.object_to_world.windows(2) {
        assert!(pair[1].time > pair[0].time);
        let step = turned(pair[1].time) - turned(pair[0].time);
        assert!(step <= PI * 0.125 / 1.25 + 1e-5, "{step}");
    }
}

#[test]
fn a_shutter_without_turns_or_keys_inside_samples_its_ends_only() {
    let Some(_) = common::shared("assets") else {
        return;
    };
    let rel = "khronos/BoxAnimated/glTF-Embedded/BoxAnimated.gltf";
    // Over [0.25, 0.75] s only node 0's translation moves (no key inside, no rotation).
    let options = GltfOptions {
        shutter: Some([0.25, 0.75]),
        times: vec![3.0],
        ..Default::default()
    };
    let (scene, _) = gltf::read_with_options(&asset(rel), &options).unwrap();
    let lifted = scene.objects.iter().find(|o| o.name.starts_with("node2/"));
    let w = &lifted.unwrap().object_to_world;
    assert_eq!(w.iter().map(|s| s.time).collect::<Vec<_>>(), [0.25, 0.75]);
    let y = |i: usize| w[i].value.transform_point3(Vec3::ZERO).y;
    assert!(
        close(y(0), 2.52 * 0.2) && close(y(1), 2.52 * 0.6),
        "{} {}",
        y(0),
        y(1)
    );
    assert_eq!(scene.camera.shutter, [0.25, 0.75]);
    // A shutter of no length is one time, like `times`.
    let options = GltfOptions {
        shutter: Some([0.5, 0.5]),
        ..Default::default()
    };
    let (scene, _) = gltf::read_with_options(&asset(rel), &options).unwrap();
    assert_eq!(scene.objects[0].object_to_world.len(), 1);
    assert_eq!(scene.objects[0].object_to_world[0].time, 0.5);
    // A shutter that closes before it opens is an error.
    let options = GltfOptions {
        shutter: Some([1.0, 0.5]),
        ..Default::default()
    };
    let err = gltf::read_with_options(&asset(rel), &options).unwrap_err();
    assert_names(err, &asset(rel), &["options.shutter", "open"]);
}

#[test]
fn a_morph_under_a_shutter_is_sampled_at_its_ends_and_the_weight_keys_inside() {
    let Some(_) = common::shared("assets") else {
        return;
    };
    let rel = "khronos/SimpleMorph/glTF/SimpleMorph.gltf";
    // Weight keys every second: (0,0), (0,1), (1,1), (1,0), (0,0). Vertex 2 is
    // (0.5, 0.5, 0) + w0 (−1, 1, 0) + w1 (1, 1, 0).
    let options = GltfOptions {
        shutter: Some([0.5, 1.5]),
        ..Default::default()
    };
    let (scene, warnings) = gltf::read_with_options(&asset(rel), &options).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    let object = &scene.objects[0];
    let d = &object.deformation;
    assert_eq!(
        d.iter().map(|s| s.time).collect::<Vec<_>>(),
        [0.5, 1.0, 1.5]
    );
    let vertex = |w0: f32, w1: f32| {
        Vec3::new(0.5, 0.5, 0.0) + w0 * Vec3::new(-1.0, 1.0, 0.0) + w1 * Vec3::new(1.0, 1.0, 0.0)
    };
    for (sample, want) in d
        .iter()
        .zip([vertex(0.0, 0.5), vertex(0.0, 1.0), vertex(0.5, 1.0)])
    {
        let p = sample.value.points[2];
        assert!(close3(p, want), "at {} s: {p}, not {want}", sample.time);
        // Every sample has the mesh's topology and a unit normal per point.
        let normals = sample.value.normals.as_deref().expect("normals");
        assert_eq!(sample.value.points.len(), 3);
        assert!(normals.iter().all(|n| close(n.length(), 1.0)));
    }
    // The primitive holds the shape at the open; the (still) node is sampled at the ends.
    assert_eq!(mesh(&object.primitive).0, d[0].value.points.as_slice());
    let times: Vec<f32> = object.object_to_world.iter().map(|s| s.time).collect();
    assert_eq!(times, [0.5, 1.5]);
    reyes_importers::scene::deformation::check(&object.primitive, d).unwrap();
}

#[test]
fn a_skin_under_a_shutter_is_posed_at_its_ends_and_along_its_joints_turn() {
    let Some(_) = common::shared("assets") else {
        return;
    };
    let rel = "khronos/SimpleSkin/glTF-Embedded/SimpleSkin.gltf";
    let shutter = GltfOptions {
        shutter: Some([1.0, 2.0]),
        ..Default::default()
    };
    let (scene, warnings) = gltf::read_with_options(&asset(rel), &shutter).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    // Joint node 2 turns through the shutter: poses every 1/8 of it (its key at 1.5 s among
    // them), each the shape the file gives at that time.
    let d = &scene.objects[0].deformation;
    let eighths: Vec<f32> = (0..=8).map(|k| 1.0 + k as f32 / 8.0).collect();
    assert_eq!(d.iter().map(|s| s.time).collect::<Vec<_>>(), eighths);
    for (k, sample) in d.iter().enumerate().step_by(4) {
        let still = at_times(rel, &[sample.time]);
        let want = mesh(&still.objects[0].primitive).0;
        assert!(
            sample
                .value
                .points
                .iter()
                .zip(want)
                .all(|(a, b)| close3(*a, *b)),
            "pose {k} at {} s",
            sample.time
        );
    }
    // The turn moves the tip: vertex 8 (0, 2, 0) sweeps from 90° at 1 s back towards rest.
    let tip = |k: usize| d[k].value.points[8];
    assert!(close3(tip(0), Vec3::new(-1.0, 0.5, 0.0)), "{}", tip(0));
    assert!((tip(8) - tip(0)).length() > 0.1, "{} {}", tip(0), tip(8));
    // The primitive is the pose at the open; the skinned object stays at the identity.
    assert_eq!(
        mesh(&scene.objects[0].primitive).0,
        d[0].value.points.as_slice()
    );
    let w = &scene.objects[0].object_to_world;
    assert!(w.iter().all(|s| s.value == Mat4::IDENTITY));
}

#[test]
fn color_0_alpha_is_read_from_float_and_normalised_integers() {
    let dir = tempfile::tempdir().unwrap();
    let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    // Three RGBA colours, alpha 0, one half and one, encoded as each component type says.
    let rgba = [
        1.0f32, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.5, 0.0, 0.0, 1.0, 1.0,
    ];
    let encode = |component: u32| -> Vec<u8> {
        match component {
            5121 => rgba.iter().map(|x| (x * 255.0).round() as u8).collect(),
            5123 => rgba
                .iter()
                .flat_map(|x| ((x * 65535.0).round() as u16).to_le_bytes())
                .collect(),
            _ => rgba.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    };
    for (name, component, half) in [
        ("u8", 5121, 128.0 / 255.0),
        ("u16", 5123, 32768.0 / 65535.0),
        ("f32", 5126, 0.5),
    ] {
        let bytes = encode(component);
        let path = write_gltf(dir.path(), name, &tri, None, 4);
        let bin_path = dir.path().join(format!("{name}.bin"));
        let mut bin = std::fs::read(&bin_path).unwrap();
        let offset = bin.len();
        bin.extend(&bytes);
        std::fs::write(&bin_path, &bin).unwrap();
        let mut doc: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        doc["buffers"][0]["byteLength"] = bin.len().into();
        doc["bufferViews"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!(
                {"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}
            ));
        doc["accessors"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({
                "bufferView": 1, "componentType": component, "normalized": component != 5126,
                "count": 3, "type": "VEC4"
            }));
        doc["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = 1.into();
        std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
        let scene = reyes_importers::gltf::read(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let Primitive::PolygonMesh {
            colors: Some(colors),
            ..
        } = &scene.objects[0].primitive
        else {
            panic!("{name}: no colours");
        };
        let alpha: Vec<f32> = colors.iter().map(|c| c.w).collect();
        assert!(
            close(alpha[0], 0.0) && close(alpha[1], half) && close(alpha[2], 1.0),
            "{name}: {alpha:?}"
        );
        assert!(close(colors[2].z, 1.0) && close(colors[2].x, 0.0), "{name}");
    }
}
