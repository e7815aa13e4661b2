//! Untrusted input, tried as an attacker and a careless user would: generated mutants of each
//! class of hostile input (deep nesting, `/dev/zero` and oversized references, traversal URIs,
//! tiny shading rates, include bombs, huge n-gons, command-line mutations), each run through
//! the `reyes` binary under an address-space limit and a timeout. None may crash (a signal or
//! a panic's status), hang (time out), exceed the limit (which ends the run as a crash does),
//! exit 0 without writing its output, or fail without a one-line `error:` message. A sentinel
//! FIFO stands outside every asset's folder: opening it for reading would block until the
//! timeout, so a traversal that reaches it shows as a hang naming the mutant.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Address space each run may take, in KiB (4 GiB).
const ADDRESS_SPACE_KIB: u64 = 4 << 20;
/// Wall-clock time each run may take.
const TIMEOUT: Duration = Duration::from_secs(30);

/// How a run ended.
struct Outcome {
    /// The exit status, `None` when the run was killed by a signal.
    code: Option<i32>,
    stderr: String,
    elapsed: Duration,
}

/// Runs `reyes ARGS` in `dir` under the address-space limit and the timeout; a run that
/// outlives the timeout is killed and fails the test, naming `what`.
fn run(what: &str, dir: &Path, args: &[&str]) -> Outcome {
    let start = Instant::now();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {ADDRESS_SPACE_KIB} && exec \"$0\" \"$@\""
        ))
        .arg(env!("CARGO_BIN_EXE_reyes"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sh runs");
    let mut stderr_pipe = child.stderr.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = stderr_pipe.read_to_string(&mut text);
        text
    });
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {TIMEOUT:?} (a hang, or the sentinel opened)");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    Outcome {
        code: status.code(),
        stderr: reader.join().unwrap_or_default(),
        elapsed: start.elapsed(),
    }
}

/// Checks a run that must fail cleanly with exit status `code`: a message beginning `error:`
/// that contains every one of `words`.
fn refused(what: &str, o: &Outcome, code: i32, words: &[&str]) {
    assert_eq!(
        o.code,
        Some(code),
        "{what}: status {:?}: {}",
        o.code,
        o.stderr
    );
    assert!(o.stderr.starts_with("error: "), "{what}: {}", o.stderr);
    // One message, not a source line's indentation carried into it.
    let first = o.stderr.lines().next().unwrap_or_default();
    assert!(!first.contains("  "), "{what}: a run of spaces in: {first}");
    for w in words {
        assert!(o.stderr.contains(w), "{what}: `{w}` not in: {}", o.stderr);
    }
}

/// Checks a run that must succeed and write `output` (in `dir`), with every one of `words`
/// in what it printed to standard error (its warnings).
fn rendered(what: &str, o: &Outcome, dir: &Path, output: &str, words: &[&str]) {
    assert_eq!(o.code, Some(0), "{what}: status {:?}: {}", o.code, o.stderr);
    let written = dir.join(output);
    let size = std::fs::metadata(&written).map(|m| m.len()).unwrap_or(0);
    assert!(size > 0, "{what}: exit 0 without writing {output}");
    std::fs::remove_file(&written).unwrap();
    for w in words {
        assert!(o.stderr.contains(w), "{what}: `{w}` not in: {}", o.stderr);
    }
}

/// A working folder holding `asset/` (where the mutants go) and, beside it, the sentinel FIFO
/// that must never be opened.
struct Sandbox {
    _dir: tempfile::TempDir,
    asset: PathBuf,
    sentinel: PathBuf,
}

impl Sandbox {
    fn new() -> Sandbox {
        let dir = tempfile::tempdir().unwrap();
        let asset = dir.path().join("asset");
        std::fs::create_dir(&asset).unwrap();
        let sentinel = dir.path().join("sentinel");
        let made = Command::new("mkfifo").arg(&sentinel).status().unwrap();
        assert!(made.success(), "mkfifo");
        Sandbox {
            _dir: dir,
            asset,
            sentinel,
        }
    }

    fn write(&self, name: &str, bytes: impl AsRef<[u8]>) {
        std::fs::write(self.asset.join(name), bytes).unwrap();
    }

    /// A symlink `name` in the asset folder to `target`.
    fn link(&self, name: &str, target: &Path) {
        std::os::unix::fs::symlink(target, self.asset.join(name)).unwrap();
    }

    fn run(&self, what: &str, args: &[&str]) -> Outcome {
        run(what, &self.asset, args)
    }
}

