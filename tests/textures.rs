//! Textures and materials end to end: real glTF assets show their textures where their texture
//! coordinates say, OBJ `map_Kd` maps the right way up, alpha masks cut, single-sided surfaces
//! cull their backs, vertex colours tint, and a textured plane at a grazing angle does not
//! alias against a supersampled reference.

mod common;

use std::path::{Path, PathBuf};

use common::{camera_at_origin, look_at, options, render};
use glam::{Mat4, Vec2, Vec3};
use reyes::film::Image;
use reyes::texture::srgb_to_linear;
use reyes_scene::{
    static_samples, AlphaMode, ImageSource, Material, MaterialModel, Object, Primitive, Projection,
    SceneDescription, TextureRef, Wrap,
};

/// A file of the shared assets; the tests calling it first return early (with a note) when
/// [`common::shared`] finds no `../shared/assets`.
fn asset(rel: &str) -> PathBuf {
    common::shared_dir()
        .expect("the test checks common::shared(\"assets\") first")
        .join("assets")
        .join(rel)
}

/// Every material made unlit (constant white) with its textures kept: pixels then show the
/// texture's colour itself.
fn unlit(desc: &mut SceneDescription) {
    for m in &mut desc.materials {
        m.model = MaterialModel::Constant { color: Vec3::ONE };
    }
}

/// An image file's texels as linear RGBA (sRGB-decoded colour).
fn linear_texels(path: &Path) -> (usize, usize, Vec<[f32; 4]>) {
    let img = image::open(path).unwrap().to_rgba8();
    let texels = img
        .pixels()
        .map(|p| {
            let c = |k: usize| srgb_to_linear(p.0[k] as f32 / 255.0);
            [c(0), c(1), c(2), p.0[3] as f32 / 255.0]
        })
        .collect();
    (img.width() as usize, img.height() as usize, texels)
}

fn write_png(path: &Path, width: u32, height: u32, texel: impl Fn(u32, u32) -> [u8; 4]) {
    let img = image::RgbaImage::from_fn(width, height, |x, y| image::Rgba(texel(x, y)));
    img.save(path).unwrap();
}

fn pixel(frame: &Image, x: usize, y: usize) -> [f32; 4] {
    frame.rgba[y * frame.width + x]
}

/// An orthographic camera on +Z looking down −Z, `ymag` metres half-height.
fn front_camera(ymag: f32) -> reyes_scene::Camera {
    look_at(
        Projection::Orthographic { ymag },
        Vec3::new(0.0, 0.0, 10.0),
        Vec3::ZERO,
        0.1,
        100.0,
    )
}

/// The world position of pixel centre (`x`, `y`) under [`front_camera`] (raster y down).
fn pixel_to_world(x: usize, y: usize, width: usize, height: usize, ymag: f32) -> Vec2 {
    let per_unit = 0.5 * height as f32 / ymag;
    Vec2::new(
        (x as f32 + 0.5 - 0.5 * width as f32) / per_unit,
        (0.5 * height as f32 - (y as f32 + 0.5)) / per_unit,
    )
}

/// The texture coordinates at world point `q` (x, y) on the front-facing (+Z, nearest)
/// triangles of the scene's meshes, if one covers it with a margin.
fn st_on_front_face(desc: &SceneDescription, q: Vec2) -> Option<Vec2> {
    for o in &desc.objects {
        let m: Mat4 = o.object_to_world[0].value;
        let Primitive::PolygonMesh {
            points,
            face_vertex_indices,
            st: Some(st),
            ..
        } = &o.primitive
        else {
            continue;
        };
        let world: Vec<Vec3> = points.iter().map(|&p| m.transform_point3(p)).collect();
        let z_max = world.iter().fold(f32::NEG_INFINITY, |z, p| z.max(p.z));
        for t in face_vertex_indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
            if [a, b, c].iter().any(|&i| (world[i].z - z_max).abs() > 1e-4) {
                continue;
            }
            let (pa, pb, pc) = (
                world[a].truncate(),
                world[b].truncate(),
                world[c].truncate(),
            );
            let area = (pb - pa).perp_dot(pc - pa);
            let wa = (pc - pb).perp_dot(q - pb) / area;
            let wb = (pa - pc).perp_dot(q - pc) / area;
            let wc = 1.0 - wa - wb;
            if wa > 0.01 && wb > 0.01 && wc > 0.01 {
                let s = |i: usize| Vec2::from_array(st[i]);
                return Some(s(a) * wa + s(b) * wb + s(c) * wc);
            }
        }
    }
    None
}

