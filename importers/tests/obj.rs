//! The OBJ reader against the shared assets and against malformed files.

mod common;

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use reyes_importers::obj::{self, ObjOptions};
use reyes_importers::scene::{
    Channel, ImageSource, MaterialModel, Primitive, SceneDescription, Wrap,
};
use reyes_importers::ImportError;

fn asset(rel: &str) -> PathBuf {
    common::shared_path("assets/obj").join(rel)
}

/// (faces, face-vertex counts histogram [3, 4, other]) over all objects.
fn face_counts(scene: &SceneDescription) -> (usize, [usize; 3]) {
    let mut faces = 0;
    let mut hist = [0; 3];
    for object in &scene.objects {
        // Files with subdivision tags become cages (welded, st face-varying).
        let (points, face_vertex_counts, face_vertex_indices, normals, st) = match &object.primitive
        {
            Primitive::PolygonMesh {
                points,
                face_vertex_counts,
                face_vertex_indices,
                normals,
                st,
                ..
            } => (points, face_vertex_counts, face_vertex_indices, normals, st),
            Primitive::SubdivisionMesh(m) => (
                &m.points,
                &m.face_vertex_counts,
                &m.face_vertex_indices,
                &None,
                &None,
            ),
            _ => panic!("{} is not a mesh", object.name),
        };
        let total: u32 = face_vertex_counts.iter().sum();
        assert_eq!(total as usize, face_vertex_indices.len());
        assert!(face_vertex_indices
            .iter()
            .all(|&i| (i as usize) < points.len()));
        if let Some(n) = normals {
            assert_eq!(n.len(), points.len());
        }
        if let Some(st) = st {
            assert_eq!(st.len(), points.len());
        }
        faces += face_vertex_counts.len();
        for &c in face_vertex_counts {
            hist[match c {
                3 => 0,
                4 => 1,
                _ => 2,
            }] += 1;
        }
    }
    (faces, hist)
}

/// Points, normals and st of object `i`.
type MeshParts<'a> = (&'a [Vec3], Option<&'a Vec<Vec3>>, Option<&'a Vec<[f32; 2]>>);

fn mesh(scene: &SceneDescription, i: usize) -> MeshParts<'_> {
    match &scene.objects[i].primitive {
        Primitive::PolygonMesh {
            points,
            normals,
            st,
            ..
        } => (points, normals.as_ref(), st.as_ref()),
        _ => panic!("not a polygon mesh"),
    }
}

#[test]
fn cornell_box_loads_with_its_materials() {
    if common::shared("assets").is_none() {
        return;
    }
    let (scene, warnings) = obj::read_with(
        &asset("cornell-box/cornell_box.obj"),
        &ObjOptions::default(),
    )
    .unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    let names: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["white", "red", "green", "blue", "light"]);
    // `newmtl red` / `Kd 1 0 0` / `Ks 0 0 0`: a matte red.
    assert_eq!(
        scene.materials[1].model,
        MaterialModel::Matte {
            color: Vec3::new(1.0, 0.0, 0.0)
        }
    );
    assert_eq!(scene.materials[1].opacity, Vec3::ONE);
    // The floor is `o floor` with `usemtl white`.
    let floor = scene.objects.iter().find(|o| o.name == "floor").unwrap();
    assert_eq!(floor.material, Some(0));
    assert!(scene.objects.iter().all(|o| o.material.is_some()));
    assert_eq!(scene.lights.len(), 2);
    // Quads stay quads; the box has no normals so it is flat-shaded.
    let (_, hist) = face_counts(&scene);
    assert!(hist[1] > 0);
    assert!(scene
        .objects
        .iter()
        .all(|o| matches!(&o.primitive, Primitive::PolygonMesh { normals: None, .. })));
    // The auto camera sees the box from outside.
    let eye = scene.camera.camera_to_world[0]
        .value
        .transform_point3(Vec3::ZERO);
    assert!(eye.length() > 559.0, "{eye}");
}

#[test]
fn suzanne_keeps_quads_and_triangles() {
    if common::shared("assets").is_none() {
        return;
    }
    let scene = obj::read(&asset("suzanne/suzanne.obj")).unwrap();
    let (faces, hist) = face_counts(&scene);
    assert_eq!(faces, 500);
    assert_eq!(hist, [32, 468, 0]);
    // The file has normals for every face vertex.
    assert!(scene.objects.iter().all(|o| matches!(
        &o.primitive,
        Primitive::PolygonMesh {
            normals: Some(_),
            ..
        }
    )));
    assert!(scene.objects.iter().all(|o| o.material.is_none()));
}