/// One triangle with texture coordinates, little-endian: 3 positions then 3 (s, t) pairs.
fn triangle_bytes() -> Vec<u8> {
    [
        0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0,
    ]
    .iter()
    .flat_map(|x| x.to_le_bytes())
    .collect()
}

/// A glTF file of one textured triangle whose buffer is `buffer_uri` (60 bytes, or
/// `byte_length`) and whose base colour image is `image_uri`.
fn gltf(buffer_uri: &str, byte_length: u64, image_uri: &str) -> String {
    serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1},
                                    "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": image_uri}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}
        ],
        "bufferViews": [{"buffer": 0, "byteLength": 36},
                        {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
        "buffers": [{"uri": buffer_uri, "byteLength": byte_length}]
    })
    .to_string()
}

/// A 2 × 2 PNG.
fn png() -> Vec<u8> {
    let mut bytes = Vec::new();
    let image = image::RgbaImage::from_pixel(2, 2, image::Rgba([200, 100, 50, 255]));
    image
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .unwrap();
    bytes
}

const SMALL: [&str; 4] = ["--res", "32x24", "--pixel-samples", "1"];

/// `render FILE -q -o out.png` at a small size, with `extra` flags.
fn render_args<'a>(file: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["render", file, "-q", "-o", "out.png"];
    args.extend(SMALL);
    args.extend(extra);
    args
}

#[test]
fn references_outside_the_asset_never_reach_the_sentinel() {
    let s = Sandbox::new();
    s.write("tri.bin", triangle_bytes());
    s.write("tex.png", png());
    s.link("inside-link.bin", &s.sentinel);
    s.link("inside-link.png", &s.sentinel);
    let sentinel = s.sentinel.to_string_lossy().into_owned();
    let file_uri = format!("file://{sentinel}");
    let traversals = [
        "../sentinel",
        "./../sentinel",
        "%2e%2e/sentinel",
        "sub/../../sentinel",
        sentinel.as_str(),
        file_uri.as_str(),
    ];
    for (i, uri) in traversals.iter().chain(&["inside-link.bin"]).enumerate() {
        let what = format!("glTF buffer uri {uri}");
        s.write(&format!("b{i}.gltf"), gltf(uri, 60, "tex.png"));
        let o = s.run(&what, &render_args(&format!("b{i}.gltf"), &[]));
        refused(&what, &o, 1, &["buffers[0]", "outside the asset's folder"]);
        assert!(
            !o.stderr.contains("bytes"),
            "{what}: says a size: {}",
            o.stderr
        );
    }
    for (i, uri) in traversals.iter().chain(&["inside-link.png"]).enumerate() {
        // An image that is refused is a warning; the render goes on with the factor.
        let what = format!("glTF image uri {uri}");
        s.write(&format!("i{i}.gltf"), gltf("tri.bin", 60, uri));
        let o = s.run(&what, &render_args(&format!("i{i}.gltf"), &[]));
        rendered(
            &what,
            &o,
            &s.asset,
            "out.png",
            &["warning:", "outside the asset's folder"],
        );
    }
    // Allowed outside, the sentinel is still never opened: it is not a regular file.
    let allowed = ["--allow-external-files"];
    let o = s.run("allowed ../sentinel", &render_args("b0.gltf", &allowed));
    refused(
        "allowed ../sentinel",
        &o,
        1,
        &["buffers[0]", "not a regular file"],
    );
    let o = s.run(
        "info, allowed ../sentinel",
        &["info", "b0.gltf", allowed[0]],
    );
    refused("info, allowed ../sentinel", &o, 1, &["not a regular file"]);
    s.write("outside.bin", triangle_bytes());
    std::fs::rename(s.asset.join("outside.bin"), s.asset.join("../outside.bin")).unwrap();
    s.write("ext.gltf", gltf("../outside.bin", 60, "tex.png"));
    let o = s.run("info, allowed", &["info", "ext.gltf", allowed[0]]);
    assert_eq!(
        o.code,
        Some(0),
        "info with an allowed external buffer: {}",
        o.stderr
    );
    let o = s.run("render, allowed", &render_args("ext.gltf", &allowed));
    rendered("render, allowed", &o, &s.asset, "out.png", &[]);
    // OBJ: an mtllib and a map_Kd outside the folder are warnings, never read.
    let obj = "mtllib ../sentinel\nmtllib lib.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n";
    s.write("t.obj", obj);
    s.write("lib.mtl", "newmtl m\nKd 1 0 0\nmap_Kd ../sentinel\n");
    let o = s.run("OBJ mtllib and map_Kd", &render_args("t.obj", &[]));
    rendered(
        "OBJ",
        &o,
        &s.asset,
        "out.png",
        &["`../sentinel` is outside"],
    );
    assert_eq!(o.stderr.matches("is outside").count(), 2, "{}", o.stderr);
    // A native scene may not choose where its outputs go.
    let scene = r#"{"format": "reyes-scene/1", "options": {"outputs": [{"path": "../x.png"}]}}"#;
    s.write("out.json", scene);
    let o = s.run("native outputs", &["render", "out.json", "-q"]);
    refused(
        "native outputs",
        &o,
        1,
        &["outputs[0].path", "outside the scene's folder"],
    );
}

