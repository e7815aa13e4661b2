//! Subdivision surfaces: the patches agree with OpenSubdiv, converge to its refinement, keep
//! sharp creases straight, carry face-varying st, and every OpenSubdiv control cage renders.

mod common;

use std::path::{Path, PathBuf};

use glam::Vec3;
use reyes::scene::subdivision::{bezier_net, patch_table};
use reyes_importers::subdivision::Subdivision;
use reyes_importers::{load_scene_with, LoadOptions};
use reyes_scene::{Primitive, SubdivisionMesh};

/// The shared OpenSubdiv control cages, or `None` (noted on stderr) when the shared assets are
/// missing, so the tests reading them skip.
fn cages() -> Option<PathBuf> {
    common::shared("assets").map(|a| a.join("obj/opensubdiv/control_cages"))
}

/// The first object of an OBJ file as a subdivision mesh (tags applied).
fn cage(path: &Path) -> SubdivisionMesh {
    let options = LoadOptions {
        subdivision: Subdivision::CatmullClark,
        ..Default::default()
    };
    let (scene, _) = load_scene_with(path, &options).unwrap_or_else(|e| panic!("{e}"));
    match &scene.objects[0].primitive {
        Primitive::SubdivisionMesh(m) => m.clone(),
        other => panic!("{}: {}", path.display(), other.type_name()),
    }
}

/// Cubic Bernstein weights and derivatives.
fn bernstein(t: f32) -> ([f32; 4], [f32; 4]) {
    let s = 1.0 - t;
    (
        [s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t],
        [
            -3.0 * s * s,
            3.0 * s * (s - 2.0 * t),
            3.0 * t * (2.0 * s - t),
            3.0 * t * t,
        ],
    )
}

/// Position and local derivatives of a Bezier net at (u, v).
fn eval(net: &[Vec3; 16], u: f32, v: f32) -> (Vec3, Vec3, Vec3) {
    let (bu, du) = bernstein(u);
    let (bv, dv) = bernstein(v);
    let mut r = (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
    for j in 0..4 {
        for i in 0..4 {
            let p = net[4 * j + i];
            r.0 += p * bu[i] * bv[j];
            r.1 += p * du[i] * bv[j];
            r.2 += p * bu[i] * dv[j];
        }
    }
    r
}

fn v3(a: [f32; 3]) -> Vec3 {
    Vec3::from_array(a)
}

fn obj_points(path: &Path) -> Vec<Vec3> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|r| {
            let c: Vec<f32> = r.split_whitespace().map(|x| x.parse().unwrap()).collect();
            Vec3::new(c[0], c[1], c[2])
        })
        .collect()
}

/// Dense samples of the limit surface as the renderer dices it.
fn surface_samples(mesh: &SubdivisionMesh, n: usize) -> Vec<Vec3> {
    let table = patch_table(mesh).unwrap();
    let mut out = Vec::new();
    for patch in table.patches() {
        let net = bezier_net(table.points(), patch);
        for j in 0..=n {
            for i in 0..=n {
                out.push(eval(&net, i as f32 / n as f32, j as f32 / n as f32).0);
            }
        }
    }
    out
}

fn nearest(samples: &[Vec3], p: Vec3) -> f32 {
    samples
        .iter()
        .map(|s| s.distance_squared(p))
        .fold(f32::INFINITY, f32::min)
        .sqrt()
}

