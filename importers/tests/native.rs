//! The native JSON reader: defaults, transforms, cameras, buffers, and errors that name the file
//! and the JSON path of what is wrong.

mod common;

use glam::{Mat4, Quat, Vec3};
use reyes_importers::scene::{
    AlphaMode, Channel, ColorSpace, ExrCompression, FilterKind, ImageSource, Light, MaterialModel,
    Options, Primitive, Projection, ShadingInterpolation, Wrap,
};
use reyes_importers::{defaults, load_scene, load_scene_str, ImportError};
use std::path::{Path, PathBuf};

const FILE: &str = "scenes/x.json";

fn load(json: &str) -> reyes_importers::scene::SceneDescription {
    load_scene_str(json, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"))
}

/// The error message, checked to begin with the file name.
fn err(json: &str) -> String {
    let e = load_scene_str(json, Path::new(FILE)).expect_err("should fail");
    let s = e.to_string();
    assert!(s.starts_with("scenes/x.json: "), "{s}");
    s
}

fn assert_has(message: &str, parts: &[&str]) {
    for p in parts {
        assert!(message.contains(p), "`{p}` not in: {message}");
    }
}

/// Checks that each `(text, location)` row, as the value of the scene's top-level `key`
/// between `open` and `close` (the members of an object, one element of an array), is an
/// error naming `location`.
fn assert_rejected(key: &str, [open, close]: [&str; 2], rows: &[(&str, &str)]) {
    for (text, location) in rows {
        let e = err(&format!(
            r#"{{"format": "reyes-scene/1", "{key}": {open}{text}{close}}}"#
        ));
        assert_has(&e, &[location]);
    }
}

/// A scene with one object whose primitive is `primitive` (JSON text).
fn with_primitive(primitive: &str) -> String {
    format!(r#"{{"format": "reyes-scene/1", "objects": [{{"primitive": {primitive}}}]}}"#)
}

const PATCH16: &str = "[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[0,1,0],[1,1,0],[2,1,0],[3,1,0],\
                       [0,2,0],[1,2,0],[2,2,0],[3,2,0],[0,3,0],[1,3,0],[2,3,0],[3,3,0]]";

#[test]
fn defaults_when_fields_are_absent() {
    let s = load(r#"{"format": "reyes-scene/1"}"#);
    assert_eq!(s.options, Options::default());
    assert_eq!(s.camera, defaults::default_camera());
    assert!(s.lights.is_empty() && s.materials.is_empty() && s.objects.is_empty());

    let s = load(
        r#"{"format": "reyes-scene/1", "options": {}, "camera": {},
            "materials": [{"name": "m", "type": "plastic"}, {"name": "g", "type": "metallic_roughness"}],
            "lights": [{"type": "spot", "position": [0,1,0], "direction": [0,-1,0]},
                       {"type": "distant", "direction": [0,-1,0]}],
            "objects": [{"primitive": {"type": "bilinear_patches", "points": [[0,0,0],[1,0,0],[0,1,0],[1,1,0]]}}]}"#,
    );
    assert_eq!(s.options, Options::default());
    assert_eq!(
        s.camera.projection,
        Projection::Perspective { yfov_deg: 40.0 }
    );
    assert_eq!((s.camera.near, s.camera.far), (0.01, 10000.0));
    assert_eq!(s.camera.camera_to_world[0].value, Mat4::IDENTITY);
    assert_eq!(s.camera.shutter, [0.0, 0.0]);
    assert_eq!(s.camera.fstop, None);
    assert_eq!(
        s.materials[0].model,
        MaterialModel::Plastic {
            color: Vec3::splat(0.8),
            specular_color: Vec3::ONE,
            kd: 0.5,
            ks: 0.5,
            roughness: 0.1
        }
    );
    assert_eq!(s.materials[0].opacity, Vec3::ONE);
    assert_eq!(
        s.materials[1].model,
        reyes_importers::scene::Material::default_surface().model
    );
    assert_eq!(
        s.lights[0],
        Light::Spot {
            position: Vec3::Y,
            direction: Vec3::NEG_Y,
            power_w: 100.0,
            outer_deg: 30.0,
            blend: 0.15,
            color: Vec3::ONE,
            radius: 0.0,
            shadows: true,
        }
    );
    assert!(matches!(s.lights[1], Light::Distant { irradiance, .. } if irradiance == 1.0));
    let o = &s.objects[0];
    assert_eq!(o.name, "object0");
    assert_eq!(o.material, None);
    assert_eq!(o.object_to_world.len(), 1);
    assert_eq!(o.object_to_world[0].time, 0.0);
    assert_eq!(o.object_to_world[0].value, Mat4::IDENTITY);
}

#[test]
fn a_spot_gives_its_blend_or_the_older_inner_angle() {
    let blend = |fields: &str| {
        let s = load(&format!(
            r#"{{"format": "reyes-scene/1", "lights": [{{"type": "spot", "position": [0,1,0],
                "direction": [0,-1,0], "outer_deg": 40{fields}}}]}}"#
        ));
        match s.lights[0] {
            Light::Spot { blend, .. } => blend,
            ref other => panic!("{other:?}"),
        }
    };
    assert_eq!(blend(r#", "blend": 0.3"#), 0.3);
    assert_eq!(blend(r#", "blend": 0"#), 0.0);
    // Blender's spot_blend = 1 − inner / outer.
    assert!((blend(r#", "inner_deg": 30"#) - 0.25).abs() < 1e-6);
    assert_eq!(blend(r#", "inner_deg": 40"#), 0.0);
    assert_eq!(blend(""), 0.15);
}

#[test]
fn options_are_read() {
    let s = load(
        r#"{"format": "reyes-scene/1", "options": {
            "resolution": [320, 200], "pixel_samples": 3, "shading_rate": 0.5, "bucket_size": 32,
            "max_grid_size": 512, "eye_split_limit": 6,
            "pixel_filter": {"type": "catmull-rom"}, "shading_interpolation": "constant",
            "background": [0.1, 0.2, 0.3], "seed": 7,
            "outputs": [{"path": "out/a.exr", "aovs": ["Z", "N"], "half_float": true},
                        {"path": "renders/../b.png"}]}}"#,
    );
    let o = &s.options;
    assert_eq!(o.resolution, [320, 200]);
    assert_eq!(o.pixel_samples, [3, 3]);
    assert_eq!(o.shading_rate, 0.5);
    assert_eq!(
        (o.bucket_size, o.max_grid_size, o.eye_split_limit),
        (32, 512, 6)
    );
    assert_eq!(o.pixel_filter.kind, FilterKind::CatmullRom);
    assert_eq!(o.pixel_filter.width, [4.0, 4.0]);
    assert_eq!(o.shading_interpolation, ShadingInterpolation::Constant);
    assert_eq!(o.background, [0.1, 0.2, 0.3]);
    assert_eq!(o.seed, 7);
    assert_eq!(o.outputs[0].path, PathBuf::from("scenes/out/a.exr"));
    assert_eq!(o.outputs[0].aovs, ["Z", "N"]);
    assert!(o.outputs[0].half_float);
    assert_eq!(o.outputs[0].compression, ExrCompression::Zip);
    assert_eq!(o.outputs[1].path, PathBuf::from("scenes/renders/../b.png"));
    assert!(!o.outputs[1].half_float);

    // OpenEXR's names for a flat EXR's compression; refused on a PNG and when unknown.
    let outputs = |entry: &str| {
        format!(r#"{{"format": "reyes-scene/1", "options": {{"outputs": [{entry}]}}}}"#)
    };
    for (name, want) in ExrCompression::ALL {
        let s = load(&outputs(&format!(
            r#"{{"path": "a.exr", "compression": "{name}"}}"#
        )));
        assert_eq!(s.options.outputs[0].compression, want);
    }
    let e = err(&outputs(r#"{"path": "a.exr", "compression": "piz"}"#));
    assert!(
        e.contains("outputs[0].compression") && e.contains("none, zips, zip"),
        "{e}"
    );
    let e = err(&outputs(r#"{"path": "a.png", "compression": "zip"}"#));
    assert!(e.contains("compression needs an .exr output"), "{e}");

    let s = load(
        r#"{"format": "reyes-scene/1", "options": {"pixel_samples": [2, 5],
            "pixel_filter": {"type": "box", "width": [1, 3]}}}"#,
    );
    assert_eq!(s.options.pixel_samples, [2, 5]);
    assert_eq!(s.options.pixel_filter.kind, FilterKind::Box);
    assert_eq!(s.options.pixel_filter.width, [1.0, 3.0]);
    let s = load(r#"{"format": "reyes-scene/1", "options": {"pixel_filter": {"width": 3}}}"#);
    assert_eq!(s.options.pixel_filter.kind, FilterKind::Gaussian);
    assert_eq!(s.options.pixel_filter.width, [3.0, 3.0]);
}

fn object_matrix(transform: &str) -> Mat4 {
    let s = load(&format!(
        r#"{{"format": "reyes-scene/1", "objects": [{{"transform": {transform},
            "primitive": {{"type": "bicubic_patches", "points": {PATCH16}}}}}]}}"#
    ));
    s.objects[0].object_to_world[0].value
}

#[test]
fn matrix_and_trs_give_the_same_transform() {
    let q = Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
    let want = Mat4::from_translation(Vec3::new(1.0, -2.0, 3.5))
        * Mat4::from_quat(q)
        * Mat4::from_scale(Vec3::new(2.0, 0.5, 1.5));
    let cols: Vec<String> = want.to_cols_array().iter().map(|v| v.to_string()).collect();
    let from_matrix = object_matrix(&format!(r#"{{"matrix": [{}]}}"#, cols.join(",")));
    assert_eq!(from_matrix, want);
    let from_trs = object_matrix(&format!(
        r#"{{"translation": [1, -2, 3.5], "rotation": [{}, {}, {}, {}], "scale": [2, 0.5, 1.5]}}"#,
        q.x, q.y, q.z, q.w
    ));
    assert!(from_trs.abs_diff_eq(want, 1e-5), "{from_trs} vs {want}");
    let from_axis_angle = object_matrix(&format!(
        r#"{{"translation": [1, -2, 3.5], "rotate_deg": {{"axis": [1, 2, 3], "angle": {}}},
            "scale": [2, 0.5, 1.5]}}"#,
        0.7f32.to_degrees()
    ));
    assert!(from_axis_angle.abs_diff_eq(want, 1e-5));
    // Column-major: the translation is in elements 12..15.
    let t = object_matrix(r#"{"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 5,6,7,1]}"#);
    assert_eq!(t.transform_point3(Vec3::ZERO), Vec3::new(5.0, 6.0, 7.0));
    // Rotations are applied before translation, scale first: T·R·S.
    let m = object_matrix(
        r#"{"translation": [10, 0, 0], "rotate_deg": {"axis": [0, 0, 1], "angle": 90}, "scale": [2, 1, 1]}"#,
    );
    assert!(m
        .transform_point3(Vec3::X)
        .abs_diff_eq(Vec3::new(10.0, 2.0, 0.0), 1e-5));
}

#[test]
fn transform_samples_are_read_in_order() {
    let s = load(&format!(
        r#"{{"format": "reyes-scene/1", "objects": [{{"transform_samples": [
            {{"time": 0, "translation": [0, 0, 0]}}, {{"time": 0.5, "translation": [1, 0, 0]}}],
            "primitive": {{"type": "bicubic_patches", "points": {PATCH16}}}}}]}}"#
    ));
    let t = &s.objects[0].object_to_world;
    assert_eq!(t.len(), 2);
    assert_eq!((t[0].time, t[1].time), (0.0, 0.5));
    assert_eq!(t[1].value.transform_point3(Vec3::ZERO), Vec3::X);
}