#[test]
fn teapot_and_bunny_have_their_face_counts() {
    if common::shared("assets").is_none() {
        return;
    }
    let teapot = obj::read(&asset("utah-teapot/teapot.obj")).unwrap();
    assert_eq!(face_counts(&teapot), (6320, [6320, 0, 0]));
    let bunny = obj::read(&asset("stanford-bunny/stanford-bunny.obj")).unwrap();
    assert_eq!(face_counts(&bunny), (69_451, [69_451, 0, 0]));
    let (points, normals, _) = mesh(&bunny, 0);
    assert!(normals.is_none());
    assert!(points.iter().all(|p| p.is_finite()));
}

#[test]
fn spot_cage_has_texture_coordinates() {
    if common::shared("assets").is_none() {
        return;
    }
    let scene = obj::read(&asset("spot/spot_control_mesh.obj")).unwrap();
    let (_, normals, st) = mesh(&scene, 0);
    assert!(normals.is_none());
    let st = st.expect("spot has st");
    // The file's vt values lie in -0.053..1.001.
    assert!(st
        .iter()
        .all(|t| (-0.06..=1.01).contains(&t[0]) && (-0.06..=1.01).contains(&t[1])));
    assert!(st.iter().any(|t| t[0] < 0.0));
    let (faces, hist) = face_counts(&scene);
    // 4 triangles, 160 quads and 16 pentagons, kept as written.
    assert_eq!(faces, 180);
    assert_eq!(hist, [4, 160, 16]);
}

#[test]
fn control_cages_with_missing_normals_and_tags_load() {
    if common::shared("assets").is_none() {
        return;
    }
    // Faces name normals (`f 1/1/1 …`) the file lacks, and there are `t` lines.
    for rel in [
        "catmark-torus-creases/catmark_torus_creases0.obj",
        "opensubdiv/control_cages/catmark_cube_corner4.obj",
        "opensubdiv/control_cages/catmark_car.obj",
    ] {
        let scene = obj::read(&asset(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert!(face_counts(&scene).0 > 0);
    }
}

#[test]
fn tags_of_the_torus_and_control_cages() {
    if common::shared("assets").is_none() {
        return;
    }
    let torus = obj::read_tags(&asset("catmark-torus-creases/catmark_torus_creases0.obj")).unwrap();
    assert_eq!(torus.creases.len(), 8);
    assert_eq!(torus.creases[0], ([1, 5], 4.7));
    assert_eq!(torus.creases[7], ([29, 1], 4.7));
    assert!(torus.corners.is_empty() && torus.holes.is_empty());
    assert_eq!(torus.interpolate_boundary, None);

    let cube =
        obj::read_tags(&asset("opensubdiv/control_cages/catmark_cube_creases1.obj")).unwrap();
    assert_eq!(cube.creases.len(), 12);
    assert_eq!(cube.creases[0], ([0, 1], 5.0));
    assert_eq!(cube.creases[11], ([3, 5], 0.1));
    assert_eq!(cube.interpolate_boundary, Some(2));

    let corner =
        obj::read_tags(&asset("opensubdiv/control_cages/catmark_cube_corner4.obj")).unwrap();
    assert_eq!(corner.corners, [(0, 10.0)]);

    let edge = obj::read_tags(&asset("opensubdiv/control_cages/catmark_edgeonly.obj")).unwrap();
    assert_eq!(edge.interpolate_boundary, Some(2));
    assert_eq!(
        edge.corners,
        [
            (16, 10.0),
            (19, 10.0),
            (36, 10.0),
            (37, 10.0),
            (38, 2.0),
            (39, 2.0)
        ]
    );

    let hole = obj::read_tags(&asset("opensubdiv/control_cages/catmark_hole_test1.obj")).unwrap();
    assert_eq!(hole.holes, [1]);

    // `t creasemethod` and `t smoothtriangles` carry only strings and are skipped.
    let chaikin = obj::read_tags(&asset("opensubdiv/control_cages/catmark_chaikin0.obj")).unwrap();
    assert_eq!(chaikin.creases.len(), 28);

    let plain = obj::read_tags(&asset("suzanne/suzanne.obj")).unwrap();
    assert_eq!(plain, obj::SubdivisionTags::default());
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            walk(&path, out);
        } else if path.extension().is_some_and(|e| e == "obj") {
            out.push(path);
        }
    }
}