/// Texel index `i` of `n` under a wrap mode, as glTF's samplers define them.
fn wrapped(i: i64, n: usize, wrap: Wrap) -> usize {
    let n = n as i64;
    (match wrap {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::Clamp => i.clamp(0, n - 1),
        Wrap::Mirror => {
            let m = i.rem_euclid(2 * n);
            m.min(2 * n - 1 - m)
        }
    }) as usize
}

/// Renders the box face-on, unlit, and checks that each pixel well inside its front face has
/// the colour of the texels around its texture coordinate.
fn box_face_matches_texture(rel: &str, png: &Path) {
    let mut desc = common::load(&asset(rel));
    unlit(&mut desc);
    let (w, h, ymag) = (160usize, 160usize, 0.6);
    desc.options = options(w as u32, h as u32, 4, 1.0);
    desc.camera = front_camera(ymag);
    let (frame, stats) = render(&desc, 2);
    assert_eq!(stats.texture_images, 1, "{rel}: {:?}", stats.warnings);
    assert!(stats.warnings.is_empty(), "{rel}: {:?}", stats.warnings);
    let (tw, th, texels) = linear_texels(png);
    let wrap = desc.materials[0].textures.base_color.as_ref().unwrap().wrap;
    let (mut checked, mut passed) = (0, 0);
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for y in 0..h {
        for x in 0..w {
            let q = pixel_to_world(x, y, w, h, ymag);
            // The whole pixel (and its texture footprint) on the face: test its corners too.
            let d = 1.5 * ymag / (0.5 * h as f32);
            let corners = [
                Vec2::new(-d, -d),
                Vec2::new(d, -d),
                Vec2::new(-d, d),
                Vec2::new(d, d),
            ];
            if corners
                .iter()
                .any(|c| st_on_front_face(&desc, q + *c).is_none())
            {
                continue;
            }
            let st = st_on_front_face(&desc, q).unwrap();
            let got = pixel(&frame, x, y);
            assert_eq!(got[3], 1.0, "{rel}: pixel ({x}, {y}) not covered");
            // Texels per pixel, from the texture coordinates one pixel away.
            let st_x = st_on_front_face(&desc, q + Vec2::new(d / 1.5, 0.0)).unwrap();
            let spread = ((st_x - st) * Vec2::new(tw as f32, th as f32)).length();
            let r = (1.5 * spread).ceil() as i64 + 1;
            let (cx, cy) = ((st.x * tw as f32) as i64, (st.y * th as f32) as i64);
            let mut range = [[f32::INFINITY, f32::NEG_INFINITY]; 3];
            for j in cy - r..=cy + r {
                for i in cx - r..=cx + r {
                    let t = texels[wrapped(j, th, wrap[1]) * tw + wrapped(i, tw, wrap[0])];
                    for k in 0..3 {
                        range[k] = [range[k][0].min(t[k]), range[k][1].max(t[k])];
                    }
                }
            }
            checked += 1;
            if (0..3).all(|k| got[k] >= range[k][0] - 0.02 && got[k] <= range[k][1] + 0.02) {
                passed += 1;
            }
            for k in 0..3 {
                lo[k] = lo[k].min(got[k]);
                hi[k] = hi[k].max(got[k]);
            }
        }
    }
    assert!(checked > 5000, "{rel}: only {checked} pixels on the face");
    assert!(
        passed as f64 >= 0.98 * checked as f64,
        "{rel}: {passed} of {checked} face pixels have their texels' colour"
    );
    // The face shows the logo's several colours, not one flat colour.
    assert!(
        (0..3).any(|k| hi[k] - lo[k] > 0.5),
        "{rel}: the face is nearly flat: {lo:?}..{hi:?}"
    );
}

