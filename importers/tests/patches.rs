//! Patch files through `load_scene`: whole scenes from `.bpt` and teaset files, and errors that
//! name the file and line.

mod common;

use glam::Vec3;
use reyes_importers::scene::Primitive;
use reyes_importers::{load_scene, ImportError};
use std::path::{Path, PathBuf};

fn bpt_text(degrees: &str) -> String {
    let mut s = "2\n3 3\n".to_string();
    for i in 0..16 {
        s += &format!("{} {} {}\n", i % 4, i / 4, 0.5);
    }
    s += &format!("{degrees}\n");
    for i in 0..16 {
        s += &format!("{} {} {}\n", i % 4, i / 4, 1.5);
    }
    s
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn error_of(path: &Path) -> String {
    let e = load_scene(path).expect_err("should fail").to_string();
    assert!(
        e.starts_with(&format!("{}: ", path.display())),
        "message does not start with the file: {e}"
    );
    e
}

#[test]
fn bpt_scene_has_all_patches() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "two.bpt", &bpt_text("3 3"));
    let s = load_scene(&p).unwrap();
    let Primitive::BicubicPatches { points, .. } = &s.objects[0].primitive else {
        panic!()
    };
    assert_eq!(points.len(), 32);
    assert_eq!(points[16], Vec3::new(0.0, 0.0, 1.5));
    assert_eq!(s.objects[0].name, "two");
    // Blank lines and CRLF endings are accepted.
    let p = write(
        dir.path(),
        "crlf.bpt",
        &bpt_text("3 3")
            .replace('\n', "\r\n")
            .replacen("\r\n", "\r\n\r\n", 2),
    );
    assert_eq!(
        load_scene(&p).unwrap().objects[0].primitive,
        s.objects[0].primitive
    );
}

#[test]
fn bad_bpt_lines_name_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let replaced = |from: &str, to: &str| bpt_text("3 3").replacen(from, to, 1);
    // Each row: the file name, its text, what the message must contain.
    let cases: &[(&str, String, &[&str])] = &[
        (
            "deg.bpt",
            bpt_text("2 3"),
            &[": line 19: ", "patch 2 has degrees 2 3"],
        ),
        (
            "bad.bpt",
            replaced("1 1 0.5", "1 x 0.5"),
            &[": line 8: ", "`x` is not a number"],
        ),
        (
            "bad.bpt",
            replaced("1 1 0.5", "1 1"),
            &[": line 8: ", "three numbers"],
        ),
        (
            "bad.bpt",
            replaced("1 1 0.5", "1 1 0.5 7"),
            &[": line 8: ", "three numbers"],
        ),
        (
            "bad.bpt",
            replaced("1 1 0.5", "1 NaN 0.5"),
            &[": line 8: ", "not a finite number"],
        ),
        (
            "bad.bpt",
            replaced("1 1 0.5", "1 inf 0.5"),
            &[": line 8: ", "not a finite number"],
        ),
        (
            "bad.bpt",
            replaced("2\n", "two\n"),
            &[": line 1: ", "patch count"],
        ),
        (
            "bad.bpt",
            replaced("2\n", "3\n"),
            &["ends early", "3 patches need 52"],
        ),
        (
            "bad.bpt",
            replaced("2\n", "99999999999\n"),
            &[": line 1: ", "patch count"],
        ),
        ("bad.bpt", replaced("2\n", "4000000000\n"), &["ends early"]),
        ("empty.bpt", "\n\n".to_string(), &["empty"]),
        (
            "long.bpt",
            bpt_text("3 3") + "0 0 0\n",
            &["line 36: ", "after the last"],
        ),
    ];
    for (name, text, want) in cases {
        let e = error_of(&write(dir.path(), name, text));
        for w in *want {
            assert!(e.contains(w), "`{w}` not in: {e}");
        }
    }
}

#[test]
fn teaset_files_load_and_report_lines() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = "1\n".to_string();
    text += &(1..=16)
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(",");
    text += "\n16\n";
    for i in 0..16 {
        text += &format!("{},{},{}\n", i % 4, 0.25, i / 4);
    }
    let p = write(dir.path(), "cup", &text);
    let s = load_scene(&p).unwrap();
    let Primitive::BicubicPatches { points, .. } = &s.objects[0].primitive else {
        panic!()
    };
    assert_eq!(points[7], Vec3::new(3.0, 0.25, 1.0));

    // Each row: what is replaced (it stands once in the text), by what, what the message
    // must contain.
    let cases: &[(&str, &str, &[&str])] = &[
        ("3,0.25,3", "3,nan,3", &[": line 19: ", "not a finite"]),
        (
            "\n16\n",
            "\n4000000000\n",
            &["vertex count on line 3 is 4000000000"],
        ),
        // The first line: the vertex count is then read as a patch.
        ("1\n", "5\n", &["line 3: ", "16 comma-separated"]),
    ];
    for (from, to, want) in cases {
        let p = write(dir.path(), "cup", &text.replacen(from, to, 1));
        let e = error_of(&p);
        assert!(want.iter().all(|w| e.contains(w)), "{e}");
    }
}

#[test]
fn unknown_and_malformed_formats() {
    let dir = tempfile::tempdir().unwrap();
    for (name, want) in [
        // glTF and OBJ are read by their own readers, which reject this text.
        ("a.gltf", "a.gltf"),
        ("a.glb", "a.glb"),
        ("a.obj", "no faces"),
        // USD goes to the usd-core converter, which names the stage it cannot open.
        ("a.usda", "a.usda: stage: cannot open the stage: "),
        ("a.usdz", "a.usdz: stage: cannot open the stage: "),
        ("a.txt", "not recognised"),
        ("notes", "not recognised"),
    ] {
        let p = write(dir.path(), name, "hello\n");
        let e = error_of(&p);
        assert!(e.contains(want), "{name}: {e}");
    }
    let p = write(dir.path(), "binary", "");
    std::fs::write(&p, [0xff, 0xfe, 0x00]).unwrap();
    assert!(error_of(&p).contains("not recognised"));
    let missing = dir.path().join("missing.json");
    assert!(matches!(load_scene(&missing), Err(ImportError::Io { .. })));
}

/// Every prefix of the teapot's `.bpt` file is an error or a smaller valid file, never a panic.
#[test]
fn truncated_patch_files_never_panic() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/teapot.bpt");
    let text = std::fs::read_to_string(&path).unwrap();
    for cut in (0..text.len()).step_by(7) {
        let _ = reyes_importers::patches::parse_bpt(&text[..cut], &path);
        let _ = reyes_importers::patches::parse_teaset(&text[..cut], &path);
    }
    // The shared teacup too, when the shared assets are there.
    let teaset = common::shared_dir()
        .unwrap_or_default()
        .join("assets/patches/newell_teaset/teacup");
    if let Ok(text) = std::fs::read_to_string(&teaset) {
        // Cutting inside the last line can leave a valid, slightly different number.
        let last_line = text.trim_end().rfind('\n').unwrap();
        for cut in (0..last_line).step_by(7) {
            assert!(reyes_importers::patches::parse_teaset(&text[..cut], &teaset).is_err());
        }
    }
}