#[test]
fn devices_and_oversized_files_are_refused_unread() {
    let s = Sandbox::new();
    s.write("tri.bin", triangle_bytes());
    s.write("tex.png", png());
    s.link("zero.bin", Path::new("/dev/zero"));
    s.link("zero.png", Path::new("/dev/zero"));
    s.link("zero.json", Path::new("/dev/zero"));
    s.link("zero.gltf", Path::new("/dev/zero"));
    // Sparse files past each limit cost no disk.
    let sparse = |name: &str, len: u64| {
        std::fs::File::create(s.asset.join(name))
            .unwrap()
            .set_len(len)
            .unwrap()
    };
    sparse("huge.bin", 5 << 30);
    sparse("huge.png", 2 << 30);
    sparse("huge.gltf", 5 << 30);
    let external = ["--allow-external-files"];
    let cases: &[(&str, String, &[&str], &[&str])] = &[
        (
            "buffer symlink to /dev/zero",
            gltf("zero.bin", 60, "tex.png"),
            &[],
            &["outside the asset's folder"],
        ),
        (
            "buffer symlink to /dev/zero, allowed",
            gltf("zero.bin", 60, "tex.png"),
            &external,
            &["not a regular file"],
        ),
        (
            "buffer /dev/zero, allowed",
            gltf("/dev/zero", 60, "tex.png"),
            &external,
            &["not a regular file"],
        ),
        (
            "buffer longer than its file",
            gltf("tri.bin", 1 << 40, "tex.png"),
            &[],
            &["byteLength"],
        ),
        (
            "buffer of 5 GiB",
            gltf("huge.bin", 5 << 30, "tex.png"),
            &[],
            &["more than the limit"],
        ),
    ];
    for (i, (what, text, flags, words)) in cases.iter().enumerate() {
        s.write(&format!("d{i}.gltf"), text);
        let o = s.run(what, &render_args(&format!("d{i}.gltf"), flags));
        refused(what, &o, 1, words);
    }
    // Images that cannot be read are warnings, also under -q, and the render goes on.
    for (i, uri) in ["zero.png", "huge.png", "/dev/zero"].iter().enumerate() {
        let what = format!("image {uri}");
        s.write(&format!("m{i}.gltf"), gltf("tri.bin", 60, uri));
        let o = s.run(&what, &render_args(&format!("m{i}.gltf"), &external));
        rendered(&what, &o, &s.asset, "out.png", &["warning:", uri]);
    }
    for file in ["zero.gltf", "zero.json", "huge.gltf"] {
        let o = s.run(file, &render_args(file, &[]));
        refused(file, &o, 1, &[file]);
        assert!(!o.stderr.contains("No such file"), "{file}: {}", o.stderr);
        let o = s.run(file, &["info", file]);
        refused(file, &o, 1, &[file]);
    }
    // Native references: include, buffer and patch file.
    let points = |buffer: &str| {
        format!(
            r#"{{"primitive": {{"type": "bilinear_patches",
                "points": {{"buffer": "{buffer}", "count": 4}}}}}}"#
        )
    };
    let natives = [
        (
            r#"{"include": "zero.json"}"#.to_string(),
            "not a regular file",
        ),
        (
            r#"{"include": "zero.gltf"}"#.to_string(),
            "not a regular file",
        ),
        (points("zero.bin"), "not a regular file"),
        (points("huge.bin"), "more than the limit"),
        (
            r#"{"primitive": {"type": "patch_file", "path": "zero.bin"}}"#.to_string(),
            "not a regular file",
        ),
    ];
    for (i, (object, words)) in natives.iter().enumerate() {
        let name = format!("n{i}.json");
        s.write(
            &name,
            format!(r#"{{"format": "reyes-scene/1", "objects": [{object}]}}"#),
        );
        let o = s.run(object, &render_args(&name, &[]));
        refused(object, &o, 1, &[words]);
        // The message names the scene or the file it refers to.
        assert!(o.stderr.contains(&name) || o.stderr.contains("zero") || o.stderr.contains("huge"));
    }
    // A dome light's texture, which the renderer decodes, is checked when the scene is read.
    let dome =
        r#"{"format": "reyes-scene/1", "lights": [{"type": "dome", "texture": "zero.png"}]}"#;
    s.write("dome.json", dome);
    let o = s.run("dome texture", &render_args("dome.json", &[]));
    refused(
        "dome texture",
        &o,
        1,
        &["lights[0].texture", "not a regular file"],
    );
}