#[test]
fn every_shared_obj_loads_or_errors() {
    if common::shared("assets").is_none() {
        return;
    }
    let mut files = Vec::new();
    walk(&asset(""), &mut files);
    assert!(files.len() > 60, "{}", files.len());
    for file in files {
        match obj::read(&file) {
            Ok(scene) => {
                assert!(!scene.objects.is_empty(), "{}", file.display());
                face_counts(&scene);
            }
            Err(e) => panic!("{}: {e}", file.display()),
        }
        obj::read_tags(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    }
}

#[test]
fn up_z_and_scale_transform_points() {
    if common::shared("assets").is_none() {
        return;
    }
    let path = asset("utah-teapot/teapot.obj");
    let plain = obj::read(&path).unwrap();
    let (scene, _) = obj::read_with(
        &path,
        &ObjOptions {
            up_z: true,
            scale: 2.0,
            ..Default::default()
        },
    )
    .unwrap();
    let p = mesh(&plain, 0).0[0];
    let object = &scene.objects[0];
    let w = object.object_to_world[0].value.transform_point3(p);
    assert!(
        (w - 2.0 * Vec3::new(p.x, p.z, -p.y)).length() < 1e-4,
        "{p} → {w}"
    );
    assert_eq!(
        plain.objects[0].object_to_world[0].value,
        glam::Mat4::IDENTITY
    );
    // The camera frames the transformed geometry.
    assert_ne!(scene.camera, plain.camera);
    assert!(obj::read_with(
        &path,
        &ObjOptions {
            up_z: false,
            scale: 0.0,
            ..Default::default()
        }
    )
    .is_err());
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn invalid(path: &Path) -> String {
    match obj::read(path) {
        Err(e @ ImportError::Invalid { .. }) => {
            let message = e.to_string();
            assert!(
                message.contains(path.file_name().unwrap().to_str().unwrap()),
                "{message}"
            );
            message
        }
        other => panic!("{}: expected Invalid, got {other:?}", path.display()),
    }
}

#[test]
fn malformed_files_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let square = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

    let past = write(dir.path(), "past.obj", &format!("{square}f 1 2 3 5\n"));
    let message = invalid(&past);
    assert!(
        message.contains("line 5") && message.contains("vertex 5"),
        "{message}"
    );

    let negative = write(dir.path(), "negative.obj", &format!("{square}f -1 -2 -9\n"));
    assert!(invalid(&negative).contains("line 5"));

    let zero = write(dir.path(), "zero.obj", &format!("{square}f 0 1 2\n"));
    invalid(&zero);

    let nan = write(
        dir.path(),
        "nan.obj",
        "v 0 0 0\nv NaN 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    let message = invalid(&nan);
    assert!(
        message.contains("line 2") && message.contains("finite"),
        "{message}"
    );

    let inf = write(
        dir.path(),
        "inf.obj",
        "v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert!(invalid(&inf).contains("line 2"));

    let empty = write(dir.path(), "empty.obj", "");
    assert!(invalid(&empty).contains("no faces"));

    let only_points = write(dir.path(), "points.obj", &format!("{square}# nothing\n"));
    assert!(invalid(&only_points).contains("no faces"));

    let no_vertices = write(dir.path(), "bare.obj", &format!("{square}f\n"));
    invalid(&no_vertices);

    let garbage = write(dir.path(), "garbage.obj", &format!("{square}f 1 2 x\n"));
    invalid(&garbage);

    let huge = write(
        dir.path(),
        "huge.obj",
        &format!("{square}vt 0 0\nf 1/99999999999999999 2/1 3/1\nf 1/-9223372036854775807 2 3\n"),
    );
    invalid(&huge);

    let bad_vn = write(
        dir.path(),
        "badvn.obj",
        &format!("{square}vn 0 0 1\nf 1//1 2//2 3//1\n"),
    );
    assert!(invalid(&bad_vn).contains("normal 2"));

    let binary = write(dir.path(), "binary.obj", "\u{0}\u{1}\u{2}\u{fffd}");
    invalid(&binary);

    let missing = dir.path().join("absent.obj");
    assert!(matches!(obj::read(&missing), Err(ImportError::Io { .. })));
}

#[test]
fn vertex_colours_w_and_comments_are_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "colours.obj",
        "v 0 0 0 1 0 0\nv 2 0 0 2\n\tv 0 1 0 # trailing comment\no\ttri \nf 1 2 3 # done\n",
    );
    let scene = obj::read(&path).unwrap();
    let (points, _, _) = mesh(&scene, 0);
    assert_eq!(points, [Vec3::ZERO, Vec3::X, Vec3::Y]);
    assert_eq!(scene.objects[0].name, "tri");
}

#[test]
fn missing_mtl_is_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "nomtl.obj",
        "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
    );
    let (scene, warnings) = obj::read_with(&path, &ObjOptions::default()).unwrap();
    assert!(
        warnings.iter().any(|w| w.contains("gone.mtl")),
        "{warnings:?}"
    );
    assert!(scene.materials.is_empty());
    assert_eq!(scene.objects[0].material, None);
    assert_eq!(face_counts(&scene), (1, [1, 0, 0]));
}