#[test]
fn box_textured_shows_its_texture_from_external_embedded_and_glb_images() {
    if common::shared("assets").is_none() {
        return;
    }
    let png = asset("gltf/khronos/BoxTextured/glTF/CesiumLogoFlat.png");
    for rel in [
        "gltf/khronos/BoxTextured/glTF/BoxTextured.gltf",
        "gltf/khronos/BoxTextured/glTF-Embedded/BoxTextured.gltf",
        "gltf/khronos/BoxTextured/glTF-Binary/BoxTextured.glb",
    ] {
        box_face_matches_texture(rel, &png);
    }
}

/// Occupancy of linear colours in a 24³ grid, each texel marking its cell and the neighbours.
fn palette(texels: &[[f32; 4]]) -> Vec<bool> {
    const N: i32 = 24;
    let mut cells = vec![false; (N * N * N) as usize];
    let cell = |c: f32| ((c.clamp(0.0, 1.0) * (N - 1) as f32).round()) as i32;
    for t in texels {
        let [r, g, b] = [cell(t[0]), cell(t[1]), cell(t[2])];
        for dr in -1..=1 {
            for dg in -1..=1 {
                for db in -1..=1 {
                    let [r, g, b] = [r + dr, g + dg, b + db].map(|x| x.clamp(0, N - 1));
                    cells[(r * N * N + g * N + b) as usize] = true;
                }
            }
        }
    }
    cells
}

#[test]
fn duck_shows_its_texture_colours() {
    if common::shared("assets").is_none() {
        return;
    }
    let rel = "gltf/khronos/Duck/glTF-Binary/Duck.glb";
    let mut desc = common::load(&asset(rel));
    unlit(&mut desc);
    desc.options.resolution = [320, 240];
    desc.options.pixel_samples = [3, 3];
    let (frame, stats) = render(&desc, 2);
    assert_eq!(stats.texture_images, 1, "{:?}", stats.warnings);
    assert!(
        stats.texture_bytes > 512 * 512 * 4,
        "{}",
        stats.texture_bytes
    );
    let (_, _, texels) = linear_texels(&asset("gltf/khronos/Duck/glTF/DuckCM.png"));
    let cells = palette(&texels);
    let n = 24.0 - 1.0;
    let covered: Vec<[f32; 4]> = frame.rgba.iter().copied().filter(|p| p[3] == 1.0).collect();
    assert!(covered.len() > 2000, "{} covered pixels", covered.len());
    let in_palette = covered
        .iter()
        .filter(|p| {
            let [r, g, b] = [p[0], p[1], p[2]].map(|c| (c.clamp(0.0, 1.0) * n).round() as usize);
            cells[r * 24 * 24 + g * 24 + b]
        })
        .count();
    assert!(
        in_palette as f64 > 0.97 * covered.len() as f64,
        "{in_palette} of {} pixels have colours of the texture",
        covered.len()
    );
    // Mostly the duck's yellow: red and green well above blue.
    let yellow = covered
        .iter()
        .filter(|p| p[0] > p[2] + 0.3 && p[1] > p[2] + 0.1)
        .count();
    assert!(
        yellow as f64 > 0.8 * covered.len() as f64,
        "{yellow} yellow"
    );
}

/// A unit square in the XY plane at z = 0 with st running (0,0) top-left to (1,1)
/// bottom-right (glTF's convention), facing +Z.
fn square(material: usize) -> Object {
    Object {
        name: "square".into(),
        material: Some(material),
        object_to_world: static_samples(Mat4::IDENTITY),
        deformation: Vec::new(),
        primitive: common::rect(-0.5, -0.5, 0.5, 0.5),
    }
}

fn textured(name: &str, path: &Path) -> Material {
    let mut m = Material::new(name, MaterialModel::Constant { color: Vec3::ONE });
    m.textures.base_color = Some(TextureRef::new(ImageSource::File(path.to_path_buf())));
    m
}