#[test]
fn deep_nesting_is_walked_without_recursion_or_refused() {
    let s = Sandbox::new();
    // A node chain 100,000 deep with the triangle at the bottom.
    let depth = 100_000;
    let mut doc: serde_json::Value = serde_json::from_str(&gltf("tri.bin", 60, "tex.png")).unwrap();
    let mut nodes: Vec<serde_json::Value> = (1..depth)
        .map(|i| serde_json::json!({"children": [i]}))
        .collect();
    nodes.push(serde_json::json!({"mesh": 0}));
    doc["nodes"] = nodes.into();
    s.write("tri.bin", triangle_bytes());
    s.write("tex.png", png());
    s.write("deep.gltf", doc.to_string());
    let o = s.run("100,000-deep node chain", &render_args("deep.gltf", &[]));
    rendered("deep chain", &o, &s.asset, "out.png", &[]);
    let o = s.run("100,000-deep node chain, info", &["info", "deep.gltf"]);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    // A node that is its own descendant.
    doc["nodes"][depth - 1]["children"] = serde_json::json!([0]);
    s.write("cycle.gltf", doc.to_string());
    let o = s.run("node cycle", &render_args("cycle.gltf", &[]));
    refused("node cycle", &o, 1, &["cycle"]);
    // Nodes shared by two parents at every level: 2^40 placements from 41 nodes.
    let shared: Vec<serde_json::Value> = (0..40)
        .map(|i| serde_json::json!({"children": [i + 1, i + 1]}))
        .chain([serde_json::json!({"mesh": 0})])
        .collect();
    doc["nodes"] = shared.into();
    s.write("dag.gltf", doc.to_string());
    let o = s.run("node DAG", &render_args("dag.gltf", &[]));
    refused("node DAG", &o, 1, &["places more than"]);
    // Includes 40 files deep, and JSON nested 100,000 brackets deep.
    for level in 0..40 {
        let text = format!(
            r#"{{"format": "reyes-scene/1", "objects": [{{"include": "c{}.json"}}]}}"#,
            level + 1
        );
        s.write(&format!("c{level}.json"), text);
    }
    s.write("c40.json", r#"{"format": "reyes-scene/1"}"#);
    let o = s.run("includes 40 deep", &render_args("c0.json", &[]));
    refused("includes 40 deep", &o, 1, &["more than 32 files deep"]);
    let brackets = format!(
        r#"{{"format": "reyes-scene/1", "objects": {}{}}}"#,
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    s.write("brackets.json", &brackets);
    let o = s.run("deep JSON", &render_args("brackets.json", &[]));
    refused("deep JSON", &o, 1, &["brackets.json"]);
}

#[test]
fn work_budgets_refuse_bombs_at_once() {
    let s = Sandbox::new();
    // Eight includes per level, seven levels, 1,000 triangles at the bottom: 2 × 10^9
    // triangles from eight small files.
    let n = 1000;
    let points: Vec<[f32; 3]> = (0..n + 2)
        .map(|i| [i as f32 * 1e-3, (i % 2) as f32, 0.0])
        .collect();
    let indices: Vec<u32> = (0..n as u32).flat_map(|i| [i, i + 1, i + 2]).collect();
    let leaf = serde_json::json!({"format": "reyes-scene/1", "objects": [{"primitive": {
        "type": "polygon_mesh", "points": points, "face_vertex_counts": vec![3; n],
        "face_vertex_indices": indices}}]});
    s.write("l7.json", leaf.to_string());
    for level in 0..7 {
        let includes: Vec<serde_json::Value> = (0..8)
            .map(|k| {
                serde_json::json!({"include": format!("l{}.json", level + 1),
                                        "transform": {"translation": [0, k, 0]}})
            })
            .collect();
        let scene = serde_json::json!({"format": "reyes-scene/1", "objects": includes});
        s.write(&format!("l{level}.json"), scene.to_string());
    }
    for command in ["render", "info"] {
        let mut args = render_args("l0.json", &[]);
        if command == "info" {
            args = vec!["info", "l0.json"];
        }
        let o = s.run("include bomb", &args);
        refused("include bomb", &o, 1, &["--max-primitives"]);
        assert!(
            o.elapsed < Duration::from_secs(10),
            "{command}: {:?}",
            o.elapsed
        );
    }
    // A budget raised by its flag lets a level through that the default would too, and a
    // lowered one refuses it.
    let o = s.run(
        "level 6, budget 8000",
        &render_args("l6.json", &["--max-triangles", "8000"]),
    );
    rendered("level 6", &o, &s.asset, "out.png", &[]);
    let o = s.run(
        "level 6, budget 7999",
        &render_args("l6.json", &["--max-triangles", "7999"]),
    );
    refused("level 6, 7999", &o, 1, &["--max-triangles"]);
    // Tiny shading rates, from the flag and from the file.
    for rate in ["1e-9", "0.001", "-1", "nan"] {
        let o = s.run(rate, &render_args("l7.json", &["--shading-rate", rate]));
        refused(rate, &o, 2, &["--shading-rate"]);
    }
    let tiny = r#"{"format": "reyes-scene/1", "options": {"shading_rate": 1e-9}}"#;
    s.write("tiny.json", tiny);
    let o = s.run("shading_rate in the file", &render_args("tiny.json", &[]));
    refused(
        "shading_rate in the file",
        &o,
        1,
        &["shading_rate", "at least 0.01"],
    );
    let huge = [
        "render",
        "l7.json",
        "-q",
        "--res",
        "16384x16384",
        "--shading-rate",
        "0.01",
    ];
    let o = s.run("micropolygons", &huge);
    refused("micropolygon budget", &o, 2, &["--max-micropolygons"]);
    // One OBJ face of 50,000 vertices renders (triangulated by halving, not as a fan).
    let m = 50_000;
    let mut obj = String::new();
    for i in 0..m {
        let a = std::f32::consts::TAU * i as f32 / m as f32;
        obj.push_str(&format!("v {} {} 0\n", a.cos(), a.sin()));
    }
    obj.push('f');
    for i in 1..=m {
        obj.push_str(&format!(" {i}"));
    }
    obj.push('\n');
    s.write("ngon.obj", obj);
    let o = s.run("50,000-gon", &render_args("ngon.obj", &[]));
    rendered("50,000-gon", &o, &s.asset, "out.png", &[]);
    // A spike 1e20 long seen from beside it, two metres off, far from the origin: single
    // precision leaves its pieces near the camera no smaller on screen however often they are
    // split. The split budget ends that, with a warning; framed from afar, it renders whole.
    s.write(
        "spike.obj",
        "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv 0 2 1e20\n\
         f 1 2 3 4\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n",
    );
    let beside = r#"{"format": "reyes-scene/1", "objects": [{"include": "spike.obj"}],
        "camera": {"look_at": {"eye": [1.79, 1.46, 5e10], "target": [1.0, 0.83, 5e10]}}}"#;
    let afar = r#"{"format": "reyes-scene/1", "objects": [{"include": "spike.obj"}],
        "camera": {"look_at": {"eye": [0, 1, 10], "target": [0, 0, 0]}}}"#;
    s.write("beside.json", beside);
    s.write("afar.json", afar);
    for (file, words) in [
        ("beside.json", &["splitting stopped"][..]),
        ("spike.obj", &["splitting stopped"][..]),
        ("afar.json", &[][..]),
    ] {
        let o = s.run(file, &render_args(file, &[]));
        rendered(file, &o, &s.asset, "out.png", words);
        assert!(
            o.elapsed < Duration::from_secs(20),
            "{file}: {:?}",
            o.elapsed
        );
        if words.is_empty() {
            assert!(!o.stderr.contains("splitting"), "{file}: {}", o.stderr);
        }
    }
}