#[test]
fn look_at_puts_eye_at_origin_and_target_on_minus_z() {
    let s = load(
        r#"{"format": "reyes-scene/1", "camera": {"look_at":
            {"eye": [3, 4, 5], "target": [-1, 0.5, 2], "up": [0, 1, 0]}}}"#,
    );
    let to_cam = s.camera.camera_to_world[0].value.inverse();
    let eye = to_cam.transform_point3(Vec3::new(3.0, 4.0, 5.0));
    assert!(eye.length() < 1e-5, "{eye}");
    let target = to_cam.transform_point3(Vec3::new(-1.0, 0.5, 2.0));
    let d = (Vec3::new(3.0, 4.0, 5.0) - Vec3::new(-1.0, 0.5, 2.0)).length();
    assert!(
        target.abs_diff_eq(Vec3::new(0.0, 0.0, -d), 1e-4),
        "{target}"
    );
    // World up stays up in the image.
    assert!(to_cam.transform_vector3(Vec3::Y).y > 0.0);
    // A missing up means +Y.
    let s2 = load(
        r#"{"format": "reyes-scene/1", "camera": {"look_at": {"eye": [3, 4, 5], "target": [-1, 0.5, 2]}}}"#,
    );
    assert_eq!(s2.camera.camera_to_world, s.camera.camera_to_world);
}

#[test]
fn camera_lens_forms() {
    let s = load(
        r#"{"format": "reyes-scene/1", "camera": {"focal_length_mm": 50, "fstop": 2.8,
            "focus_distance": 3, "shutter": [0, 0.5], "near": 0.1, "far": 50}}"#,
    );
    let Projection::Perspective { yfov_deg } = s.camera.projection else {
        panic!()
    };
    assert!((yfov_deg - 2.0 * (12.0f32 / 50.0).atan().to_degrees()).abs() < 1e-4);
    assert_eq!(s.camera.focal_length_mm, Some(50.0));
    assert_eq!(s.camera.fstop, Some(2.8));
    assert_eq!(s.camera.focus_distance, Some(3.0));
    assert_eq!(s.camera.shutter, [0.0, 0.5]);
    assert_eq!((s.camera.near, s.camera.far), (0.1, 50.0));
    let s = load(
        r#"{"format": "reyes-scene/1", "camera": {"focal_length_mm": 35, "film_back_mm": [36, 20]}}"#,
    );
    let Projection::Perspective { yfov_deg } = s.camera.projection else {
        panic!()
    };
    assert!((yfov_deg - 2.0 * (10.0f32 / 35.0).atan().to_degrees()).abs() < 1e-4);
    let s = load(r#"{"format": "reyes-scene/1", "camera": {"type": "orthographic", "ymag": 2.5}}"#);
    assert_eq!(s.camera.projection, Projection::Orthographic { ymag: 2.5 });
}

#[test]
fn materials_resolve_by_name() {
    let s = load(&format!(
        r#"{{"format": "reyes-scene/1",
            "materials": [{{"name": "a", "type": "constant", "color": [1, 0, 0]}},
                          {{"name": "b", "type": "matte", "color": [0, 1, 0], "opacity": 0.5}}],
            "objects": [{{"material": "b", "primitive": {{"type": "bicubic_patches", "points": {PATCH16}}}}},
                        {{"material": "a", "primitive": {{"type": "bicubic_patches", "points": {PATCH16}}}}}]}}"#
    ));
    assert_eq!(s.objects[0].material, Some(1));
    assert_eq!(s.objects[1].material, Some(0));
    assert_eq!(s.materials[1].opacity, Vec3::splat(0.5));
    assert_eq!(
        s.materials[0].model,
        MaterialModel::Constant { color: Vec3::X }
    );
}

#[test]
fn material_textures_alpha_and_sides() {
    let s = load(
        r#"{"format": "reyes-scene/1", "materials": [
            {"name": "pbr", "type": "metallic_roughness", "double_sided": false,
             "alpha_mode": "mask", "alpha_cutoff": 0.3, "emissive": [1, 1, 1],
             "emissive_strength": 2,
             "base_color_texture": {"path": "tex/albedo.png", "wrap_s": "clamp",
                                    "wrap_t": "mirror", "offset": [0.5, 0], "rotation": 1.5,
                                    "scale": [2, 2], "uv_set": 1},
             "roughness_texture": {"path": "r.exr", "channel": "a", "color_space": "linear"},
             "normal_texture": {"path": "n.png"}, "normal_scale": 0.5,
             "occlusion_texture": {"path": "ao.png"}, "occlusion_strength": 0.25},
            {"name": "wood", "type": "matte", "color_texture": {"path": "wood.jpg"}}
        ]}"#,
    );
    let pbr = &s.materials[0];
    assert!(!pbr.double_sided);
    assert_eq!(pbr.alpha_mode, AlphaMode::Mask);
    assert_eq!(pbr.alpha_cutoff, 0.3);
    let MaterialModel::MetallicRoughness { emissive, .. } = pbr.model else {
        panic!()
    };
    assert_eq!(emissive, Vec3::splat(2.0));
    let t = pbr.textures.base_color.as_ref().unwrap();
    // Paths are relative to the scene file (here the working directory's "scene.json").
    assert!(matches!(&t.image, ImageSource::File(p) if p.ends_with("tex/albedo.png")));
    assert_eq!(t.wrap, [Wrap::Clamp, Wrap::Mirror]);
    assert_eq!(
        (t.offset, t.rotation, t.scale, t.uv_set),
        (glam::Vec2::new(0.5, 0.0), 1.5, glam::Vec2::splat(2.0), 1)
    );
    let r = pbr.textures.roughness.as_ref().unwrap();
    assert_eq!(
        (r.channel, r.color_space),
        (Some(Channel::A), Some(ColorSpace::Linear))
    );
    assert_eq!(pbr.textures.normal_scale, 0.5);
    assert_eq!(pbr.textures.occlusion_strength, 0.25);
    assert!(s.materials[1].textures.base_color.is_some());
    assert!(s.materials[1].double_sided);
    assert_eq!(s.materials[1].alpha_mode, AlphaMode::Opaque);

    let e = err(r#"{"format": "reyes-scene/1", "materials": [
            {"name": "c", "type": "constant", "color_texture": {"path": "x.png"}}]}"#);
    assert_has(
        &e,
        &[
            "materials[0].color_texture",
            "not a field of a constant material",
        ],
    );
    let e = err(r#"{"format": "reyes-scene/1", "materials": [
            {"name": "m", "type": "matte", "color_texture": {"path": "x.png", "wrap": "clamp"}}]}"#);
    assert_has(&e, &["materials[0].color_texture", "wrap"]);
    let e = err(r#"{"format": "reyes-scene/1", "materials": [
            {"name": "m", "type": "matte", "color_texture": {"path": ""}}]}"#);
    assert_has(
        &e,
        &["materials[0].color_texture.path", "must not be empty"],
    );
    let e = err(r#"{"format": "reyes-scene/1", "materials": [
            {"name": "m", "type": "matte", "alpha_cutoff": 2}]}"#);
    assert_has(&e, &["materials[0].alpha_cutoff", "between 0 and 1"]);
}