#[test]
fn patches_agree_with_opensubdiv_evaluation_and_limit_stencils() {
    let Some(cages) = cages() else {
        return;
    };
    for file in [
        "catmark_cube_creases1.obj",
        "catmark_pyramid.obj",
        "catmark_flap.obj",
        "catmark_edgeonly.obj",
    ] {
        let mesh = cage(&cages.join(file));
        let table = patch_table(&mesh).unwrap();
        let mut stencil_checked = 0;
        for (i, patch) in table.patches().iter().enumerate() {
            let net = bezier_net(table.points(), patch);
            let [s0, s1, t0, t1] = patch.domain();
            for (u, v) in [(0.0, 0.0), (0.3, 0.7), (1.0, 0.5), (0.5, 1.0)] {
                let (s, t) = (s0 + (s1 - s0) * u, t0 + (t1 - t0) * v);
                let (p, du, dv) = eval(&net, u, v);
                let osd = table.eval(i, s, t).unwrap();
                assert!(
                    p.distance(v3(osd.p)) < 1e-4,
                    "{file} patch {i} ({u},{v}): {p} vs OpenSubdiv {:?}",
                    osd.p
                );
                // Derivatives point the same way (OpenSubdiv scales those of n-gon sub-faces by
                // the base face's parameter, so lengths are compared as a ratio).
                let (od, ot) = (v3(osd.ds), v3(osd.dt));
                let same = |a: Vec3, b: Vec3| {
                    a.length() < 1e-6 || a.normalize().dot(b.normalize()) > 0.9999
                };
                assert!(
                    same(du, od) && same(dv, ot),
                    "{file} patch {i} {patch:?}: derivatives"
                );
                let ratio = |a: Vec3, b: Vec3| a.length() / b.length().max(1e-12);
                if du.length() > 1e-4 && dv.length() > 1e-4 {
                    assert!((ratio(du, od) / ratio(dv, ot) - 1.0).abs() < 1e-3);
                }
                // Regular patches away from end caps: the limit stencils (a patch table of
                // OpenSubdiv's own making) give the same point and normal.
                if patch.regular && stencil_checked < 40 {
                    let l = table.limit_stencil(patch.ptex_face, s, t).unwrap();
                    assert!(
                        p.distance(v3(l.p)) < 1e-4,
                        "{file} patch {i}: limit stencil"
                    );
                    let n = du.cross(dv).normalize();
                    let ln = v3(l.ds).cross(v3(l.dt)).normalize();
                    assert!(n.dot(ln) > 0.9999, "{file} patch {i}: normal {n} vs {ln}");
                    stencil_checked += 1;
                }
            }
        }
        assert!(stencil_checked > 0, "{file}: no regular patch checked");
    }
}

#[test]
fn limit_surface_is_approached_by_the_refinement_levels() {
    let Some(assets) = common::shared("assets") else {
        return;
    };
    let cages = assets.join("obj/opensubdiv/control_cages");
    let baseline = assets.join("obj/opensubdiv/hbr_baseline");
    let mut checked = 0;
    for entry in std::fs::read_dir(&baseline).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        // The baselines' cages are the control_cages files; bilinear_cube is not Catmull-Clark.
        let Some(shape) = name.strip_suffix("_level0.obj") else {
            continue;
        };
        if shape.starts_with("bilinear") {
            continue;
        }
        let file = cages.join(format!("{shape}.obj"));
        let mut mesh = cage(&file);
        // OpenSubdiv's regression shapes default to edge-only boundaries (ours, as USD's, is
        // edge-and-corner).
        if !std::fs::read_to_string(&file)
            .unwrap()
            .contains("t interpolateboundary")
        {
            mesh.interpolate_boundary = reyes_scene::InterpolateBoundary::EdgeOnly;
        }
        let (lo, hi) = mesh.points.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        let diag = (hi - lo).length();
        let samples = surface_samples(&mesh, 12);
        let mean = |level: u32| {
            let pts = obj_points(&baseline.join(format!("{shape}_level{level}.obj")));
            let d: Vec<f32> = pts.iter().map(|&p| nearest(&samples, p)).collect();
            (
                d.iter().sum::<f32>() / d.len() as f32 / diag,
                d.iter().copied().fold(0.0, f32::max) / diag,
            )
        };
        let (mean1, _) = mean(1);
        let (mean2, max2) = mean(2);
        println!("{shape}: level 1 mean {mean1:.4}, level 2 mean {mean2:.4} max {max2:.4}");
        assert!(
            max2 < 0.05,
            "{shape}: a level-2 point is {max2} diagonals off the surface"
        );
        assert!(
            mean2 < 0.01,
            "{shape}: level 2 is {mean2} diagonals off on average"
        );
        checked += 1;
    }
    assert!(checked >= 14, "only {checked} baseline shapes checked");
}

