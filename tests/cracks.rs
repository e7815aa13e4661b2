//! No cracks: surfaces made of many primitives, diced at different rates where they meet,
//! show no background through their seams, even seen at grazing angles, at shading rates 1, 4
//! and 0.25.
//!
//! Criterion: the silhouette is the set of pixels with alpha > 0; its holes are filled (the
//! background is flood-filled from the image border, 4-connected, through pixels of alpha 0;
//! every pixel not reached is inside); the result is eroded by 2 pixels; every remaining pixel
//! must have alpha ≥ 0.999, i.e. every one of its samples hit. With a constant white material
//! on black, a crack is a pixel inside the silhouette that some sample sees through.
//!
//! Surfaces are two-sided, so a crack in the near side of a *closed* object shows the inside of
//! its far side, which covers the sample just as well: on closed objects the criterion only
//! catches cracks whose line of sight leaves the object. Each closed object is therefore also
//! checked as the open shell of its parts that face the camera, where every crack shows the
//! background, and `checker_finds_a_planted_crack` shows that the check does fail on a real
//! seam gap of a fraction of a pixel.

mod common;

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use common::{look_at, object, options, render, white_scene};
use glam::{Mat4, Quat, Vec3};
use reyes::film::Image;
use reyes_importers::defaults::z_up_to_y_up;
use reyes_scene::{Basis, Object, Primitive, Projection, SceneDescription};

const WIDTH: u32 = 320;
const HEIGHT: u32 = 240;
const RATES: [f32; 3] = [1.0, 4.0, 0.25];

/// A white-on-black scene of `objects` at the checks' size, `pixel_samples` per axis, through a
/// 40° perspective camera at `eye` looking at `target` with clipping depths `near` to 100.
fn view_scene(
    eye: Vec3,
    target: Vec3,
    near: f32,
    pixel_samples: u32,
    objects: Vec<Object>,
) -> SceneDescription {
    let camera = look_at(
        Projection::Perspective { yfov_deg: 40.0 },
        eye,
        target,
        near,
        100.0,
    );
    white_scene(options(WIDTH, HEIGHT, pixel_samples, 1.0), camera, objects)
}

/// Pixels inside the hole-filled silhouette, eroded by `erode` pixels.
fn interior(frame: &Image, erode: usize) -> Vec<bool> {
    let (w, h) = (frame.width, frame.height);
    let empty = |k: usize| frame.rgba[k][3] == 0.0;
    let mut outside = vec![false; w * h];
    let mut queue = VecDeque::new();
    for y in 0..h {
        for x in 0..w {
            if (x == 0 || y == 0 || x == w - 1 || y == h - 1) && empty(y * w + x) {
                outside[y * w + x] = true;
                queue.push_back((x, y));
            }
        }
    }
    while let Some((x, y)) = queue.pop_front() {
        let mut visit = |nx: usize, ny: usize| {
            let k = ny * w + nx;
            if !outside[k] && empty(k) {
                outside[k] = true;
                queue.push_back((nx, ny));
            }
        };
        if x > 0 {
            visit(x - 1, y);
        }
        if x + 1 < w {
            visit(x + 1, y);
        }
        if y > 0 {
            visit(x, y - 1);
        }
        if y + 1 < h {
            visit(x, y + 1);
        }
    }
    let e = erode as isize;
    (0..w * h)
        .map(|k| {
            let (x, y) = ((k % w) as isize, (k / w) as isize);
            (-e..=e).all(|dy| {
                (-e..=e).all(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    nx >= 0
                        && ny >= 0
                        && nx < w as isize
                        && ny < h as isize
                        && !outside[ny as usize * w + nx as usize]
                })
            })
        })
        .collect()
}

/// Writes the frame's alpha with the crack pixels in red, for a failing test's evidence.
fn save_evidence(frame: &Image, cracks: &[(usize, usize, f32)], name: &str) -> PathBuf {
    let mut img = image::RgbImage::new(frame.width as u32, frame.height as u32);
    for (k, p) in frame.rgba.iter().enumerate() {
        let v = (p[3].clamp(0.0, 1.0) * 255.0) as u8;
        img.put_pixel(
            (k % frame.width) as u32,
            (k / frame.width) as u32,
            image::Rgb([v; 3]),
        );
    }
    for &(x, y, _) in cracks {
        img.put_pixel(x as u32, y as u32, image::Rgb([255, 0, 0]));
    }
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.png"));
    img.save(&path).expect("write evidence image");
    path
}