#[test]
fn polygon_mesh_colours_and_indexed_st() {
    let s = load(&with_primitive(
        r#"{"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]],
            "face_vertex_counts": [4], "face_vertex_indices": [0,1,2,3],
            "colors": [[1,0,0],[0,1,0],[0,0,1,0.25],[1,1,1]],
            "st": [[0,0],[1,1]], "st_indices": [0,1,1,0]}"#,
    ));
    let Primitive::PolygonMesh {
        colors, st_indices, ..
    } = &s.objects[0].primitive
    else {
        panic!()
    };
    // RGB gets alpha 1; RGBA keeps its alpha.
    let colors = colors.as_ref().unwrap();
    assert_eq!(colors[1], glam::Vec4::new(0.0, 1.0, 0.0, 1.0));
    assert_eq!(colors[2], glam::Vec4::new(0.0, 0.0, 1.0, 0.25));
    assert_eq!(st_indices.as_deref(), Some(&[0, 1, 1, 0][..]));
    // Face-varying st without indices: one per face-vertex.
    load(&with_primitive(
        r#"{"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0]],
            "face_vertex_counts": [3, 3], "face_vertex_indices": [0,1,2, 0,2,1],
            "st": [[0,0],[1,0],[1,1],[0,0],[1,1],[1,0]]}"#,
    ));
    let e = err(&with_primitive(
        r#"{"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0]],
            "face_vertex_counts": [3], "face_vertex_indices": [0,1,2],
            "st": [[0,0]], "st_indices": [0,0,1]}"#,
    ));
    assert_has(&e, &["objects[0].primitive.st_indices[2]", "out of range"]);
    let e = err(&with_primitive(
        r#"{"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0]],
            "face_vertex_counts": [3], "face_vertex_indices": [0,1,2],
            "colors": [[0,0,0]]}"#,
    ));
    assert_has(&e, &["objects[0].primitive.colors", "one colour per point"]);
    let e = err(&with_primitive(
        r#"{"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0]],
            "face_vertex_counts": [3], "face_vertex_indices": [0,1,2],
            "colors": [[0,0,0],[0,0],[1,1,1]]}"#,
    ));
    assert_has(
        &e,
        &[
            "objects[0].primitive.colors[1]",
            "3 (RGB) or 4 (RGBA)",
            "not 2",
        ],
    );
    let e = err(&with_primitive(
        r#"{"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0]],
            "face_vertex_counts": [3], "face_vertex_indices": [0,1,2],
            "colors": [[0,0,0],[1,1,1,1.5],[1,1,1]]}"#,
    ));
    assert_has(
        &e,
        &["objects[0].primitive.colors[1]", "alpha of at most 1"],
    );
}

#[test]
fn colours_in_buffers_are_rgb_or_rgba_as_the_reference_says() {
    let bytes = f32_bytes(&[0.5, 0.25, 1.0, 0.75, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    let scene = |colors: &str| {
        let json = with_primitive(&format!(
            r#"{{"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0]],
                "face_vertex_counts": [3], "face_vertex_indices": [0,1,2],
                "colors": {colors}}}"#
        ));
        load_with_buffer(&json, &bytes).1
    };
    let colors_of = |s: reyes_importers::scene::SceneDescription| match &s.objects[0].primitive {
        Primitive::PolygonMesh { colors, .. } => colors.clone().unwrap(),
        _ => panic!("not a polygon mesh"),
    };
    let rgba = colors_of(scene(r#"{"buffer": "buf.bin", "count": 3, "components": 4}"#).unwrap());
    assert_eq!(rgba[0], glam::Vec4::new(0.5, 0.25, 1.0, 0.75));
    assert_eq!(rgba[2], glam::Vec4::new(0.0, 0.0, 0.0, 1.0));
    // Without `components` a buffer holds RGB: the same bytes read three at a time.
    let rgb = colors_of(scene(r#"{"buffer": "buf.bin", "count": 3}"#).unwrap());
    assert_eq!(rgb[1], glam::Vec4::new(0.75, 1.0, 1.0, 1.0));
    let e = scene(r#"{"buffer": "buf.bin", "count": 3, "components": 2}"#)
        .unwrap_err()
        .to_string();
    assert_has(&e, &["colors.components", "2 components"]);
    // Only colours have another layout.
    let json = with_primitive(
        r#"{"type": "polygon_mesh",
            "points": {"buffer": "buf.bin", "count": 1, "components": 4},
            "face_vertex_counts": [3], "face_vertex_indices": [0,1,2]}"#,
    );
    let e = load_with_buffer(&json, &bytes).1.unwrap_err().to_string();
    assert_has(&e, &["points.components", "not a layout"]);
}

#[test]
fn polygon_mesh_and_patch_mesh() {
    let s = load(&with_primitive(
        r#"{"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]],
            "face_vertex_counts": [3, 3], "face_vertex_indices": [0,1,2, 0,2,3],
            "normals": [[0,0,1],[0,0,1],[0,0,1],[0,0,1]], "st": [[0,0],[1,0],[1,1],[0,1]]}"#,
    ));
    let Primitive::PolygonMesh {
        face_vertex_indices,
        st,
        ..
    } = &s.objects[0].primitive
    else {
        panic!()
    };
    assert_eq!(face_vertex_indices, &[0, 1, 2, 0, 2, 3]);
    assert_eq!(st.as_ref().unwrap()[2], [1.0, 1.0]);
    let pts: Vec<String> = (0..20).map(|i| format!("[{i},0,0]")).collect();
    let s = load(&with_primitive(&format!(
        r#"{{"type": "bicubic_patch_mesh", "u_basis": "catmull-rom", "v_basis": "bezier",
            "nu": 5, "nv": 4, "u_wrap": true, "points": [{}]}}"#,
        pts.join(",")
    )));
    assert!(matches!(
        s.objects[0].primitive,
        Primitive::BicubicPatchMesh {
            u_basis: reyes_importers::scene::Basis::CatmullRom,
            v_basis: reyes_importers::scene::Basis::Bezier,
            nu: 5,
            nv: 4,
            u_wrap: true,
            v_wrap: false,
            ..
        }
    ));
}

// ------------------------------------------------------------------------------------------
// Buffers
// ------------------------------------------------------------------------------------------

fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// Writes `scene.json` and `buf.bin` into a fresh folder and loads the scene through
/// `load_scene`.
fn load_with_buffer(
    json: &str,
    buffer: &[u8],
) -> (
    tempfile::TempDir,
    Result<reyes_importers::scene::SceneDescription, ImportError>,
) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("buf.bin"), buffer).unwrap();
    let path = dir.path().join("scene.json");
    std::fs::write(&path, json).unwrap();
    let r = load_scene(&path);
    (dir, r)
}