#[test]
fn alpha_mask_cuts_away_texels_below_the_cutoff() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("half.png");
    // Opaque left half, transparent right half.
    write_png(&png, 64, 64, |x, _| {
        [255, 255, 255, if x < 32 { 255 } else { 0 }]
    });
    let mut mask = textured("mask", &png);
    mask.alpha_mode = AlphaMode::Mask;
    let (w, h) = (64usize, 64usize);
    let mut desc = SceneDescription {
        options: options(w as u32, h as u32, 4, 1.0),
        camera: front_camera(0.5),
        lights: Vec::new(),
        materials: vec![mask],
        objects: vec![square(0)],
    };
    // Blend composites the texture's alpha: the same halves as the cut-out (away from the
    // image's sides, where the repeating texture filters in texels from the other side).
    for mode in [AlphaMode::Mask, AlphaMode::Blend] {
        desc.materials[0].alpha_mode = mode;
        let (frame, _) = render(&desc, 2);
        for y in 0..h {
            for x in 0..w {
                let a = pixel(&frame, x, y)[3];
                if (2..30).contains(&x) {
                    assert_eq!(a, 1.0, "{mode:?}: ({x}, {y}) should be opaque");
                } else if (34..w - 2).contains(&x) {
                    assert_eq!(a, 0.0, "{mode:?}: ({x}, {y}) should be cut away");
                }
            }
        }
    }
    // Opaque ignores the texture's alpha.
    desc.materials[0].alpha_mode = AlphaMode::Opaque;
    let (frame, _) = render(&desc, 2);
    assert!(frame.rgba.iter().all(|p| p[3] == 1.0));
    // The real asset: a MASK material covers less than the same one made opaque.
    if common::shared("assets").is_none() {
        return;
    }
    let mut asset_desc = common::load(&asset(
        "gltf/blender-io-tests/01_alpha_mask/01_alpha_mask.gltf",
    ));
    assert_eq!(asset_desc.materials[0].alpha_mode, AlphaMode::Mask);
    assert_eq!(asset_desc.materials[0].alpha_cutoff, 0.42);
    asset_desc.options.resolution = [160, 120];
    asset_desc.options.pixel_samples = [2, 2];
    let (masked, _) = render(&asset_desc, 2);
    asset_desc.materials[0].alpha_mode = AlphaMode::Opaque;
    let (opaque, _) = render(&asset_desc, 2);
    let (m, o) = (common::alpha_sum(&masked), common::alpha_sum(&opaque));
    assert!(m < 0.9 * o && m > 0.05 * o, "masked {m} vs opaque {o}");
}

#[test]
fn obj_map_kd_is_read_the_right_way_up() {
    let dir = tempfile::tempdir().unwrap();
    // 2×2 texels: red, green on the top row; blue, white on the bottom.
    write_png(&dir.path().join("quad tex.png"), 2, 2, |x, y| {
        match (x, y) {
            (0, 0) => [255, 0, 0, 255],
            (1, 0) => [0, 255, 0, 255],
            (0, 1) => [0, 0, 255, 255],
            _ => [255, 255, 255, 255],
        }
    });
    std::fs::write(
        dir.path().join("quad.mtl"),
        "newmtl tex\nKd 1 1 1\nmap_Kd -clamp on quad tex.png\n",
    )
    .unwrap();
    // OBJ's v = 0 is the bottom of the image.
    std::fs::write(
        dir.path().join("quad.obj"),
        "mtllib quad.mtl\nv -0.5 -0.5 0\nv 0.5 -0.5 0\nv 0.5 0.5 0\nv -0.5 0.5 0\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl tex\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    let mut desc = common::load(&dir.path().join("quad.obj"));
    unlit(&mut desc);
    desc.options = options(64, 64, 4, 1.0);
    desc.camera = front_camera(0.5);
    let (frame, stats) = render(&desc, 2);
    assert!(stats.warnings.is_empty(), "{:?}", stats.warnings);
    let at = |x: usize, y: usize| {
        let p = pixel(&frame, x, y);
        Vec3::new(p[0], p[1], p[2])
    };
    // Quadrant centres, well away from the bilinear blend between the four texels.
    assert!(
        (at(6, 6) - Vec3::X).length() < 0.02,
        "top left {}",
        at(6, 6)
    );
    assert!(
        (at(57, 6) - Vec3::Y).length() < 0.02,
        "top right {}",
        at(57, 6)
    );
    assert!(
        (at(6, 57) - Vec3::Z).length() < 0.02,
        "bottom left {}",
        at(6, 57)
    );
    assert!(
        (at(57, 57) - Vec3::ONE).length() < 0.02,
        "bottom right {}",
        at(57, 57)
    );
}

#[test]
fn single_sided_surfaces_cull_their_backs_and_vertex_colours_tint() {
    let mut m = Material::new("white", MaterialModel::Constant { color: Vec3::ONE });
    m.double_sided = false;
    let mut obj = square(0);
    let Primitive::PolygonMesh { colors, .. } = &mut obj.primitive else {
        unreachable!()
    };
    *colors = Some(vec![glam::Vec4::new(1.0, 0.5, 0.25, 1.0); 4]);
    let mut desc = SceneDescription {
        options: options(32, 32, 2, 1.0),
        camera: front_camera(0.5),
        lights: Vec::new(),
        materials: vec![m],
        objects: vec![obj],
    };
    let (front, _) = render(&desc, 2);
    let centre = pixel(&front, 16, 16);
    assert_eq!(centre[3], 1.0);
    assert!(
        (Vec3::new(centre[0], centre[1], centre[2]) - Vec3::new(1.0, 0.5, 0.25)).length() < 1e-4,
        "{centre:?}"
    );
    // Seen from behind, the single-sided square is gone; double-sided, it is there.
    desc.camera = look_at(
        Projection::Orthographic { ymag: 0.5 },
        Vec3::new(0.0, 0.0, -10.0),
        Vec3::ZERO,
        0.1,
        100.0,
    );
    let (back, _) = render(&desc, 2);
    assert_eq!(common::alpha_sum(&back), 0.0);
    desc.materials[0].double_sided = true;
    let (back, _) = render(&desc, 2);
    assert!(common::alpha_sum(&back) > 0.9 * 32.0 * 32.0);
}

/// The grazing floor's camera: 1 m above the floor, tilted 0.12 rad down from the horizon.
fn floor_camera_to_world() -> Mat4 {
    Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0)) * Mat4::from_rotation_x(-0.12)
}

