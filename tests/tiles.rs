//! Crop windows and `reyes merge`: tiles of a frame rendered with `--crop` are the frame's own
//! pixels (filter margins, motion blur and the lens included), their EXRs carry the frame as
//! the display window and the tile as the data window, and merging them gives the frame's
//! file byte for byte (compressed as the tiles were, or as asked); gaps, overlaps and
//! mismatched tiles are refused.

mod common;

use std::path::Path;

use common::reyes;

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 temporary path")
}

/// Renders `scene` at 64×48 to `out` with `extra` flags, requiring success.
fn render(scene: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec!["render", s(scene), "-o", s(out), "-q"];
    args.extend([
        "--res",
        "64x48",
        "--pixel-samples",
        "2",
        "--bucket-size",
        "8",
    ]);
    args.extend(extra);
    let o = reyes(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn tiles_merge_into_the_frame_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    // A moving teapot (motion blur) and the still one with a lens (depth of field).
    let blurred = common::scene_path("teapot-motion.json");
    let still = common::scene_path("teapot.json");
    let lens = ["--fstop", "1.4", "--focus-distance", "8"];
    for (name, scene, extra) in [("blur", &blurred, &[][..]), ("lens", &still, &lens[..])] {
        let full = dir.path().join(format!("{name}.exr"));
        render(scene, &full, extra);
        // 2 × 2 tiles, the split off the bucket grid; the last in fractions.
        let corners = [
            ["0", "0", "29", "21"],
            ["29", "0", "64", "21"],
            ["0", "21", "29", "48"],
            ["0.453125", "0.4375", "1.0", "1.0"],
        ];
        let mut tiles = Vec::new();
        for (k, c) in corners.iter().enumerate() {
            let tile = dir.path().join(format!("{name}.tile{k}.exr"));
            let mut args = extra.to_vec();
            args.push("--crop");
            args.extend(c);
            render(scene, &tile, &args);
            tiles.push(tile);
        }
        // The tile's header: the frame's display window, the tile's data window.
        let tile = exr::prelude::read_all_flat_layers_from_file(&tiles[1]).unwrap();
        let display = tile.attributes.display_window;
        assert_eq!((display.size.0, display.size.1), (64, 48));
        let layer = &tile.layer_data[0];
        assert_eq!(layer.attributes.layer_position.0, 29);
        assert_eq!((layer.size.0, layer.size.1), (35, 21));
        let merged = dir.path().join(format!("{name}.merged.exr"));
        let mut args = vec!["merge"];
        args.extend(tiles.iter().map(|t| s(t)));
        args.extend(["-o", s(&merged)]);
        let o = reyes(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(
            std::fs::read(&merged).unwrap() == std::fs::read(&full).unwrap(),
            "{name}: the merged tiles differ from the frame"
        );
    }
}

#[test]
fn the_merged_frame_is_compressed_as_its_tiles_unless_asked() {
    use exr::prelude::Compression;
    let dir = tempfile::tempdir().unwrap();
    let scene = common::scene_path("teapot.json");
    let zips = ["--exr-compression", "zips"];
    let full = dir.path().join("full.exr");
    render(&scene, &full, &zips);
    let mut tiles = Vec::new();
    for (k, c) in [["0", "0", "64", "20"], ["0", "20", "64", "48"]]
        .iter()
        .enumerate()
    {
        let tile = dir.path().join(format!("tile{k}.exr"));
        let mut args = zips.to_vec();
        args.push("--crop");
        args.extend(c);
        render(&scene, &tile, &args);
        tiles.push(tile);
    }
    let merge = |out: &Path, extra: &[&str]| {
        let mut args = vec!["merge"];
        args.extend(tiles.iter().map(|t| s(t)));
        args.extend(["-o", s(out)]);
        args.extend(extra);
        let o = reyes(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let image = exr::prelude::read_all_flat_layers_from_file(out).unwrap();
        image.layer_data[0].encoding.compression
    };
    let kept = dir.path().join("kept.exr");
    assert_eq!(merge(&kept, &[]), Compression::ZIP1, "the tiles' own");
    assert!(
        std::fs::read(&kept).unwrap() == std::fs::read(&full).unwrap(),
        "the merged ZIPS tiles differ from the ZIPS frame"
    );
    let none = dir.path().join("none.exr");
    let asked = merge(&none, &["--exr-compression", "none"]);
    assert_eq!(asked, Compression::Uncompressed, "as asked");
}

#[test]
fn merge_refuses_gaps_overlaps_and_other_frames() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::scene_path("teapot.json");
    let tile = |name: &str, c: [&str; 4], res: &str| {
        let out = dir.path().join(name);
        let mut args = vec!["render", s(&scene), "-o", s(&out), "-q", "--res", res];
        args.extend(["--pixel-samples", "1", "--crop"]);
        args.extend(c);
        let o = reyes(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let left = tile("left.exr", ["0", "0", "32", "48"], "64x48");
    let right = tile("right.exr", ["30", "0", "64", "48"], "64x48");
    let other = tile("other.exr", ["32", "0", "64", "40"], "64x40");
    let out = dir.path().join("frame.exr");
    let merge = |tiles: &[&Path]| {
        let mut args = vec!["merge"];
        args.extend(tiles.iter().map(|t| s(t)));
        args.extend(["-o", s(&out)]);
        reyes(&args)
    };
    for (tiles, why) in [
        (vec![left.as_path()], "0 times"),
        (vec![left.as_path(), right.as_path()], "2 times"),
        (vec![left.as_path(), other.as_path()], "is not"),
    ] {
        let o = merge(&tiles);
        assert_eq!(o.status.code(), Some(1));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(why), "{why}: {err}");
        assert!(!out.exists(), "nothing is written");
    }
    // Not a tile: a folder, a file that is not an EXR.
    for bad in [dir.path().to_path_buf(), common::scene_path("teapot.json")] {
        let o = merge(&[bad.as_path()]);
        assert_eq!(o.status.code(), Some(1));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(s(&bad)), "{err}");
    }
    // A window outside the frame is refused before rendering.
    let o = reyes(&[
        "render",
        s(&scene),
        "--crop",
        "0",
        "0",
        "700",
        "10",
        "-o",
        "x.exr",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--crop"));
}

#[test]
fn a_scenes_crop_window_is_the_flags_window_and_follows_res() {
    let dir = tempfile::tempdir().unwrap();
    let source = common::scene_path("teapot.json");
    let mut scene: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&source).unwrap()).unwrap();
    // The right half's top half, as RenderMan's fractions, at the scene's own 128 × 96.
    scene["options"]["resolution"] = serde_json::json!([128, 96]);
    scene["options"]["crop_window"] = serde_json::json!([0.5, 0, 1.0, 0.5]);
    // Beside a copy of the patch file it names.
    let bpt = source.with_file_name("teapot.bpt");
    std::fs::copy(&bpt, dir.path().join("teapot.bpt")).unwrap();
    let cropped = dir.path().join("cropped.json");
    std::fs::write(&cropped, scene.to_string()).unwrap();
    let read = |p: &Path| std::fs::read(p).unwrap();
    let (from_file, from_flag) = (dir.path().join("file.exr"), dir.path().join("flag.exr"));
    // `render` asks for 64 × 48: the file's window is the same part of the smaller frame.
    render(&cropped, &from_file, &[]);
    render(&source, &from_flag, &["--crop", "32", "0", "64", "24"]);
    let same = read(&from_file) == read(&from_flag);
    // A window that is not four numbers is an error naming the field.
    scene["options"]["crop_window"] = serde_json::json!([0, 0, 10]);
    std::fs::write(&cropped, scene.to_string()).unwrap();
    let o = reyes(&[
        "render",
        s(&cropped),
        "-o",
        s(&dir.path().join("x.exr")),
        "-q",
    ]);
    assert!(same, "the scene's crop window differs from --crop's");
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("crop_window"), "{err}");
}