#[test]
fn usd_references_that_multiply_are_refused_before_composing() {
    let s = Sandbox::new();
    // Ten references to the next layer per level, eight levels: 10^7 copies of one triangle,
    // from eight small layers. The converter bounds the composed prims from the layer files
    // and refuses before USD composes them.
    let (levels, fan) = (8, 10);
    for i in 0..levels {
        let mut text =
            String::from("#usda 1.0\n(\n    defaultPrim = \"P\"\n)\n\ndef Xform \"P\"\n{\n");
        if i + 1 < levels {
            for k in 0..fan {
                text += &format!(
                    "    def \"C{k}\" (\n        references = @l{}.usda@\n    )\n    {{\n    }}\n",
                    i + 1
                );
            }
        } else {
            text += "    def Mesh \"M\"\n    {\n        point3f[] points = [(0,0,0), (1,0,0), (0,1,0)]\n        \
                     int[] faceVertexCounts = [3]\n        int[] faceVertexIndices = [0, 1, 2]\n    }\n";
        }
        text += "}\n";
        s.write(&format!("l{i}.usda"), text);
    }
    for command in ["render", "info"] {
        let mut args = render_args("l0.usda", &[]);
        if command == "info" {
            args = vec!["info", "l0.usda"];
        }
        let o = s.run("USD reference bomb", &args);
        refused(
            "USD reference bomb",
            &o,
            1,
            &["references and payloads", "--max-objects"],
        );
        assert!(
            o.elapsed < Duration::from_secs(20),
            "{command}: {:?}",
            o.elapsed
        );
    }
    // Four levels (1,000 triangles) compose within the budget.
    let o = s.run("four levels", &render_args("l4.usda", &[]));
    rendered("four levels", &o, &s.asset, "out.png", &[]);
}