#[test]
fn mtl_texture_maps_and_their_options() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "t.mtl",
        "newmtl t\nKd 1 1 1\nmap_Kd -s 2 3 1 -o 0.5 0.25 -clamp on tex/my wood.png\n\
         map_Ks spec.png\nbump -bm 0.5 n.png\nmap_d -imfchan r cut.png\nmap_Ka ambient.png\n",
    );
    let path = write(
        dir.path(),
        "t.obj",
        "mtllib t.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 0.25\n\
         usemtl t\nf 1/1 2/2 3/3\n",
    );
    let (scene, warnings) = obj::read_with(&path, &ObjOptions::default()).unwrap();
    let t = &scene.materials[0].textures;
    let kd = t.base_color.as_ref().unwrap();
    assert_eq!(
        kd.image,
        ImageSource::File(dir.path().join("tex/my wood.png"))
    );
    assert_eq!(
        (kd.scale, kd.offset),
        (Vec2::new(2.0, 3.0), Vec2::new(0.5, 0.25))
    );
    assert_eq!(kd.wrap, [Wrap::Clamp; 2]);
    assert!(t.specular.is_some());
    // map_Ks makes the material plastic with the map as its specular colour.
    assert!(matches!(
        scene.materials[0].model,
        MaterialModel::Plastic { specular_color, .. } if specular_color == Vec3::ONE
    ));
    assert_eq!(t.normal_scale, 0.5);
    assert!(t.normal.is_some());
    assert_eq!(t.opacity.as_ref().unwrap().channel, Some(Channel::R));
    assert!(
        warnings.iter().any(|w| w.contains("map_Ka")),
        "{warnings:?}"
    );
    // OBJ's v is flipped to the description's t (0 at the image's top).
    let Primitive::PolygonMesh { st: Some(st), .. } = &scene.objects[0].primitive else {
        panic!()
    };
    assert!(st.contains(&[0.0, 0.75]), "{st:?}");
}

#[test]
fn mtl_models_and_maps() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "m.mtl",
        "newmtl shiny\nKd 0.5 0.25 0.125\nKs 0.5 0.5 0.5\nNs 98\nd 0.5\nmap_Kd a.png\n\
         newmtl glow\nKd 1 1 1\nKe 2 3 4\nNs 0\nTr 0.25\nmap_Kd b.png\n\
         newmtl plain\nKd 0.3\n",
    );
    let path = write(
        dir.path(),
        "m.obj",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n\
         o a\nusemtl shiny\nf 1 2 3\no b\nusemtl glow\nf 1 2 3\no c\nusemtl plain\nf 1 2 3\n\
         o d\nusemtl nothing\nf 1 2 3\n",
    );
    let (scene, warnings) = obj::read_with(&path, &ObjOptions::default()).unwrap();
    assert_eq!(
        scene.materials[0].model,
        MaterialModel::Plastic {
            color: Vec3::new(0.5, 0.25, 0.125),
            specular_color: Vec3::splat(0.5),
            kd: 1.0,
            ks: 1.0,
            roughness: 0.02,
        }
    );
    assert_eq!(scene.materials[0].opacity, Vec3::splat(0.5));
    assert_eq!(
        scene.materials[1].model,
        MaterialModel::MetallicRoughness {
            base_color: Vec3::ONE,
            metallic: 0.0,
            roughness: 1.0,
            emissive: Vec3::new(2.0, 3.0, 4.0),
        }
    );
    assert_eq!(scene.materials[1].opacity, Vec3::splat(0.75));
    assert_eq!(
        scene.materials[2].model,
        MaterialModel::Matte {
            color: Vec3::splat(0.3)
        }
    );
    let materials: Vec<Option<usize>> = scene.objects.iter().map(|o| o.material).collect();
    assert_eq!(materials, [Some(0), Some(1), Some(2), None]);
    // map_Kd is the base colour texture, relative to the MTL file.
    let base = |i: usize| {
        scene.materials[i]
            .textures
            .base_color
            .clone()
            .map(|t| t.image)
    };
    assert_eq!(base(0), Some(ImageSource::File(dir.path().join("a.png"))));
    assert_eq!(base(1), Some(ImageSource::File(dir.path().join("b.png"))));
    assert_eq!(base(2), None);
    assert!(
        !warnings.iter().any(|w| w.contains("map_Kd")),
        "{warnings:?}"
    );
    assert!(
        warnings.iter().any(|w| w.contains("nothing")),
        "{warnings:?}"
    );

    // A broken MTL number is an error naming the library and line; short colours are an
    // error too (and do not panic). Each row: name, MTL text, what the message names.
    let broken: &[(&str, &str, &[&str])] = &[
        ("bad", "newmtl x\nKd 1 nan 1\n", &["bad.mtl", "line 2"]),
        ("short", "newmtl x\nKd 1 1\n", &[]),
    ];
    for (name, mtl, parts) in broken {
        write(dir.path(), &format!("{name}.mtl"), mtl);
        let obj = write(
            dir.path(),
            &format!("{name}.obj"),
            &format!("mtllib {name}.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
        );
        let message = obj::read(&obj).unwrap_err().to_string();
        assert!(parts.iter().all(|p| message.contains(p)), "{message}");
    }
}