#[test]
fn buffers_are_read_and_shared() {
    let mut bytes = f32_bytes(&(0..48).map(|i| i as f32).collect::<Vec<_>>());
    bytes.extend([0, 1, 2, 3, 4, 5, 6, 7]); // 8 padding bytes
    bytes.extend([0u32, 1, 2, 0, 2, 3].iter().flat_map(|v| v.to_le_bytes()));
    let json = r#"{"format": "reyes-scene/1", "objects": [
        {"primitive": {"type": "bicubic_patches", "points": {"buffer": "buf.bin", "count": 16}}},
        {"primitive": {"type": "polygon_mesh",
            "points": {"buffer": "buf.bin", "byte_offset": 12, "count": 4},
            "face_vertex_counts": [3, 3],
            "face_vertex_indices": {"buffer": "buf.bin", "byte_offset": 200, "count": 6},
            "st": {"buffer": "buf.bin", "byte_offset": 0, "count": 4}}}]}"#;
    let (_dir, r) = load_with_buffer(json, &bytes);
    let s = r.unwrap();
    let Primitive::BicubicPatches { points, .. } = &s.objects[0].primitive else {
        panic!()
    };
    assert_eq!(points.len(), 16);
    assert_eq!(points[15], Vec3::new(45.0, 46.0, 47.0));
    let Primitive::PolygonMesh {
        points,
        face_vertex_indices,
        st,
        ..
    } = &s.objects[1].primitive
    else {
        panic!()
    };
    assert_eq!(points[0], Vec3::new(3.0, 4.0, 5.0));
    assert_eq!(face_vertex_indices, &[0, 1, 2, 0, 2, 3]);
    assert_eq!(st.as_ref().unwrap()[1], [2.0, 3.0]);
}

fn buffer_err(points: &str, bytes: &[u8]) -> String {
    let json = format!(
        r#"{{"format": "reyes-scene/1", "objects": [{{"primitive": {{"type": "bicubic_patches", "points": {points}}}}}]}}"#
    );
    let (dir, r) = load_with_buffer(&json, bytes);
    let s = r.expect_err("should fail").to_string();
    let file = dir.path().join("scene.json");
    assert!(s.starts_with(&format!("{}: ", file.display())), "{s}");
    s
}

#[test]
fn nan_in_a_buffer_is_an_error_at_its_element() {
    let mut values = vec![1.0f32; 48];
    values[7] = f32::NAN; // element 2, y
    let e = buffer_err(r#"{"buffer": "buf.bin", "count": 16}"#, &f32_bytes(&values));
    assert_has(
        &e,
        &["objects[0].primitive.points[2]: ", "not finite", "buf.bin"],
    );
    values[7] = f32::INFINITY;
    let e = buffer_err(r#"{"buffer": "buf.bin", "count": 16}"#, &f32_bytes(&values));
    assert_has(&e, &["objects[0].primitive.points[2]: ", "not finite"]);
}

#[test]
fn buffer_too_short() {
    let e = buffer_err(
        r#"{"buffer": "buf.bin", "count": 16}"#,
        &f32_bytes(&[0.0; 47]),
    );
    assert_has(
        &e,
        &[
            "objects[0].primitive.points.count: ",
            "does not fit",
            "188 bytes",
        ],
    );
}

#[test]
fn byte_offset_past_the_end() {
    let e = buffer_err(
        r#"{"buffer": "buf.bin", "byte_offset": 1000, "count": 1}"#,
        &f32_bytes(&[0.0; 48]),
    );
    assert_has(
        &e,
        &["objects[0].primitive.points.byte_offset: ", "past the end"],
    );
}

#[test]
fn huge_count_is_refused_without_allocating() {
    for count in [
        "18446744073709551615",
        "4611686018427387904",
        "1000000000000",
    ] {
        let e = buffer_err(
            &format!(r#"{{"buffer": "buf.bin", "byte_offset": 8, "count": {count}}}"#),
            &f32_bytes(&[0.0; 48]),
        );
        assert_has(&e, &["objects[0].primitive.points.count: ", "does not fit"]);
    }
}

#[test]
fn missing_buffer_file_is_an_io_error_naming_it() {
    let json = r#"{"format": "reyes-scene/1", "objects": [{"primitive": {"type": "bicubic_patches",
        "points": {"buffer": "nope.bin", "count": 16}}}]}"#;
    let (_dir, r) = load_with_buffer(json, &[]);
    let e = r.unwrap_err();
    assert!(matches!(e, ImportError::Io { .. }));
    assert!(e.to_string().contains("nope.bin"), "{e}");
}

#[test]
fn buffer_reference_fields_are_checked() {
    let e = err(&with_primitive(
        r#"{"type": "bicubic_patches", "points": {"buffer": "b.bin", "count": 1, "offset": 3}}"#,
    ));
    assert_has(
        &e,
        &["objects[0].primitive.points", "unknown field `offset`"],
    );
    let e = err(&with_primitive(
        r#"{"type": "bicubic_patches", "points": {"buffer": "b.bin"}}"#,
    ));
    assert_has(
        &e,
        &["objects[0].primitive.points", "missing field `count`"],
    );
    let e = err(&with_primitive(
        r#"{"type": "bicubic_patches", "points": {"buffer": "b.bin", "count": -1}}"#,
    ));
    assert_has(
        &e,
        &["objects[0].primitive.points.count: ", "invalid value"],
    );
}

// ------------------------------------------------------------------------------------------
// Malformed input
// ------------------------------------------------------------------------------------------