#[test]
fn command_line_mutations_are_parsed_or_refused_cleanly() {
    let s = Sandbox::new();
    s.write("tri.bin", triangle_bytes());
    s.write("tex.png", png());
    s.write("-dash.gltf", gltf("tri.bin", 60, "tex.png"));
    s.write("t.gltf", gltf("tri.bin", 60, "tex.png"));
    let ok: &[&[&str]] = &[
        &["--scene", "0"],
        &["--frame", "-1"],
        &["--scale", "2"],
        &["--shading-rate", "2"],
        &["--shutter", "-0.25", "0.25"],
    ];
    for flags in ok {
        let o = s.run(&format!("{flags:?}"), &render_args("t.gltf", flags));
        rendered(&format!("{flags:?}"), &o, &s.asset, "out.png", &[]);
    }
    let mut dash = vec!["render", "-q", "-o", "out.png"];
    dash.extend(SMALL);
    dash.extend(["--", "-dash.gltf"]);
    let o = s.run("a file beginning with -", &dash);
    rendered("-dash.gltf", &o, &s.asset, "out.png", &[]);
    let usage: &[&[&str]] = &[
        &["--frame", "1e300"],
        &["--frame", "nan"],
        &["--frame", "inf"],
        &["--res", "0x10"],
        &["--threads", "0"],
        &["--scale", "-1"],
        &["--max-primitives", "-5"],
        &["--filter", "box:0"],
    ];
    for flags in usage {
        let o = s.run(&format!("{flags:?}"), &render_args("t.gltf", flags));
        refused(&format!("{flags:?}"), &o, 2, &[]);
    }
    // A case says its frame and camera: the flags that would choose them are refused.
    s.write("case.json", "{}");
    let o = s.run(
        "--case with --frames",
        &[
            "render",
            "--case",
            "case.json",
            "--frames",
            "1-3",
            "-o",
            "out.png",
        ],
    );
    refused(
        "--case with --frames",
        &o,
        2,
        &["--frames", "do not apply with --case"],
    );
    let o = s.run(
        "convert --frame nan",
        &["convert", "x.usda", "--frame", "nan", "-o", "x.json"],
    );
    refused("convert --frame nan", &o, 2, &["--frame"]);
    // An output that cannot be written fails before the render, not after.
    for out in ["/proc/x.png", "no/such/folder/x.png"] {
        let o = s.run(out, &["render", "t.gltf", "-q", "-o", out]);
        refused(out, &o, 1, &[out, "cannot write"]);
    }
    // "No such file" only when there is none.
    let o = s.run("missing", &render_args("missing.gltf", &[]));
    refused("missing", &o, 1, &["missing.gltf", "No such file"]);
    s.link("dir.gltf", Path::new("/"));
    let o = s.run("a folder", &render_args("dir.gltf", &[]));
    refused(
        "a folder",
        &o,
        1,
        &["dir.gltf", "a folder, not a scene file"],
    );
}