/// What one crack check found.
struct Report {
    name: String,
    covered: usize,
    checked: usize,
    cracks: Vec<(usize, usize, f32)>,
    frame: Image,
}

/// Renders `desc` and finds the pixels inside the eroded silhouette that some sample misses.
fn find_cracks(desc: &SceneDescription, name: &str) -> Report {
    let (frame, stats) = render(desc, 2);
    let inside = interior(&frame, 2);
    let covered = frame.rgba.iter().filter(|p| p[3] > 0.0).count();
    let checked = inside.iter().filter(|&&b| b).count();
    let cracks: Vec<(usize, usize, f32)> = inside
        .iter()
        .enumerate()
        .filter(|&(k, &b)| b && frame.rgba[k][3] < 0.999)
        .map(|(k, _)| (k % frame.width, k / frame.width, frame.rgba[k][3]))
        .collect();
    println!(
        "{name}: {covered} pixels covered, {checked} checked, {} cracked; {} grids, {} \
         micropolygons",
        cracks.len(),
        stats.grids,
        stats.micropolygons
    );
    Report {
        name: name.to_string(),
        covered,
        checked,
        cracks,
        frame,
    }
}

/// Renders every view at every shading rate and fails with all the failures at once.
fn check_all(views: &[(&str, SceneDescription)], min_checked: usize) {
    let mut failures = Vec::new();
    for (name, desc) in views {
        for rate in RATES {
            let mut desc = desc.clone();
            desc.options.shading_rate = rate;
            let r = find_cracks(&desc, &format!("{name}-rate-{rate}"));
            assert!(
                r.checked >= min_checked,
                "{}: only {} interior pixels checked (of {} covered; want ≥ {min_checked}): \
                 the view misses the object",
                r.name,
                r.checked,
                r.covered
            );
            if !r.cracks.is_empty() {
                let evidence = save_evidence(&r.frame, &r.cracks, &r.name);
                failures.push(format!(
                    "{}: {} of {} interior pixels have alpha < 0.999 (first: {:?}); alpha \
                     image with the cracks in red: {}",
                    r.name,
                    r.cracks.len(),
                    r.checked,
                    &r.cracks[..r.cracks.len().min(6)],
                    evidence.display()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A teapot patch: its index in teapot.bpt and its 16-point Bezier control net.
type Patch = (usize, Vec<Vec3>);

/// The four sides of a 16-point Bezier net (v = 0, u = 1, v = 1, u = 0).
fn sides(net: &[Vec3]) -> [[Vec3; 4]; 4] {
    let row = |j: usize| std::array::from_fn(|i| net[4 * j + i]);
    let col = |i: usize| std::array::from_fn(|j| net[4 * j + i]);
    [row(0), col(3), row(3), col(0)]
}

/// The teapot's rim, body and bottom (no lid, knob, handle or spout) as (index in the file,
/// control net), Z-up as in the file. Checks that the selection is what it claims to be.
fn teapot_body() -> Vec<Patch> {
    let path = common::scene_path("teapot.bpt");
    let points = reyes_importers::patches::read_bpt(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(points.len(), 32 * 16, "teapot.bpt should hold 32 patches");
    let patches: Vec<&[Vec3]> = points.chunks_exact(16).collect();
    let radius = |p: &Vec3| p.truncate().length();
    let max_r = |net: &[Vec3]| net.iter().map(radius).fold(0.0f32, f32::max);
    let min_z = |net: &[Vec3]| net.iter().map(|p| p.z).fold(f32::INFINITY, f32::min);
    let max_z = |net: &[Vec3]| net.iter().map(|p| p.z).fold(f32::NEG_INFINITY, f32::max);
    // Rim 0–3 (z 2.4–2.53, r 1.4–1.5), body 4–11 (z 0.15–2.4, r ≤ 2), bottom 28–31
    // (z 0–0.15); handle 12–15 and spout 16–19 reach r = 3 and more; lid and knob 20–27 lie
    // at z ≥ 2.4 inside r = 1.3. (Control points of a Bezier quarter circle of radius r lie
    // out to 1.15 r.)
    let body: Vec<usize> = (0..12).chain(28..32).collect();
    for (k, net) in patches.iter().enumerate() {
        let lid = min_z(net) >= 2.4 && max_r(net) <= 1.5;
        if body.contains(&k) {
            assert!(
                max_r(net) <= 2.3 && max_z(net) <= 2.54 && !lid,
                "patch {k} is not part of the body"
            );
        } else {
            let handle_or_spout = max_r(net) > 2.5;
            assert!(
                handle_or_spout || lid,
                "patch {k} looks like part of the body"
            );
        }
    }
    // The selection is closed apart from the opening under the lid: every side is shared by
    // exactly two selected patches, except the rim's inner circle (r = 1.4, z = 2.4) and the
    // bottom's degenerate sides at its centre.
    let key = |s: &[Vec3; 4]| {
        let f: Vec<[f32; 3]> = s.iter().map(|p| p.to_array()).collect();
        let r: Vec<[f32; 3]> = s.iter().rev().map(|p| p.to_array()).collect();
        if f <= r {
            format!("{f:?}")
        } else {
            format!("{r:?}")
        }
    };
    let mut count = std::collections::HashMap::<String, usize>::new();
    for &k in &body {
        for s in sides(patches[k]) {
            *count.entry(key(&s)).or_default() += 1;
        }
    }
    for &k in &body {
        for s in sides(patches[k]) {
            let degenerate = s.iter().all(|p| *p == s[0]);
            let opening = s.iter().all(|p| (p.z - 2.4).abs() < 1e-6)
                && (radius(&s[0]) - 1.4).abs() < 1e-4
                && (radius(&s[3]) - 1.4).abs() < 1e-4;
            assert!(
                degenerate || opening || count[&key(&s)] == 2,
                "patch {k}: side {s:?} is not shared with exactly one other body patch"
            );
        }
    }
    body.iter().map(|&k| (k, patches[k].to_vec())).collect()
}

/// The body's front half: the patches on the file's −y side, which face world +z.
fn teapot_front_half() -> Vec<Patch> {
    let half: Vec<_> = teapot_body()
        .into_iter()
        .filter(|(_, net)| net.iter().all(|p| p.y <= 1e-6))
        .collect();
    let indices: Vec<usize> = half.iter().map(|(k, _)| *k).collect();
    assert_eq!(
        indices,
        [0, 1, 4, 5, 8, 9, 30, 31],
        "front half of the body"
    );
    half
}

fn teapot_view(patches: &[Patch], eye: Vec3, target: Vec3) -> SceneDescription {
    let primitive = Primitive::BicubicPatches {
        u_basis: Basis::Bezier,
        v_basis: Basis::Bezier,
        points: patches.iter().flat_map(|(_, net)| net.clone()).collect(),
    };
    view_scene(
        eye,
        target,
        0.1,
        4,
        vec![object("teapot-body", 0, z_up_to_y_up(), primitive)],
    )
}

/// Eye at `distance` from the y axis, `azimuth_deg` round from +z towards +x, at height `y`.
fn orbit(distance: f32, azimuth_deg: f32, y: f32) -> Vec3 {
    let a = azimuth_deg.to_radians();
    Vec3::new(distance * a.sin(), y, distance * a.cos())
}

// World (Y-up): the rim/body seam is the circle r = 1.5 at y = 2.4 (the rim's top at 2.53), the
// body/lower-body seam the circle r = 2 at y = 0.9, the bottom spans y 0–0.15.
const TARGET: Vec3 = Vec3::new(0.0, 1.25, 0.0);

/// The teapot's body, closed and as the open shell of its front half, each seen from three
/// grazing views: (name, patches, eye).
#[test]
fn teapot_body_and_front_half_have_no_cracks() {
    let (body, half) = (teapot_body(), teapot_front_half());
    let views: [(&str, &[Patch], Vec3); 6] = [
        // Eye just above the plane of the rim: the rim and the top of the body are seen edge on.
        ("teapot-rim-plane", &body, orbit(6.5, 30.0, 2.45)),
        // Eye in the plane of the widest circle, where the side is vertical: the body's side is
        // seen nearly edge on all round the silhouette.
        ("teapot-side-edge-on", &body, orbit(6.5, -50.0, 0.92)),
        // Eye just below the bottom's lowest point: the bottom disc almost edge on.
        ("teapot-bottom-plane", &body, orbit(6.5, 75.0, -0.03)),
        ("teapot-half-rim-plane", &half, orbit(6.5, 12.0, 2.45)),
        ("teapot-half-side-edge-on", &half, orbit(6.5, -10.0, 0.92)),
        // From below and in front: the bottom's four patches meeting at its centre.
        ("teapot-half-from-below", &half, orbit(5.0, 5.0, -3.0)),
    ];
    let views: Vec<(&str, SceneDescription)> = views
        .into_iter()
        .map(|(name, patches, eye)| (name, teapot_view(patches, eye, TARGET)))
        .collect();
    check_all(&views, 10_000);
}

/// The check is not vacuous: shrinking one patch of the front half by 1% towards its centre
/// opens a seam gap of a fraction of a pixel, and the check must find it.
#[test]
fn checker_finds_a_planted_crack() {
    let mut half = teapot_front_half();
    let (_, net) = half.iter_mut().find(|(k, _)| *k == 5).expect("patch 5");
    let centre = net.iter().copied().sum::<Vec3>() / 16.0;
    for p in net.iter_mut() {
        *p = centre + (*p - centre) * 0.99;
    }
    let desc = teapot_view(&half, orbit(6.5, -10.0, 0.92), TARGET);
    let r = find_cracks(&desc, "teapot-half-planted-crack");
    let evidence = save_evidence(&r.frame, &r.cracks, &r.name);
    assert!(r.checked > 10_000, "only {} pixels checked", r.checked);
    assert!(
        r.cracks.len() >= 20,
        "a 1% shrink of patch 5 should open a visible gap, but only {} pixels were flagged \
         (alpha image: {})",
        r.cracks.len(),
        evidence.display()
    );
}

/// A cube of side 2 whose faces are 3×3 grids of cells sharing their vertices (no
/// T-junctions); two cells in three are split into two triangles, along alternating diagonals.
/// Only the faces whose outward normal passes `keep` are made (all six: a closed cube).
fn split_cube(keep: impl Fn(Vec3) -> bool) -> Primitive {
    const N: i32 = 3;
    let mut points: Vec<Vec3> = Vec::new();
    let mut index = std::collections::HashMap::<[i32; 3], u32>::new();
    let mut vertex = |g: [i32; 3]| -> u32 {
        *index.entry(g).or_insert_with(|| {
            points.push(Vec3::new(g[0] as f32, g[1] as f32, g[2] as f32) * (2.0 / N as f32) - 1.0);
            (points.len() - 1) as u32
        })
    };
    let (mut counts, mut indices) = (Vec::new(), Vec::new());
    // Each face: outward axis `a` with side s (0 or N), and two in-face axes (b, c) with
    // b × c pointing outward for s = N (so the faces are counter-clockwise from outside).
    for (a, b, c) in [(0, 1, 2), (1, 2, 0), (2, 0, 1)] {
        for s in [0, N] {
            let mut normal = Vec3::ZERO;
            normal[a] = if s == N { 1.0 } else { -1.0 };
            if !keep(normal) {
                continue;
            }
            for i in 0..N {
                for j in 0..N {
                    let at = |di: i32, dj: i32| {
                        let mut g = [0; 3];
                        g[a] = s;
                        g[b] = i + di;
                        g[c] = j + dj;
                        g
                    };
                    let mut quad = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)];
                    if s == 0 {
                        quad.reverse();
                    }
                    let q = quad.map(&mut vertex);
                    match (i + j + a as i32) % 3 {
                        0 => {
                            counts.push(4);
                            indices.extend_from_slice(&q);
                        }
                        1 => {
                            counts.extend_from_slice(&[3, 3]);
                            indices.extend_from_slice(&[q[0], q[1], q[2], q[0], q[2], q[3]]);
                        }
                        _ => {
                            counts.extend_from_slice(&[3, 3]);
                            indices.extend_from_slice(&[q[0], q[1], q[3], q[1], q[2], q[3]]);
                        }
                    }
                }
            }
        }
    }
    Primitive::PolygonMesh {
        points,
        face_vertex_counts: counts,
        face_vertex_indices: indices,
        normals: None,
        st: None,
        st_indices: None,
        st1: None,
        colors: None,
    }
}

/// The cube turned 20° about y, seen from `eye` (given in the cube's own frame); `front_only`
/// keeps only the faces that face the eye.
fn cube_view(eye_in_cube_space: Vec3, front_only: bool) -> SceneDescription {
    let turn = Mat4::from_quat(Quat::from_rotation_y(20f32.to_radians()));
    let eye = turn.transform_point3(eye_in_cube_space);
    // A face with outward normal n faces the eye when the eye is beyond its plane (n·e > 1).
    let cube = split_cube(|n| !front_only || n.dot(eye_in_cube_space) > 1.0);
    if let Primitive::PolygonMesh { points, .. } = &cube {
        if !front_only {
            assert_eq!(
                points.len(),
                56,
                "a 3×3×3 cube surface has 56 distinct vertices"
            );
        }
    }
    view_scene(
        eye,
        Vec3::ZERO,
        0.1,
        4,
        vec![object("split-cube", 0, turn, cube)],
    )
}

#[test]
fn split_polygon_cube_has_no_cracks() {
    // Just above the top face's plane and just outside the plane of the +x face: both are seen
    // at grazing angles, the +z face head on.
    let grazing = Vec3::new(1.06, 1.04, 4.5);
    // Nearly along a diagonal, low: three faces, the top one grazing.
    let corner = Vec3::new(3.4, 1.08, 3.1);
    let views = [
        ("cube-grazing-top-and-side", cube_view(grazing, false)),
        ("cube-grazing-corner", cube_view(corner, false)),
        (
            "cube-front-faces-grazing-top-and-side",
            cube_view(grazing, true),
        ),
        ("cube-front-faces-grazing-corner", cube_view(corner, true)),
    ];
    check_all(&views, 5_000);
}

#[test]
fn cornell_boxes_have_no_cracks() {
    let mut desc = common::load(&common::scene_path("cornell-box.json"));
    let boxes: Vec<_> = desc
        .objects
        .drain(..)
        .filter(|o| o.name.ends_with("-box"))
        .map(|mut o| {
            o.material = Some(0);
            o
        })
        .collect();
    assert_eq!(
        boxes.len(),
        2,
        "cornell-box.json should have a short and a tall box"
    );
    // The boxes' patches that face `eye`: a patch faces it when its normal, turned away from
    // the box's centre (0, 0.5, 0) in object space, points towards the eye.
    let facing = |eye: Vec3| -> Vec<_> {
        boxes
            .iter()
            .map(|o| {
                let mut o = o.clone();
                let eye_obj = o.object_to_world[0].value.inverse().transform_point3(eye);
                if let Primitive::BilinearPatches { points } = &mut o.primitive {
                    *points = points
                        .chunks_exact(4)
                        .filter(|c| {
                            let centre = (c[0] + c[1] + c[2] + c[3]) / 4.0;
                            let mut n = (c[1] - c[0]).cross(c[2] - c[0]);
                            if n.dot(centre - Vec3::new(0.0, 0.5, 0.0)) < 0.0 {
                                n = -n;
                            }
                            n.dot(eye_obj - centre) > 0.0
                        })
                        .flatten()
                        .copied()
                        .collect();
                } else {
                    panic!("the Cornell boxes should be bilinear patches");
                }
                o
            })
            .collect()
    };
    let view = |eye: Vec3, target: Vec3, front_only: bool| {
        view_scene(
            eye,
            target,
            0.1,
            4,
            if front_only {
                facing(eye)
            } else {
                boxes.clone()
            },
        )
    };
    // Just above the short box's top (y = 1.65): its top face is grazing.
    let (top_eye, top_target) = (Vec3::new(4.6, 1.7, 3.2), Vec3::new(2.8, 1.3, -2.7));
    // Low and from the side: the boxes' side faces at grazing angles.
    let (side_eye, side_target) = (Vec3::new(8.5, 0.9, -1.0), Vec3::new(2.8, 1.2, -2.7));
    let views = [
        ("cornell-boxes-short-top", view(top_eye, top_target, false)),
        ("cornell-boxes-low-side", view(side_eye, side_target, false)),
        (
            "cornell-boxes-front-faces-short-top",
            view(top_eye, top_target, true),
        ),
        (
            "cornell-boxes-front-faces-low-side",
            view(side_eye, side_target, true),
        ),
    ];
    check_all(&views, 5_000);
}

/// A control cage of `cages` (the shared OpenSubdiv control cages) as a subdivision mesh (tags
/// applied), framed from direction `dir`: the eye and the centre looked at. Unless `keep_all`, every face facing away from the eye is made a hole,
/// so the rest is an open shell whose cracks show the background.
fn open_subdivision_shell(
    cages: &Path,
    file: &str,
    dir: Vec3,
    keep_all: bool,
) -> (Primitive, Vec3, Vec3) {
    use reyes_importers::subdivision::Subdivision;
    let path = cages.join(file);
    let options = reyes_importers::LoadOptions {
        subdivision: Subdivision::CatmullClark,
        ..Default::default()
    };
    let (scene, _) = reyes_importers::load_scene_with(&path, &options).expect("cage loads");
    let Primitive::SubdivisionMesh(mut mesh) = scene.objects[0].primitive.clone() else {
        panic!("{file} is not a subdivision mesh");
    };
    let (lo, hi) = mesh.points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let centre = (lo + hi) * 0.5;
    let eye = centre + dir.normalize() * (hi - lo).length() * 1.3;
    let mut start = 0usize;
    for (f, &c) in mesh.face_vertex_counts.iter().enumerate() {
        let v: Vec<Vec3> = mesh.face_vertex_indices[start..start + c as usize]
            .iter()
            .map(|&i| mesh.points[i as usize])
            .collect();
        start += c as usize;
        let mid = v.iter().copied().sum::<Vec3>() / c as f32;
        let n = (0..v.len()).fold(Vec3::ZERO, |n, k| n + v[k].cross(v[(k + 1) % v.len()]));
        // Holes where the face turns from the eye (keeping a margin for the limit surface,
        // which bulges past its cage faces).
        let away = n.normalize_or_zero().dot((eye - mid).normalize()) < 0.3;
        if !keep_all && away && !mesh.holes.contains(&(f as u32)) {
            mesh.holes.push(f as u32);
        }
    }
    (Primitive::SubdivisionMesh(mesh), eye, centre)
}

#[test]
fn subdivision_surfaces_have_no_cracks() {
    // Extraordinary vertices (cube), creases and corners (cube_creases1), n-gons and triangles
    // (pyramid), and boundaries (flap, tent): patches of every depth and end caps meet. (The
    // open-shell trick needs convex cages; concave ones are rendered by tests/subdivision.rs.)
    let Some(assets) = common::shared("assets") else {
        return;
    };
    let cages = assets.join("obj/opensubdiv/control_cages");
    let mut views = Vec::new();
    for (file, dir, keep_all) in [
        ("catmark_cube.obj", Vec3::new(2.0, 1.6, 2.4), false),
        ("catmark_cube_creases1.obj", Vec3::new(2.0, 1.6, 2.4), false),
        ("catmark_pyramid.obj", Vec3::new(1.5, 2.0, 2.2), false),
        ("catmark_flap.obj", Vec3::new(1.0, 0.6, 0.3), true),
        ("catmark_tent.obj", Vec3::new(0.6, 1.0, 0.8), true),
    ] {
        let (shell, eye, centre) = open_subdivision_shell(&cages, file, dir, keep_all);
        let o = object("shell", 0, Mat4::IDENTITY, shell);
        views.push((file, view_scene(eye, centre, 0.01, 2, vec![o])));
    }
    check_all(&views, 300);
}