#[test]
fn truncated_json() {
    let e = err(r#"{"format": "reyes-scene/1", "objects": [{"primitive": {"type": "bicub"#);
    assert_has(&e, &["EOF", "line 1"]);
    let e = err("");
    assert_has(&e, &["EOF"]);
    let e = err(r#"{"format": "reyes-scene/1"} {}"#);
    assert_has(&e, &["top level: ", "trailing characters", "line 1 column"]);
}

#[test]
fn wrong_or_missing_format() {
    let e = err(r#"{"format": "reyes-scene/2", "newer_field": 1}"#);
    assert_has(
        &e,
        &[
            "scenes/x.json: format: ",
            "expected \"reyes-scene/1\"",
            "reyes-scene/2",
        ],
    );
    let e = err(r#"{"objects": []}"#);
    assert_has(&e, &["format: ", "missing field `format`"]);
    let e = err(r#"{"format": 1}"#);
    assert_has(&e, &["format: ", "found 1"]);
}

#[test]
fn unknown_fields_are_named_with_their_path() {
    let e = err(r#"{"format": "reyes-scene/1", "colour": 1}"#);
    assert_has(&e, &["unknown field `colour`"]);
    let e = err(r#"{"format": "reyes-scene/1", "options": {"resolutoin": [1, 1]}}"#);
    assert_has(&e, &["options", "unknown field `resolutoin`"]);
    let e = err(&with_primitive(&format!(
        r#"{{"type": "bicubic_patches", "points": {PATCH16}, "colour": [1, 0, 0]}}"#
    )));
    assert_has(&e, &["objects[0].primitive", "unknown field `colour`"]);
    let e = err(
        r#"{"format": "reyes-scene/1", "camera": {"look_at": {"eye": [0,0,0], "target": [0,0,-1], "upp": [0,1,0]}}}"#,
    );
    assert_has(&e, &["camera.look_at", "unknown field `upp`"]);
    // A field of another primitive type.
    let e = err(&with_primitive(&format!(
        r#"{{"type": "bicubic_patches", "points": {PATCH16}, "nu": 4}}"#
    )));
    assert_has(
        &e,
        &[
            "objects[0].primitive.nu: ",
            "not a field of a bicubic_patches primitive",
        ],
    );
    let e = err(
        r#"{"format": "reyes-scene/1", "lights": [{"type": "point", "position": [0,0,0], "irradiance": 2}]}"#,
    );
    assert_has(
        &e,
        &["lights[0].irradiance: ", "not a field of a point light"],
    );
    let e = err(
        r#"{"format": "reyes-scene/1", "materials": [{"name": "m", "type": "matte", "metallic": 1}]}"#,
    );
    assert_has(
        &e,
        &["materials[0].metallic: ", "not a field of a matte material"],
    );
}

#[test]
fn wrong_types_are_named_with_their_path() {
    let e = err(&with_primitive(
        r#"{"type": "bicubic_patches", "points": [[0,0,0],[1,0,0],[2,0,0],[3,0,0],[0,1,0],"a"]}"#,
    ));
    assert_has(
        &e,
        &[
            "objects[0].primitive.points[5]: ",
            "invalid type: string \"a\"",
        ],
    );
    let e = err(&with_primitive(
        r#"{"type": "bicubic_patches", "points": [[0,0,0],[1,0]]}"#,
    ));
    assert_has(
        &e,
        &["objects[0].primitive.points[1]: ", "invalid length 2"],
    );
    let e = err(&with_primitive(
        r#"{"type": "bicubic_patches", "points": 3}"#,
    ));
    assert_has(
        &e,
        &["objects[0].primitive.points: ", "invalid type: integer `3`"],
    );
    let e = err(r#"{"format": "reyes-scene/1", "options": {"resolution": [640, "480"]}}"#);
    assert_has(&e, &["options.resolution[1]: ", "invalid type"]);
    let e = err(r#"{"format": "reyes-scene/1", "options": {"pixel_samples": 2.5}}"#);
    assert_has(&e, &["options.pixel_samples: ", "invalid type"]);
    let e = err(r#"{"format": "reyes-scene/1", "options": {"pixel_filter": {"type": "lanczos"}}}"#);
    assert_has(
        &e,
        &["options.pixel_filter.type: ", "unknown variant `lanczos`"],
    );
    let e = err(&with_primitive(r#"{"type": "nurbs"}"#));
    assert_has(
        &e,
        &["objects[0].primitive.type: ", "unknown variant `nurbs`"],
    );
    let e = err(&with_primitive(&format!(
        r#"{{"type": "bicubic_patches", "basis": "bspline", "points": {PATCH16}}}"#
    )));
    assert_has(
        &e,
        &["objects[0].primitive.basis: ", "unknown variant `bspline`"],
    );
    let e = err(r#"{"format": "reyes-scene/1", "camera": {"near": 1e39}}"#);
    assert_has(&e, &["camera.near: ", "not finite"]);
    let e = err(
        r#"{"format": "reyes-scene/1", "objects": [{"transform": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1e300,1]}, "primitive": {"type": "patch_file", "path": "x.bpt"}}]}"#,
    );
    assert_has(&e, &["objects[0].transform.matrix[14]: ", "not finite"]);
}

#[test]
fn missing_required_fields() {
    let e = err(r#"{"format": "reyes-scene/1", "objects": [{"name": "a"}]}"#);
    assert_has(&e, &["objects[0]", "missing field `primitive`"]);
    let e = err(r#"{"format": "reyes-scene/1", "objects": [{"primitive": {"points": []}}]}"#);
    assert_has(&e, &["objects[0].primitive", "missing field `type`"]);
    let e = err(&with_primitive(r#"{"type": "bicubic_patches"}"#));
    assert_has(&e, &["objects[0].primitive: ", "missing field `points`"]);
    let e = err(&with_primitive(&format!(
        r#"{{"type": "bicubic_patch_mesh", "nu": 4, "points": {PATCH16}}}"#
    )));
    assert_has(&e, &["objects[0].primitive: ", "missing field `nv`"]);
    let e = err(r#"{"format": "reyes-scene/1", "lights": [{"type": "point"}]}"#);
    assert_has(&e, &["lights[0]: ", "missing field `position`"]);
    let e = err(r#"{"format": "reyes-scene/1", "materials": [{"type": "matte"}]}"#);
    assert_has(&e, &["materials[0]", "missing field `name`"]);
}

#[test]
fn geometry_is_validated() {
    let cases: &[(&str, &[&str])] = &[
        (
            r#"{"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0]],
            "face_vertex_counts": [3, 3], "face_vertex_indices": [0,1,2, 0,2,9]}"#,
            &[
                "objects[0].primitive.face_vertex_indices[5]: ",
                "vertex index 9 is out of range",
            ],
        ),
        (
            r#"{"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0]],
            "face_vertex_counts": [3, 2], "face_vertex_indices": [0,1,2, 0,2]}"#,
            &["objects[0].primitive.face_vertex_counts[1]: ", "at least 3"],
        ),
        (
            r#"{"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0]],
            "face_vertex_counts": [3], "face_vertex_indices": [0,1,2,0]}"#,
            &[
                "objects[0].primitive.face_vertex_indices: ",
                "add up to 3 but there are 4",
            ],
        ),
        (
            r#"{"type": "polygon_mesh", "points": [[0,0,0],[1,0,0],[1,1,0]],
            "face_vertex_counts": [3], "face_vertex_indices": [0,1,2], "st": [[0,0]]}"#,
            &["objects[0].primitive.st: ", "one st pair per point"],
        ),
        (
            r#"{"type": "bicubic_patches", "points": [[0,0,0],[1,0,0]]}"#,
            &["objects[0].primitive.points: ", "multiple of 16"],
        ),
        (
            r#"{"type": "bilinear_patches", "points": [[0,0,0],[1,0,0],[0,1,0]]}"#,
            &["objects[0].primitive.points: ", "multiple of 4"],
        ),
        (
            &format!(
                r#"{{"type": "bicubic_patch_mesh", "basis": "bezier", "nu": 5, "nv": 4, "points": {PATCH16}}}"#
            ),
            &["objects[0].primitive.nu: ", "4 + k·3"],
        ),
        (
            &format!(
                r#"{{"type": "bicubic_patch_mesh", "basis": "hermite", "nu": 4, "nv": 3, "v_wrap": true, "points": {PATCH16}}}"#
            ),
            &["objects[0].primitive.nv: ", "multiple of 2"],
        ),
        (
            &format!(
                r#"{{"type": "bicubic_patch_mesh", "basis": "b-spline", "nu": 4, "nv": 5, "points": {PATCH16}}}"#
            ),
            &[
                "objects[0].primitive.points: ",
                "4 × 5 mesh needs 20 points, got 16",
            ],
        ),
        (
            &format!(
                r#"{{"type": "bicubic_patches", "basis": "bezier", "u_basis": "power", "points": {PATCH16}}}"#
            ),
            &["objects[0].primitive: ", "either `basis` or"],
        ),
    ];
    for (primitive, parts) in cases {
        let e = err(&with_primitive(primitive));
        assert_has(&e, parts);
    }
}

#[test]
fn references_and_transforms_are_validated() {
    let cases: &[(&str, &[&str])] = &[
        (
            &format!(
                r#"{{"format": "reyes-scene/1", "materials": [{{"name": "red", "type": "matte"}}],
            "objects": [{{"material": "blue", "primitive": {{"type": "bicubic_patches", "points": {PATCH16}}}}}]}}"#
            ),
            &["objects[0].material: ", "unknown material `blue`", "red"],
        ),
        (
            r#"{"format": "reyes-scene/1", "materials": [{"name": "a", "type": "matte"}, {"name": "a", "type": "constant"}]}"#,
            &["materials[1].name: ", "already defined"],
        ),
        (
            &format!(
                r#"{{"format": "reyes-scene/1", "objects": [{{"transform": {{"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "scale": [1,1,1]}},
            "primitive": {{"type": "bicubic_patches", "points": {PATCH16}}}}}]}}"#
            ),
            &["objects[0].transform: ", "not both"],
        ),
        (
            &format!(
                r#"{{"format": "reyes-scene/1", "objects": [{{"transform": {{"rotation": [0, 0, 0, 2]}},
            "primitive": {{"type": "bicubic_patches", "points": {PATCH16}}}}}]}}"#
            ),
            &["objects[0].transform.rotation: ", "length 1"],
        ),
        (
            &format!(
                r#"{{"format": "reyes-scene/1", "objects": [{{"transform": {{"scale": [1, 0, 1]}},
            "primitive": {{"type": "bicubic_patches", "points": {PATCH16}}}}}]}}"#
            ),
            &["objects[0].transform: ", "singular"],
        ),
        (
            &format!(
                r#"{{"format": "reyes-scene/1", "objects": [{{"transform_samples": [{{"time": 1}}, {{"time": 0.5}}],
            "primitive": {{"type": "bicubic_patches", "points": {PATCH16}}}}}]}}"#
            ),
            &["objects[0].transform_samples[1].time: ", "must increase"],
        ),
        (
            &format!(
                r#"{{"format": "reyes-scene/1", "objects": [{{"transform_samples": [{{"translation": [1,0,0]}}],
            "primitive": {{"type": "bicubic_patches", "points": {PATCH16}}}}}]}}"#
            ),
            &["objects[0].transform_samples[0]: ", "missing field `time`"],
        ),
        (
            &format!(
                r#"{{"format": "reyes-scene/1", "objects": [{{"transform_samples": [],
            "primitive": {{"type": "bicubic_patches", "points": {PATCH16}}}}}]}}"#
            ),
            &["objects[0].transform_samples: ", "at least one"],
        ),
        (
            r#"{"format": "reyes-scene/1", "camera": {"look_at": {"eye": [1,1,1], "target": [1,1,1]}}}"#,
            &["camera.look_at.target: ", "must differ"],
        ),
        (
            r#"{"format": "reyes-scene/1", "camera": {"look_at": {"eye": [0,0,0], "target": [0,5,0]}}}"#,
            &["camera.look_at.up: ", "parallel"],
        ),
        (
            r#"{"format": "reyes-scene/1", "camera": {"look_at": {"eye": [0,0,0], "target": [0,0,-1]}, "transform": {}}}"#,
            &["camera: ", "look_at"],
        ),
    ];
    for (json, parts) in cases {
        let e = err(json);
        assert_has(&e, parts);
    }
}