/// The checker of [`grazing_textured_plane_matches_a_supersampled_reference`] at texture
/// coordinate (s, t): texel (⌊64s⌋, ⌊64t⌋) of the repeating 64 × 64 image of 4-texel checks.
fn checker(s: f32, t: f32) -> f32 {
    let texel = |x: f32| ((x * 64.0).floor() as i64).rem_euclid(64);
    if (texel(s) / 4 + texel(t) / 4) % 2 == 0 {
        1.0
    } else {
        0.0
    }
}

/// The exact picture of the floor at 160×120: each pixel the mean of the checker over 16 × 16
/// stratified rays through it (what an ideal box-filtered render converges to), computed
/// from the camera and the floor alone, not by the renderer.
fn analytic_floor() -> Vec<f32> {
    let (w, h, n) = (160usize, 120usize, 16usize);
    let tan = (20f32).to_radians().tan();
    let to_world = floor_camera_to_world();
    let eye = to_world.transform_point3(Vec3::ZERO);
    let mut out = vec![0.0; w * h];
    for py in 0..h {
        for px in 0..w {
            let mut sum = 0.0;
            for k in 0..n * n {
                let x = (px as f32 + ((k % n) as f32 + 0.5) / n as f32) / w as f32 * 2.0 - 1.0;
                let y = 1.0 - (py as f32 + ((k / n) as f32 + 0.5) / n as f32) / h as f32 * 2.0;
                let d = to_world.transform_vector3(Vec3::new(
                    x * tan * w as f32 / h as f32,
                    y * tan,
                    -1.0,
                ));
                if d.y >= 0.0 {
                    continue;
                }
                let p = eye + d * (-eye.y / d.y);
                if p.x.abs() <= 20.0 && (-40.0..=0.0).contains(&p.z) {
                    sum += checker(p.x + 20.0, -p.z);
                }
            }
            out[py * w + px] = sum / (n * n) as f32;
        }
    }
    out
}