#[test]
fn an_infinitely_sharp_crease_with_sharp_ends_stays_straight() {
    let Some(cages) = cages() else {
        return;
    };
    let mut mesh = cage(&cages.join("catmark_cube.obj"));
    let [a, b] = [mesh.face_vertex_indices[0], mesh.face_vertex_indices[1]];
    mesh.creases = vec![([a, b], 10.0)];
    mesh.corners = vec![(a, 10.0), (b, 10.0)];
    let (pa, pb) = (mesh.points[a as usize], mesh.points[b as usize]);
    let line = (pb - pa).normalize();
    let off_line = |p: Vec3| (p - pa - line * (p - pa).dot(line)).length();
    let table = patch_table(&mesh).unwrap();
    let mut covered = 0.0;
    for patch in table.patches() {
        let net = bezier_net(table.points(), patch);
        for side in [
            [0, 1, 2, 3],
            [3, 7, 11, 15],
            [12, 13, 14, 15],
            [0, 4, 8, 12],
        ] {
            let (p0, p3) = (net[side[0]], net[side[3]]);
            if off_line(p0) < 1e-4 && off_line(p3) < 1e-4 {
                for k in 0..=16 {
                    let t = k as f32 / 16.0;
                    let (w, _) = bernstein(t);
                    let p: Vec3 = (0..4).map(|i| net[side[i]] * w[i]).sum();
                    assert!(
                        off_line(p) < 1e-5,
                        "crease bends: {p} is {} off",
                        off_line(p)
                    );
                }
                covered += p0.distance(p3);
            }
        }
    }
    // Both faces along the edge have sides on it.
    let length = pa.distance(pb);
    assert!(
        (covered - 2.0 * length).abs() < 1e-3 * length,
        "{covered} of {length} covered"
    );
    // Without the crease the edge bulges.
    let mut smooth = mesh.clone();
    smooth.creases.clear();
    smooth.corners.clear();
    let samples = surface_samples(&smooth, 8);
    assert!(nearest(&samples, (pa + pb) * 0.5) > 0.05 * length);
}

#[test]
fn face_varying_st_follows_the_texture_seams_of_spot() {
    let Some(assets) = common::shared("assets") else {
        return;
    };
    let path = &assets.join("obj/spot/spot_quadrangulated.obj");
    let mesh = cage(path);
    let st = mesh.st.as_ref().expect("spot has texture coordinates");
    let st_indices = mesh.st_indices.as_ref().expect("welded: face-varying st");
    assert!(
        st.len() > mesh.points.len(),
        "seams: more st values than points"
    );
    assert_eq!(st_indices.len(), mesh.face_vertex_indices.len());
    let table = patch_table(&mesh).unwrap();
    let mut inside = 0;
    for (i, patch) in table.patches().iter().enumerate() {
        let [s0, s1, t0, t1] = patch.domain();
        for (s, t) in [(s0, t0), (s1, t1), ((s0 + s1) / 2.0, (t0 + t1) / 2.0)] {
            let v = table.eval_st(i, s, t).expect("st");
            assert!(v.iter().all(|x| x.is_finite()));
            // Spot's atlas lies in [0, 1]²; the limit st stays within it (up to smoothing).
            assert!(v.iter().all(|&x| (-0.1..=1.1).contains(&x)), "st {v:?}");
            inside += 1;
        }
    }
    assert!(inside > 1000);
    // At a patch corner on a cage vertex the limit st is near the vertex's own st (the
    // face-varying surface is interpolated per face-vertex, not averaged across seams).
    let mut near = 0;
    let mut total = 0;
    for (i, patch) in table.patches().iter().enumerate() {
        if patch.depth != 0 || patch.non_quad_root || patch.u != 0 || patch.v != 0 {
            continue;
        }
        let f = patch.ptex_face as usize; // spot_quadrangulated is all quads: ptex = face.
        let own = st[st_indices[4 * f] as usize];
        let got = table.eval_st(i, 0.0, 0.0).unwrap();
        total += 1;
        if (got[0] - own[0]).abs() < 0.03 && (got[1] - own[1]).abs() < 0.03 {
            near += 1;
        }
    }
    assert!(
        total > 50 && near * 10 >= total * 9,
        "{near} of {total} corners near their st"
    );
}

#[test]
fn every_control_cage_renders_without_nan() {
    let Some(cages) = cages() else {
        return;
    };
    for entry in std::fs::read_dir(&cages).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "obj") {
            continue;
        }
        let options = LoadOptions {
            subdivision: Subdivision::CatmullClark,
            ..Default::default()
        };
        let (mut desc, _) = load_scene_with(&path, &options).unwrap();
        desc.options.resolution = [160, 120];
        desc.options.pixel_samples = [2, 2];
        let (frame, stats) = common::render(&desc, 2);
        let name = path.display();
        assert!(stats.subdivision_patches > 0, "{name}: no patches");
        assert!(
            frame.rgba.iter().flatten().all(|x| x.is_finite()),
            "{name}: non-finite pixels"
        );
        assert!(common::alpha_sum(&frame) > 200.0, "{name}: nothing visible");
    }
}