#[test]
fn option_ranges_are_checked() {
    let cases: &[(&str, &str)] = &[
        (r#""resolution": [0, 480]"#, "options.resolution: "),
        (r#""resolution": [640, 40000]"#, "options.resolution: "),
        (r#""pixel_samples": 0"#, "options.pixel_samples: "),
        (r#""pixel_samples": [4, 65]"#, "options.pixel_samples: "),
        (r#""shading_rate": 0"#, "options.shading_rate: "),
        (r#""shading_rate": -1"#, "options.shading_rate: "),
        (r#""motion_factor": -1"#, "options.motion_factor: "),
        (r#""time_intervals": 12"#, "options.time_intervals: "),
        (r#""bucket_size": 0"#, "options.bucket_size: "),
        (r#""bucket_size": 5000"#, "options.bucket_size: "),
        (r#""max_grid_size": 0"#, "options.max_grid_size: "),
        (r#""max_grid_size": 70000"#, "options.max_grid_size: "),
        (r#""eye_split_limit": 1000"#, "options.eye_split_limit: "),
        (
            r#""pixel_filter": {"width": 0}"#,
            "options.pixel_filter.width: ",
        ),
        (
            r#""pixel_filter": {"width": [2, -1]}"#,
            "options.pixel_filter.width: ",
        ),
        (r#""background": [0, -1, 0]"#, "options.background: "),
        (
            r#""outputs": [{"path": "a.tif"}]"#,
            "options.outputs[0].path: ",
        ),
        // A scene writes only inside its own folder.
        (
            r#""outputs": [{"path": "/abs/b.png"}]"#,
            "options.outputs[0].path: `/abs/b.png` is outside the scene's folder",
        ),
        (
            r#""outputs": [{"path": "../b.png"}]"#,
            "options.outputs[0].path: `../b.png` is outside the scene's folder",
        ),
        (
            r#""outputs": [{"path": "a.exr", "aovs": ["Z", "Cs"]}]"#,
            "options.outputs[0].aovs[1]: ",
        ),
        (
            r#""outputs": [{"path": "a.png", "aovs": ["Z"]}]"#,
            "options.outputs[0].aovs[0]: ",
        ),
    ];
    assert_rejected("options", ["{", "}"], cases);
}

#[test]
fn camera_and_light_ranges_are_checked() {
    let cases: &[(&str, &str)] = &[
        (r#""near": 0"#, "camera.near: "),
        (r#""near": -1"#, "camera.near: "),
        (r#""near": 5, "far": 5"#, "camera.far: "),
        (r#""yfov_deg": 180"#, "camera.yfov_deg: "),
        (r#""yfov_deg": 0"#, "camera.yfov_deg: "),
        (r#""yfov_deg": 40, "focal_length_mm": 50"#, "camera: "),
        (r#""focal_length_mm": 0"#, "camera.focal_length_mm: "),
        (r#""film_back_mm": [36, 24]"#, "camera.film_back_mm: "),
        (
            r#""type": "orthographic", "yfov_deg": 30"#,
            "camera.yfov_deg: ",
        ),
        (r#""type": "orthographic", "ymag": 0"#, "camera.ymag: "),
        (r#""ymag": 2"#, "camera.ymag: "),
        (r#""fstop": 0"#, "camera.fstop: "),
        (r#""focus_distance": -2"#, "camera.focus_distance: "),
        (r#""shutter": [1, 0]"#, "camera.shutter: "),
    ];
    assert_rejected("camera", ["{", "}"], cases);
    let lights: &[(&str, &str)] = &[
        (
            r#"{"type": "point", "position": [0,0,0], "power_w": -1}"#,
            "lights[0].power_w: ",
        ),
        (
            r#"{"type": "point", "position": [0,0,0], "color": [1,-1,1]}"#,
            "lights[0].color: ",
        ),
        (
            r#"{"type": "distant", "direction": [0,0,0]}"#,
            "lights[0].direction: ",
        ),
        (r#"{"type": "distant"}"#, "lights[0]: "),
        (
            r#"{"type": "distant", "direction": [0,-1,0], "irradiance": -3}"#,
            "lights[0].irradiance: ",
        ),
        (
            r#"{"type": "spot", "position": [0,0,0], "direction": [0,-1,0], "outer_deg": 100}"#,
            "lights[0].outer_deg: ",
        ),
        (
            r#"{"type": "spot", "position": [0,0,0], "direction": [0,-1,0], "outer_deg": 20, "inner_deg": 25}"#,
            "lights[0].inner_deg: ",
        ),
        (
            r#"{"type": "spot", "position": [0,0,0], "direction": [0,-1,0], "blend": 1.5}"#,
            "lights[0].blend: ",
        ),
        (
            r#"{"type": "spot", "position": [0,0,0], "direction": [0,-1,0], "blend": 0.2, "inner_deg": 10}"#,
            "lights[0].inner_deg: ",
        ),
        (
            r#"{"type": "point", "position": [0,0,0], "radius": -0.1}"#,
            "lights[0].radius: ",
        ),
        (r#"{"type": "sphere"}"#, "lights[0]: "),
        (r#"{"type": "rect", "width": 0}"#, "lights[0].width: "),
        (r#"{"type": "rect", "radius": 1}"#, "lights[0].radius: "),
        (r#"{"type": "disk", "radius": 0}"#, "lights[0].radius: "),
        (
            r#"{"type": "dome", "strength": -1}"#,
            "lights[0].strength: ",
        ),
        (r#"{"type": "dome", "texture": ""}"#, "lights[0].texture: "),
        (
            r#"{"type": "dome", "position": [0,0,0]}"#,
            "lights[0].position: ",
        ),
        (
            r#"{"type": "distant", "direction": [0,-1,0], "shadows": 1}"#,
            "lights[0].shadows",
        ),
    ];
    assert_rejected("lights", ["[", "]"], lights);
    let materials: &[(&str, &str)] = &[
        (
            r#"{"name": "m", "type": "metallic_roughness", "metallic": 2}"#,
            "materials[0].metallic: ",
        ),
        (
            r#"{"name": "m", "type": "plastic", "roughness": 0}"#,
            "materials[0].roughness: ",
        ),
        (
            r#"{"name": "m", "type": "plastic", "kd": -0.5}"#,
            "materials[0].kd: ",
        ),
        (
            r#"{"name": "m", "type": "matte", "opacity": 1.5}"#,
            "materials[0].opacity: ",
        ),
        (
            r#"{"name": "m", "type": "matte", "opacity": [1, 1]}"#,
            "materials[0].opacity: ",
        ),
        (r#"{"name": "", "type": "matte"}"#, "materials[0].name: "),
    ];
    assert_rejected("materials", ["[", "]"], materials);
}

#[test]
fn patch_file_primitive_reads_bpt_and_teaset_relative_to_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let mut bpt = "1\n3 3\n".to_string();
    let mut teaset = "1\n".to_string();
    teaset += &(1..=16)
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(",");
    teaset += "\n16\n";
    for i in 0..16 {
        bpt += &format!("{} {} 0.25\n", i % 4, i / 4);
        teaset += &format!("{},{},0.25\n", i % 4, i / 4);
    }
    std::fs::create_dir(dir.path().join("geo")).unwrap();
    std::fs::write(dir.path().join("geo/p.bpt"), &bpt).unwrap();
    std::fs::write(dir.path().join("geo/p"), &teaset).unwrap();
    let scene = dir.path().join("s.json");
    std::fs::write(
        &scene,
        r#"{"format": "reyes-scene/1", "objects": [
            {"primitive": {"type": "patch_file", "path": "geo/p.bpt"}},
            {"primitive": {"type": "patch_file", "path": "geo/p"}}]}"#,
    )
    .unwrap();
    let s = load_scene(&scene).unwrap();
    assert_eq!(s.objects[0].primitive, s.objects[1].primitive);
    let Primitive::BicubicPatches { points, .. } = &s.objects[0].primitive else {
        panic!()
    };
    assert_eq!(points[6], Vec3::new(2.0, 1.0, 0.25));
    // The object transform is the file's; no axis change is applied to patch_file geometry.
    assert_eq!(s.objects[0].object_to_world[0].value, Mat4::IDENTITY);

    // An error inside the patch file names that file and line.
    std::fs::write(dir.path().join("geo/p.bpt"), bpt.replace("3 3", "2 3")).unwrap();
    let e = load_scene(&scene).unwrap_err().to_string();
    assert_has(&e, &["p.bpt: line 2: ", "degrees 2 3"]);
    std::fs::write(
        &scene,
        r#"{"format": "reyes-scene/1", "objects": [{"primitive": {"type": "patch_file", "path": "missing.bpt"}}]}"#,
    )
    .unwrap();
    let e = load_scene(&scene).unwrap_err();
    assert!(matches!(e, ImportError::Io { .. }));
    assert!(e.to_string().contains("missing.bpt"));
}

/// Every prefix of every bundled scene, and copies with single bytes changed, give an error or
/// a scene, never a panic.
#[test]
fn mangled_scenes_never_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    for name in [
        "teapot.json",
        "teacup.json",
        "cornell-box.json",
        "shapes.json",
    ] {
        let path = root.join(name);
        let text = std::fs::read_to_string(&path).unwrap();
        for cut in (0..text.len()).step_by(13) {
            if text.is_char_boundary(cut) {
                assert!(load_scene_str(&text[..cut], &path).is_err());
            }
        }
        let bytes = text.as_bytes();
        for (i, replacement) in (0..bytes.len())
            .step_by(7)
            .zip([b'0', b'-', b'"', b'[', b'}', b'9', b'e'].iter().cycle())
        {
            let mut m = bytes.to_vec();
            m[i] = *replacement;
            if let Ok(s) = std::str::from_utf8(&m) {
                let _ = load_scene_str(s, &path);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// `include`: asset files placed by a native scene
// ---------------------------------------------------------------------------------------------

/// The Khronos Box sample as a glTF binary, by absolute path.
fn box_glb() -> PathBuf {
    common::shared_path("assets/gltf/khronos/Box/glTF-Binary/Box.glb")
        .canonicalize()
        .expect("the Box sample asset")
}

/// Writes `text` as `name` in `dir` and returns its path.
fn write_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A scene with one material of its own (`red`) and the given `objects` entries (JSON text).
fn scene_with_objects(objects: &str) -> String {
    format!(
        r#"{{"format": "reyes-scene/1",
             "materials": [{{"name": "red", "type": "matte", "color": [1, 0, 0]}}],
             "objects": [{objects}]}}"#
    )
}

/// A JSON string literal holding `p`.
fn json_path(p: &Path) -> String {
    serde_json::to_string(&p.to_string_lossy()).unwrap()
}

#[test]
fn include_places_a_gltf_asset_and_remaps_its_materials() {
    if common::shared("assets").is_none() {
        return;
    }
    let glb = box_glb();
    let (asset, _) = reyes_importers::load_scene_with(&glb, &Default::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(!asset.objects.is_empty() && !asset.materials.is_empty());

    let dir = tempfile::tempdir().unwrap();
    let scene = write_file(
        dir.path(),
        "scene.json",
        &scene_with_objects(&format!(
            r#"{{"name": "ground", "material": "red",
                 "primitive": {{"type": "bilinear_patches", "points": [[0,0,0],[1,0,0],[0,1,0],[1,1,0]]}}}},
               {{"name": "box", "include": {}, "transform": {{"translation": [1, 2, 3]}}}}"#,
            json_path(&glb)
        )),
    );
    let s = load_scene(&scene).unwrap_or_else(|e| panic!("{e}"));
    // The scene's own camera and lights win: none given, so the defaults, not the asset's.
    assert_eq!(s.camera, defaults::default_camera());
    assert!(s.lights.is_empty());
    assert_eq!(s.objects.len(), 1 + asset.objects.len());
    assert_eq!(s.materials.len(), 1 + asset.materials.len());
    assert_eq!(s.materials[0].name, "red");
    assert_eq!(s.materials[1..], asset.materials[..]);
    assert_eq!(s.objects[0].material, Some(0));
    let placement = Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0));
    for (got, a) in s.objects[1..].iter().zip(&asset.objects) {
        assert_eq!(got.name, format!("box/{}", a.name));
        assert_eq!(got.material, a.material.map(|m| m + 1));
        assert_eq!(got.object_to_world.len(), a.object_to_world.len());
        for (g, w) in got.object_to_world.iter().zip(&a.object_to_world) {
            assert_eq!(g.time, w.time);
            assert!(
                g.value.abs_diff_eq(placement * w.value, 1e-6),
                "{}",
                g.value
            );
        }
        assert_eq!(got.primitive, a.primitive);
    }
    assert!(s.objects[1].material.is_some_and(|m| m >= 1));
}

#[test]
fn include_with_transform_samples_gets_one_sample_per_time() {
    if common::shared("assets").is_none() {
        return;
    }
    let glb = box_glb();
    let dir = tempfile::tempdir().unwrap();
    let scene = write_file(
        dir.path(),
        "scene.json",
        &scene_with_objects(&format!(
            r#"{{"name": "box", "include": {}, "transform_samples": [
                   {{"time": 0, "translation": [0, 0, 0]}}, {{"time": 0.5, "translation": [1, 0, 0]}}]}}"#,
            json_path(&glb)
        )),
    );
    let s = load_scene(&scene).unwrap_or_else(|e| panic!("{e}"));
    let (asset, _) = reyes_importers::load_scene_with(&glb, &Default::default()).unwrap();
    let first = asset.objects[0].object_to_world[0].value;
    let samples = &s.objects[0].object_to_world;
    assert_eq!(samples.len(), 2);
    assert_eq!((samples[0].time, samples[1].time), (0.0, 0.5));
    assert!(samples[0].value.abs_diff_eq(first, 1e-6));
    assert!(samples[1]
        .value
        .abs_diff_eq(Mat4::from_translation(Vec3::X) * first, 1e-6));
}

#[test]
fn include_material_override_replaces_every_material() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let scene = write_file(
        dir.path(),
        "scene.json",
        &scene_with_objects(&format!(
            r#"{{"name": "box", "include": {}, "material": "red"}}"#,
            json_path(&box_glb())
        )),
    );
    let s = load_scene(&scene).unwrap_or_else(|e| panic!("{e}"));
    assert!(!s.objects.is_empty());
    assert!(s.objects.iter().all(|o| o.material == Some(0)));
    // The asset's materials are not needed, so not appended.
    assert_eq!(s.materials.len(), 1);

    let e = load_scene(&write_file(
        dir.path(),
        "unknown.json",
        &scene_with_objects(&format!(
            r#"{{"include": {}, "material": "blue"}}"#,
            json_path(&box_glb())
        )),
    ))
    .expect_err("unknown material")
    .to_string();
    assert_has(
        &e,
        &[
            "unknown.json",
            "objects[0].material",
            "unknown material `blue`",
        ],
    );
}

#[test]
fn include_a_bpt_relative_to_the_scene_and_a_native_scene() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("assets")).unwrap();
    // One bicubic patch: a count line, then the degrees and 16 points.
    let mut bpt = String::from("1\n3 3\n");
    for v in 0..4 {
        for u in 0..4 {
            bpt.push_str(&format!("{u} {v} 0\n"));
        }
    }
    write_file(&dir.path().join("assets"), "patch.bpt", &bpt);
    let (asset, _) =
        reyes_importers::load_scene_with(&dir.path().join("assets/patch.bpt"), &Default::default())
            .unwrap_or_else(|e| panic!("{e}"));
    let scene = write_file(
        dir.path(),
        "scene.json",
        &scene_with_objects(
            r#"{"name": "teapot", "include": "assets/patch.bpt", "transform": {"scale": [2, 2, 2]}}"#,
        ),
    );
    let s = load_scene(&scene).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.objects.len(), 1);
    assert_eq!(
        s.objects[0].name,
        format!("teapot/{}", asset.objects[0].name)
    );
    assert_eq!(s.objects[0].primitive, asset.objects[0].primitive);
    assert!(matches!(
        s.objects[0].primitive,
        Primitive::BicubicPatches { .. }
    ));
    assert!(s.objects[0].object_to_world[0].value.abs_diff_eq(
        Mat4::from_scale(Vec3::splat(2.0)) * asset.objects[0].object_to_world[0].value,
        1e-6
    ));
    // The .bpt scene's camera and lights are not used.
    assert!(s.lights.is_empty());

    // A native scene including that scene: names nest, transforms compose, materials remap.
    let outer = write_file(
        dir.path(),
        "outer.json",
        &scene_with_objects(
            r#"{"name": "set", "include": "scene.json", "transform": {"translation": [0, 1, 0]}}"#,
        ),
    );
    let o = load_scene(&outer).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(o.objects.len(), 1);
    assert_eq!(o.objects[0].name, format!("set/{}", s.objects[0].name));
    assert_eq!(o.materials.len(), 2);
    assert!(o.objects[0].object_to_world[0].value.abs_diff_eq(
        Mat4::from_translation(Vec3::Y) * s.objects[0].object_to_world[0].value,
        1e-6
    ));
}

#[test]
fn include_of_a_missing_asset_names_scene_path_and_cause() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_file(
        dir.path(),
        "scene.json",
        &scene_with_objects(
            r#"{"primitive": {"type": "bilinear_patches", "points": [[0,0,0],[1,0,0],[0,1,0],[1,1,0]]}},
               {"include": "nowhere/duck.glb"}"#,
        ),
    );
    let e = load_scene(&scene).expect_err("missing asset").to_string();
    assert_has(
        &e,
        &[
            "scene.json: objects[1].include: ",
            "nowhere/duck.glb",
            "cannot read",
        ],
    );
    let e = load_scene(&write_file(
        dir.path(),
        "empty.json",
        &scene_with_objects(r#"{"include": ""}"#),
    ))
    .expect_err("empty path")
    .to_string();
    assert_has(&e, &["objects[0].include: ", "must not be empty"]);
}

#[test]
fn include_of_a_malformed_asset_gives_the_assets_error() {
    let dir = tempfile::tempdir().unwrap();
    write_file(dir.path(), "bad.glb", "this is not a glTF binary");
    write_file(
        dir.path(),
        "bad.json",
        r#"{"format": "reyes-scene/1", "objects": [{}]}"#,
    );
    let cases: &[(&str, &str, &str, &[&str])] = &[
        (
            "scene.json",
            r#"{"include": "bad.glb"}"#,
            "malformed glb",
            &[
                "scene.json: objects[0].include: ",
                "cannot read `bad.glb`",
                "bad.glb: ",
            ],
        ),
        (
            "scene2.json",
            r#"{"include": "bad.json"}"#,
            "malformed json",
            &[
                "scene2.json: objects[0].include: ",
                "bad.json: objects[0]: missing field `primitive`",
            ],
        ),
    ];
    for (name, object, what, parts) in cases {
        let scene = write_file(dir.path(), name, &scene_with_objects(object));
        let e = load_scene(&scene).expect_err(what).to_string();
        assert_has(&e, parts);
    }
}

#[test]
fn include_cycles_are_errors() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let me = write_file(
        dir.path(),
        "me.json",
        r#"{"format": "reyes-scene/1", "objects": [{"include": "me.json"}]}"#,
    );
    let e = load_scene(&me).expect_err("self include").to_string();
    assert_has(&e, &["me.json: objects[0].include: ", "include cycle"]);

    // Indirectly, and through a different spelling of the same file.
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    write_file(
        dir.path(),
        "a.json",
        r#"{"format": "reyes-scene/1", "objects": [{"include": "sub/b.json"}]}"#,
    );
    write_file(
        &dir.path().join("sub"),
        "b.json",
        r#"{"format": "reyes-scene/1", "objects": [{"include": "../sub/../a.json"}]}"#,
    );
    let e = load_scene(&dir.path().join("a.json"))
        .expect_err("indirect cycle")
        .to_string();
    assert_has(
        &e,
        &[
            "a.json: objects[0].include: ",
            "b.json: objects[0].include: ",
            "include cycle",
        ],
    );

    // Text held in memory under a scene's path is in the chain too.
    let e = load_scene_str(
        r#"{"format": "reyes-scene/1", "objects": [{"include": "me.json"}]}"#,
        &me,
    )
    .expect_err("in-memory self include")
    .to_string();
    assert_has(&e, &["include cycle"]);

    // The same file included twice, not in a cycle, is fine.
    let twice = write_file(
        dir.path(),
        "twice.json",
        &scene_with_objects(&format!(
            r#"{{"name": "a", "include": {0}}}, {{"name": "b", "include": {0}}}"#,
            json_path(&box_glb())
        )),
    );
    let s = load_scene(&twice).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.objects.iter().any(|o| o.name.starts_with("a/")));
    assert!(s.objects.iter().any(|o| o.name.starts_with("b/")));
}

#[test]
fn include_with_primitive_is_an_error() {
    let e = err(&scene_with_objects(
        r#"{"name": "x"},
           {"include": "duck.glb", "primitive": {"type": "bilinear_patches", "points": [[0,0,0],[1,0,0],[0,1,0],[1,1,0]]}}"#,
    ));
    assert_has(&e, &["objects[0]: ", "missing field `primitive`"]);
    let e = err(&scene_with_objects(
        r#"{"include": "duck.glb", "primitive": {"type": "bilinear_patches", "points": [[0,0,0],[1,0,0],[0,1,0],[1,1,0]]}}"#,
    ));
    assert_has(
        &e,
        &["objects[0]: ", "`include`", "`primitive`", "not both"],
    );
}
/// The bundled example places the Khronos duck (from the shared asset folder beside the
/// repository) on the teapot's lid, with a material of its own.
#[test]
fn duck_on_teapot_example_loads() {
    // The scene includes the duck from the shared assets.
    if common::shared("assets").is_none() {
        return;
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/duck-on-teapot.json");
    let s = load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.objects.len(), 2);
    assert!(
        s.objects[1].name.starts_with("duck/"),
        "{}",
        s.objects[1].name
    );
    let yellow = s.materials.iter().position(|m| m.name == "duck-yellow");
    assert!(yellow.is_some() && s.objects[1].material == yellow);
    assert_eq!(s.materials.len(), 2);
    let (_, max) = defaults::world_bound(&s.objects[..1]).unwrap();
    let (duck_min, _) = defaults::world_bound(&s.objects[1..]).unwrap();
    assert!(
        duck_min.y > max.y - 0.1 && duck_min.y < max.y + 0.1,
        "{duck_min} {max}"
    );
}

#[test]
fn area_and_dome_lights_and_shadow_switches() {
    let s = load(
        r#"{"format": "reyes-scene/1",
            "options": {"light_samples": 8},
            "lights": [
              {"type": "sphere", "position": [0, 2, 0]},
              {"type": "point", "position": [0, 2, 0], "radius": 0.25, "shadows": false},
              {"type": "rect", "transform": {"translation": [0, 3, 0]}, "width": 2, "power_w": 50},
              {"type": "disk", "color": [1, 0.5, 0.5]},
              {"type": "dome", "strength": 0.5, "texture": "sky.exr"},
              {"type": "distant", "direction": [0, -1, 0]}
            ]}"#,
    );
    assert_eq!(s.options.light_samples, 8);
    assert_eq!(Options::default().light_samples, 16);
    assert_eq!(
        s.lights[0],
        Light::Point {
            position: Vec3::new(0.0, 2.0, 0.0),
            power_w: 100.0,
            color: Vec3::ONE,
            radius: 0.1,
            shadows: true,
        }
    );
    assert!(matches!(
        s.lights[1],
        Light::Point { radius, shadows: false, .. } if radius == 0.25
    ));
    assert_eq!(
        s.lights[2],
        Light::Rect {
            transform: Mat4::from_translation(Vec3::new(0.0, 3.0, 0.0)),
            width: 2.0,
            height: 1.0,
            power_w: 50.0,
            color: Vec3::ONE,
            shadows: true,
        }
    );
    assert!(matches!(
        s.lights[3],
        Light::Disk { radius, power_w, transform, .. }
            if radius == 0.5 && power_w == 100.0 && transform == Mat4::IDENTITY
    ));
    match &s.lights[4] {
        Light::Dome {
            color,
            strength,
            texture,
            shadows,
            ..
        } => {
            assert_eq!((*color, *strength, *shadows), (Vec3::ONE, 0.5, true));
            // Relative to the scene file.
            assert_eq!(texture.as_deref(), Some(Path::new("scenes/sky.exr")));
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(s.lights[5], Light::Distant { shadows: true, .. }));
    let e = err(r#"{"format": "reyes-scene/1", "options": {"light_samples": 0}}"#);
    assert_has(&e, &["options.light_samples: "]);
}

#[test]
fn a_shutter_option_is_the_cameras_when_the_file_gives_none() {
    use reyes_importers::{load_scene_with, LoadOptions};
    let options = LoadOptions {
        shutter: Some([0.25, 0.5]),
        ..Default::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    // Native scenes: the option where the file says nothing (with or without a camera)...
    for text in [
        r#"{"format": "reyes-scene/1"}"#,
        r#"{"format": "reyes-scene/1", "camera": {"yfov_deg": 30}}"#,
    ] {
        let (s, _) = load_scene_with(&write("none.json", text), &options).unwrap();
        assert_eq!(s.camera.shutter, [0.25, 0.5], "{text}");
    }
    // ... and the file's own shutter where it gives one.
    let own = r#"{"format": "reyes-scene/1", "camera": {"shutter": [0, 1]}}"#;
    let (s, _) = load_scene_with(&write("own.json", own), &options).unwrap();
    assert_eq!(s.camera.shutter, [0.0, 1.0]);
    let (s, _) = load_scene_with(
        &write("none.json", r#"{"format": "reyes-scene/1"}"#),
        &LoadOptions::default(),
    )
    .unwrap();
    assert_eq!(s.camera.shutter, [0.0, 0.0]);

    // OBJ and patch files: the camera's shutter only.
    let assets = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/assets"));
    for file in ["obj/suzanne/suzanne.obj", "patches/teapot.bpt"] {
        let path = assets.join(file);
        if !path.is_file() {
            continue;
        }
        let (s, _) = load_scene_with(&path, &options).unwrap();
        assert_eq!(s.camera.shutter, [0.25, 0.5], "{file}");
        assert!(s.objects.iter().all(|o| o.object_to_world.len() == 1));
    }

    // A shutter that closes before it opens is an error, whatever the file.
    let bad = LoadOptions {
        shutter: Some([1.0, 0.0]),
        ..Default::default()
    };
    let e = load_scene_with(&write("none.json", r#"{"format": "reyes-scene/1"}"#), &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("options.shutter"), "{e}");
}