/// A 40 × 40 m floor tiled with a fine checker (16 × 16 checks per metre), seen from 1 m up
/// looking towards the horizon, rendered at 160×120 with `samples`² pixel samples.
fn grazing_floor(png: &Path, samples: u32) -> Vec<f32> {
    let floor = Object {
        name: "floor".into(),
        material: Some(0),
        object_to_world: static_samples(Mat4::IDENTITY),
        deformation: Vec::new(),
        primitive: Primitive::PolygonMesh {
            points: vec![
                Vec3::new(-20.0, 0.0, 0.0),
                Vec3::new(20.0, 0.0, 0.0),
                Vec3::new(20.0, 0.0, -40.0),
                Vec3::new(-20.0, 0.0, -40.0),
            ],
            face_vertex_counts: vec![4],
            face_vertex_indices: vec![0, 1, 2, 3],
            normals: None,
            // 40 repeats of the texture (which holds 16 × 16 checks) each way.
            st: Some(vec![[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]]),
            st_indices: None,
            st1: None,
            colors: None,
        },
    };
    let (w, h) = (160, 120);
    let mut camera = camera_at_origin(Projection::Perspective { yfov_deg: 40.0 }, 0.05, 100.0);
    camera.camera_to_world = static_samples(floor_camera_to_world());
    let desc = SceneDescription {
        options: options(w as u32, h as u32, samples, 1.0),
        camera,
        lights: Vec::new(),
        materials: vec![textured("checker", png)],
        objects: vec![floor],
    };
    let (frame, stats) = render(&desc, 2);
    assert!(stats.warnings.is_empty(), "{:?}", stats.warnings);
    frame.rgba.iter().map(|p| p[0]).collect()
}

#[test]
fn grazing_textured_plane_matches_a_supersampled_reference() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("checker.png");
    // 16 × 16 checks of 4 texels: far more detail than the distant floor's pixels can show.
    write_png(&png, 64, 64, |x, y| {
        if (x / 4 + y / 4) % 2 == 0 {
            [255, 255, 255, 255]
        } else {
            [0, 0, 0, 255]
        }
    });
    let image = grazing_floor(&png, 2);
    let reference = analytic_floor();
    // Aliasing is a low-frequency error (moiré): compare the two over 4 × 4-pixel blocks, where
    // the legitimate differences of sharper or softer check edges average out but a moiré of
    // black and white does not.
    let blocks = |img: &[f32]| -> Vec<f32> {
        (0..30 * 40)
            .map(|b| {
                let (bx, by) = (b % 40, b / 40);
                let mut sum = 0.0;
                for y in 0..4 {
                    for x in 0..4 {
                        sum += img[(by * 4 + y) * 160 + bx * 4 + x];
                    }
                }
                sum / 16.0
            })
            .collect()
    };
    let errors: Vec<f32> = blocks(&image)
        .iter()
        .zip(&blocks(&reference))
        .map(|(a, b)| (a - b).abs())
        .collect();
    let block_rms = (errors.iter().map(|e| e * e).sum::<f32>() / errors.len() as f32).sqrt();
    let worst = errors.iter().fold(0.0f32, |m, &e| m.max(e));
    println!("4×4-block difference: RMS {block_rms}, worst {worst}");
    // (Filtered: RMS 0.0144, worst 0.08 (0.013 and 0.06 before the probes followed the
    // footprint's anisotropy); with the texture point-sampled at its finest level:
    // RMS 0.026, worst 0.12.)
    assert!(
        block_rms < 0.02 && worst < 0.09,
        "4×4-block difference from the supersampled reference: RMS {block_rms}, worst {worst}"
    );
    // The far floor (the rows just under the horizon) is grey, not checks.
    let horizon = (0..120)
        .find(|&y| reference[y * 160 + 80] > 0.0)
        .expect("floor visible");
    let band: Vec<f32> = (horizon + 2..horizon + 12)
        .flat_map(|y| (40..120).map(move |x| (y, x)))
        .map(|(y, x)| image[y * 160 + x])
        .collect();
    let mean = band.iter().sum::<f32>() / band.len() as f32;
    let spread = band.iter().map(|v| (v - mean).abs()).fold(0.0f32, f32::max);
    assert!(
        (mean - 0.5).abs() < 0.05 && spread < 0.1,
        "far floor mean {mean}, spread {spread}"
    );
}