#[test]
fn malformed_tags_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let cube = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
    for (name, tag) in [
        ("short.obj", "t crease 2/1/0 0 1\n"),
        ("counts.obj", "t crease 2/1 0 1 2.0\n"),
        ("range.obj", "t crease 2/1/0 0 9 2.0\n"),
        ("hole.obj", "t hole 1/0/0 3\n"),
        ("huge.obj", "t crease 4000000000/1/0 0 1 2.0\n"),
        ("nan.obj", "t corner 1/1/0 0 nan\n"),
        (
            "overflow.obj",
            "t crease 18446744073709551615/18446744073709551615/2 0 1 2.0\n",
        ),
        ("odd.obj", "t crease 3/1/0 0 1 2 2.0\n"),
        ("values.obj", "t corner 2/3/0 0 1 2.0 3.0 4.0\n"),
    ] {
        let path = write(dir.path(), name, &format!("{cube}{tag}"));
        let message = obj::read_tags(&path).unwrap_err().to_string();
        assert!(
            message.contains(name) && message.contains("line 6"),
            "{message}"
        );
        // The geometry reader warns and keeps the polygons.
        obj::read(&path).unwrap();
    }
}

/// Every prefix of the Cornell box and its MTL library is a scene or an error, never a panic.
#[test]
fn truncated_files_never_panic() {
    if common::shared("assets").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let obj_text = std::fs::read_to_string(asset("cornell-box/cornell_box.obj")).unwrap();
    let mtl_text = std::fs::read_to_string(asset("cornell-box/cornell_box.mtl")).unwrap();
    let obj_path = dir.path().join("cornell_box.obj");
    let mtl_path = dir.path().join("cornell_box.mtl");
    std::fs::write(&mtl_path, &mtl_text).unwrap();
    for cut in (0..obj_text.len()).step_by(11) {
        std::fs::write(&obj_path, &obj_text[..cut]).unwrap();
        let _ = obj::read(&obj_path);
        let _ = obj::read_tags(&obj_path);
    }
    std::fs::write(&obj_path, &obj_text).unwrap();
    for cut in 0..mtl_text.len() {
        std::fs::write(&mtl_path, &mtl_text[..cut]).unwrap();
        let _ = obj::read(&obj_path);
    }
    // Corrupt single characters of the face and vertex lines.
    std::fs::write(&mtl_path, &mtl_text).unwrap();
    let bytes = obj_text.as_bytes();
    for i in (0..bytes.len()).step_by(17) {
        for c in [b'-', b'/', b'0', b'e', b' '] {
            let mut b = bytes.to_vec();
            b[i] = c;
            std::fs::write(&obj_path, &b).unwrap();
            let _ = obj::read(&obj_path);
        }
    }
}

/// `load_scene_with` passes `--up z` and `--scale` through to the OBJ reader.
#[test]
fn load_options_reach_the_obj_reader() {
    if common::shared("assets").is_none() {
        return;
    }
    use reyes_importers::{load_scene_with, LoadOptions};
    let path = common::shared_path("assets/obj/suzanne/suzanne.obj");
    let (plain, _) = load_scene_with(&path, &LoadOptions::default()).unwrap();
    let options = LoadOptions {
        up_z: true,
        scale: Some(2.0),
        ..LoadOptions::default()
    };
    let (moved, _) = load_scene_with(&path, &options).unwrap();
    let m = moved.objects[0].object_to_world[0].value;
    assert_eq!(
        plain.objects[0].object_to_world[0].value,
        glam::Mat4::IDENTITY
    );
    // Z-up to Y-up and doubled: (x, y, z) -> 2 (x, z, -y).
    let p = m.transform_point3(glam::Vec3::new(1.0, 2.0, 3.0));
    assert!((p - glam::Vec3::new(2.0, 6.0, -4.0)).length() < 1e-5, "{p}");
}
