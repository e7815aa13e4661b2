//! Mutation fuzzing: the shared glTF and OBJ files with bytes flipped, cut, repeated or replaced
//! by awkward numbers must load or fail with an error naming the file — never panic, never
//! allocate what the file does not hold. The mutations come from a fixed seed, so a failure
//! names a reproducible case; the number of cases bounds the run time.
//!
//! Each test runs its mutants in a child process of its own under an address-space limit and
//! a timeout ([`limited`]): the test binary runs itself again for that one test, so a mutant
//! that makes the reader allocate without bound aborts the child (and fails the test, naming
//! the limit) instead of growing until the machine runs out of memory, and one that hangs is
//! killed.

mod common;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use reyes_importers::load_scene_with_warnings;

/// Mutated copies tried per file.
const CASES_PER_FILE: u64 = 400;

/// SplitMix64: a tiny deterministic generator, enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A number in `0..n` (n > 0).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Text that tends to reach the corners of a parser: huge counts, NaN, negatives, empties.
const AWKWARD: &[&[u8]] = &[
    b"4294967295",
    b"-1",
    b"1e39",
    b"nan",
    b"NaN",
    b"0",
    b"999999999999",
    b"\"\"",
    b"null",
    b"[]",
    b"{}",
    b"f 1 2 99999\n",
    b"v nan 0 0\n",
    b"t crease 2/1/0 0 1 1e30\n",
];

/// One mutation of `bytes`: a few flipped bits, a cut, a repeated span, or a span replaced by an
/// awkward token.
fn mutate(bytes: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut out = bytes.to_vec();
    if out.is_empty() {
        return out;
    }
    match rng.below(4) {
        0 => {
            for _ in 0..1 + rng.below(8) {
                let i = rng.below(out.len());
                out[i] ^= 1 << rng.below(8);
            }
        }
        1 => out.truncate(rng.below(out.len())),
        2 => {
            let start = rng.below(out.len());
            let end = (start + 1 + rng.below(64)).min(out.len());
            let span = out[start..end].to_vec();
            out.splice(start..start, span);
        }
        _ => {
            let start = rng.below(out.len());
            let end = (start + rng.below(12)).min(out.len());
            out.splice(
                start..end,
                AWKWARD[rng.below(AWKWARD.len())].iter().copied(),
            );
        }
    }
    out
}

fn asset(rel: &str) -> PathBuf {
    common::shared_path("assets").join(rel)
}

/// Fuzzes the file at `rel`: its siblings (buffers, images, MTL files) are copied into a
/// temporary folder beside each mutated copy, which is loaded with both the mutation and a
/// mutated sibling in turn.
fn fuzz(rel: &str, seed: u64) {
    let source = asset(rel);
    let bytes = std::fs::read(&source).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let siblings: Vec<PathBuf> = std::fs::read_dir(source.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && *p != source)
        .collect();
    let copy_siblings = || {
        for s in &siblings {
            let bytes = std::fs::read(s).unwrap();
            std::fs::write(dir.path().join(s.file_name().unwrap()), bytes).unwrap();
        }
    };
    copy_siblings();
    let target = dir.path().join(source.file_name().unwrap());
    let mut rng = Rng(seed);
    for case in 0..CASES_PER_FILE {
        // Every third case mutates a sibling (a .bin buffer, an .mtl) and keeps the file whole.
        let sibling = (case % 3 == 2 && !siblings.is_empty()).then(|| rng.below(siblings.len()));
        match sibling {
            Some(k) => {
                copy_siblings();
                std::fs::write(&target, &bytes).unwrap();
                let s = &siblings[k];
                let mutated = mutate(&std::fs::read(s).unwrap(), &mut rng);
                std::fs::write(dir.path().join(s.file_name().unwrap()), mutated).unwrap();
            }
            None => std::fs::write(&target, mutate(&bytes, &mut rng)).unwrap(),
        }
        let result = catch_unwind(AssertUnwindSafe(|| load_scene_with_warnings(&target)));
        match result {
            Err(_) => panic!("{rel}: case {case} of seed {seed} panicked"),
            Ok(Err(e)) => {
                let name = target.file_name().unwrap().to_string_lossy().into_owned();
                let message = e.to_string();
                let names_a_file = message.contains(&name)
                    || siblings.iter().any(|s| {
                        message.contains(s.file_name().unwrap().to_string_lossy().as_ref())
                    });
                assert!(
                    names_a_file,
                    "{rel}: case {case}: error names no file: {message}"
                );
            }
            Ok(Ok(_)) => {}
        }
    }
}

/// The address space a child running mutants may use: the files are small, so a reader that
/// needs more is allocating what no file holds.
const ADDRESS_SPACE_KIB: u64 = 4 << 20;

/// How long a child may take over its mutants (they take seconds).
const TIMEOUT: Duration = Duration::from_secs(600);

/// Set in a child's environment: run the mutants here.
const CHILD: &str = "REYES_FUZZ_CHILD";

/// In the test's own process: runs the test `name` again in a child process under
/// [`ADDRESS_SPACE_KIB`] and [`TIMEOUT`] and requires it to pass, returning `false`. In that
/// child: returns `true`, so the test runs its mutants.
fn limited(name: &str) -> bool {
    if std::env::var_os(CHILD).is_some() {
        return true;
    }
    let start = Instant::now();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {ADDRESS_SPACE_KIB} && exec \"$0\" \"$@\""
        ))
        .arg(std::env::current_exe().expect("the test binary"))
        .args(["--exact", name, "--nocapture", "--test-threads", "1"])
        .env(CHILD, "1")
        .spawn()
        .expect("sh runs");
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{name}: still running after {TIMEOUT:?}: a mutant hangs");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(
        status.success(),
        "{name}: the mutants' process failed ({status}): a panic above, or an abort when a \
         reader allocated past {} GiB of address space",
        ADDRESS_SPACE_KIB >> 20
    );
    false
}

#[test]
fn mutated_gltf_files_never_panic() {
    if common::shared("assets").is_none() || !limited("mutated_gltf_files_never_panic") {
        return;
    }
    let files = [
        "gltf/khronos/Box/glTF-Binary/Box.glb",
        "gltf/khronos/Box/glTF/Box.gltf",
        "gltf/khronos/BoxTextured/glTF/BoxTextured.gltf",
        "gltf/khronos/AnimatedMorphCube/glTF/AnimatedMorphCube.gltf",
        "gltf/khronos/SimpleSkin/glTF-Embedded/SimpleSkin.gltf",
        "gltf/khronos/InterpolationTest/glTF/InterpolationTest.gltf",
        "gltf/khronos/Cameras/glTF/Cameras.gltf",
        "gltf/khronos/Fox/glTF-Binary/Fox.glb",
    ];
    for (i, rel) in files.iter().enumerate() {
        fuzz(rel, 0x6c74_6600 + i as u64);
    }
}

#[test]
fn mutated_obj_files_never_panic() {
    if common::shared("assets").is_none() || !limited("mutated_obj_files_never_panic") {
        return;
    }
    let files = [
        "obj/cornell-box/cornell_box.obj",
        "obj/catmark-torus-creases/catmark_torus_creases0.obj",
        "obj/suzanne/suzanne.obj",
    ];
    for (i, rel) in files.iter().enumerate() {
        fuzz(rel, 0x6f62_6a00 + i as u64);
    }
}