#[test]
fn normal_maps_tilt_the_shading_normal_along_the_texture_axes() {
    let dir = tempfile::tempdir().unwrap();
    // Tangent-space normals (0.6, 0, 0.8) (towards +s) and (0, 0.6, 0.8) (+Y of the map: up
    // the image, towards decreasing t).
    let along_s = dir.path().join("s.png");
    write_png(&along_s, 4, 4, |_, _| [204, 128, 230, 255]);
    let up = dir.path().join("up.png");
    write_png(&up, 4, 4, |_, _| [128, 204, 230, 255]);
    let radiance = |map: &Path, to_light: Vec3| {
        let mut m = Material::new("m", MaterialModel::Matte { color: Vec3::ONE });
        m.textures.normal = Some(TextureRef::new(ImageSource::File(map.to_path_buf())));
        let desc = SceneDescription {
            options: options(16, 16, 2, 1.0),
            camera: front_camera(0.5),
            lights: vec![reyes_scene::Light::Distant {
                direction: -to_light,
                irradiance: 1.0,
                color: Vec3::ONE,
                shadows: false,
            }],
            materials: vec![m],
            objects: vec![square(0)],
        };
        let (frame, stats) = render(&desc, 2);
        assert!(stats.warnings.is_empty(), "{:?}", stats.warnings);
        pixel(&frame, 8, 8)[0]
    };
    let byte = |v: u8| v as f32 / 255.0 * 2.0 - 1.0;
    let mapped = |x: u8, y: u8| Vec3::new(byte(x), byte(y), byte(230)).normalize();
    let pi = std::f32::consts::PI;
    // The square's s runs along +X and its t down −Y (see `square`).
    for (map, normal) in [(&along_s, mapped(204, 128)), (&up, mapped(128, 204))] {
        for to_light in [
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(-1.0, 0.0, 1.0),
            Vec3::new(0.0, 1.0, 1.0),
            Vec3::new(0.0, -1.0, 1.0),
        ] {
            let l = to_light.normalize();
            let want = normal.dot(l).max(0.0) / pi;
            let got = radiance(map, l);
            assert!(
                (got - want).abs() < 0.01,
                "{}: light towards {l}: {got}, want {want}",
                map.display()
            );
        }
    }
}

#[test]
fn material_displacement_moves_the_surface_along_its_normal_in_object_units() {
    let dir = tempfile::tempdir().unwrap();
    // Left half 0, right half 1 (linear, red channel).
    let png = dir.path().join("step.png");
    write_png(&png, 8, 8, |x, _| {
        if x < 4 {
            [0, 0, 0, 255]
        } else {
            [255, 0, 0, 255]
        }
    });
    let mut m = Material::new("m", MaterialModel::Constant { color: Vec3::ONE });
    let mut square = square(0);
    // Scaled by 2 about the origin: object units are 2 world units.
    square.object_to_world = static_samples(Mat4::from_scale(Vec3::splat(2.0)));
    let depth = |m: &Material| {
        let desc = SceneDescription {
            options: options(32, 32, 2, 1.0),
            camera: front_camera(1.0),
            lights: Vec::new(),
            materials: vec![m.clone()],
            objects: vec![square.clone()],
        };
        let (frame, stats) = render(&desc, 2);
        assert_eq!(stats.displacement_bound_exceeded, 0);
        (frame.depth[16 * 32 + 4], frame.depth[16 * 32 + 27])
    };
    let flat = depth(&m);
    assert!(
        (flat.0 - 10.0).abs() < 1e-4 && (flat.1 - 10.0).abs() < 1e-4,
        "{flat:?}"
    );
    // A constant 0.1 + 2 × 0.05 = 0.2 object units towards the camera (+Z): 0.4 nearer.
    m.displacement = Some(reyes_scene::DisplacementDesc {
        amount: 0.05,
        texture: None,
        scale: 2.0,
        offset: 0.1,
        bound: 0.2,
    });
    let moved = depth(&m);
    assert!(
        (moved.0 - 9.6).abs() < 1e-3 && (moved.1 - 9.6).abs() < 1e-3,
        "{moved:?}"
    );
    // From a texture: the right half moves 0.25 object units, the left half stays.
    let mut map = TextureRef::new(ImageSource::File(png));
    map.wrap = [Wrap::Clamp; 2];
    m.displacement = Some(reyes_scene::DisplacementDesc {
        amount: 0.0,
        texture: Some(map),
        scale: 0.25,
        offset: 0.0,
        bound: 0.25,
    });
    let stepped = depth(&m);
    assert!(
        (stepped.0 - 10.0).abs() < 1e-3 && (stepped.1 - 9.5).abs() < 1e-3,
        "{stepped:?}"
    );
}