#[test]
fn bad_cages_are_errors_not_panics() {
    let base = SubdivisionMesh {
        points: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE],
        face_vertex_counts: vec![4],
        face_vertex_indices: vec![0, 1, 3, 2],
        ..Default::default()
    };
    assert!(patch_table(&base).is_ok());
    let mut cases: Vec<(&str, SubdivisionMesh)> = Vec::new();
    let mut m = base.clone();
    m.face_vertex_indices[2] = 9;
    cases.push(("index out of range", m));
    let mut m = base.clone();
    m.face_vertex_indices[2] = 0;
    cases.push(("degenerate", m));
    let mut m = base.clone();
    m.points[1].x = f32::NAN;
    cases.push(("not finite", m));
    let mut m = base.clone();
    m.face_vertex_counts = vec![5];
    cases.push(("add up", m));
    let mut m = base.clone();
    m.holes = vec![3];
    cases.push(("hole", m));
    let mut m = base.clone();
    m.st = Some(vec![[0.0, 0.0]; 3]);
    cases.push(("st values", m));
    for (what, mesh) in cases {
        let err = patch_table(&mesh)
            .err()
            .unwrap_or_else(|| panic!("{what}: accepted"));
        assert!(!err.is_empty(), "{what}");
    }
    // A non-manifold cage (three faces on one edge) renders with a warning.
    let fan = SubdivisionMesh {
        points: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, Vec3::NEG_Y],
        face_vertex_counts: vec![3, 3, 3],
        face_vertex_indices: vec![0, 1, 2, 0, 1, 3, 0, 1, 4],
        ..Default::default()
    };
    let table = patch_table(&fan).expect("non-manifold cages are handled");
    assert!(table.warnings().iter().any(|w| w.contains("non-manifold")));
}

/// A cube's cage (corners at ±1): faces +Z, +Y, −Z, −Y, +X, −X, wound outwards.
const CUBE_FACES: [u32; 24] = [
    0, 1, 3, 2, 2, 3, 5, 4, 4, 5, 7, 6, 6, 7, 1, 0, 1, 7, 5, 3, 6, 0, 2, 4,
];

#[test]
fn a_subdivided_cube_with_per_face_colours_shows_each_faces_colour_at_its_centre() {
    use common::{look_at, object, options, render, white_scene};
    use glam::Vec4;
    use reyes_scene::Projection;
    let points: Vec<Vec3> = [
        [-1, -1, 1],
        [1, -1, 1],
        [-1, 1, 1],
        [1, 1, 1],
        [-1, 1, -1],
        [1, 1, -1],
        [-1, -1, -1],
        [1, -1, -1],
    ]
    .iter()
    .map(|p| Vec3::from_array(p.map(|x| x as f32)))
    .collect();
    let colors: Vec<Vec4> = [
        [0.9, 0.1, 0.1],
        [0.1, 0.8, 0.1],
        [0.1, 0.2, 0.9],
        [0.9, 0.8, 0.1],
        [0.8, 0.2, 0.8],
        [0.1, 0.8, 0.8],
    ]
    .iter()
    .map(|c| Vec3::from_array(*c).extend(1.0))
    .collect();
    // Uniform (one per face): every corner of a face indexes its face's colour.
    let mesh = SubdivisionMesh {
        points,
        face_vertex_counts: vec![4; 6],
        face_vertex_indices: CUBE_FACES.to_vec(),
        colors: Some(colors.clone()),
        color_indices: Some((0..24).map(|k| k / 4).collect()),
        ..Default::default()
    };
    let cube = object(
        "cube",
        0,
        glam::Mat4::IDENTITY,
        Primitive::SubdivisionMesh(mesh),
    );
    let views = [Vec3::Z, Vec3::Y, -Vec3::Z, -Vec3::Y, Vec3::X, -Vec3::X];
    for (face, &axis) in views.iter().enumerate() {
        let up_safe = if axis.y.abs() > 0.5 {
            1e-3 * Vec3::Z
        } else {
            Vec3::ZERO
        };
        let camera = look_at(
            Projection::Orthographic { ymag: 1.5 },
            axis * 10.0 + up_safe,
            Vec3::ZERO,
            0.1,
            100.0,
        );
        let scene = white_scene(options(33, 33, 2, 1.0), camera, vec![cube.clone()]);
        let (image, _) = render(&scene, 2);
        // The centre and a point halfway to the face's edge: the face's own colour.
        for (x, y) in [(16, 16), (16, 22), (10, 16)] {
            let got = Vec4::from_array(image.rgba[y * 33 + x]);
            let want = colors[face];
            assert!(
                (got - want).abs().max_element() < 2e-3,
                "face {face} at ({x}, {y}): {got}, want {want}"
            );
        }
    }
}
