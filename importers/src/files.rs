//! Reading the files a scene names, as untrusted input: every read is bounded and every
//! reference an asset makes is confined to the asset's own folder tree.
//!
//! A renderer on a farm reads files it did not write. So:
//! - [`read_bounded`] reads regular files only (never a device, FIFO or folder: `/dev/zero`
//!   or a symlink to it is refused before it is opened), of at most a limit that depends on
//!   the kind of file ([`Kind`]), and never more bytes than that limit even if the file grows
//!   while it is read. Exceeding the limit is an error naming the file and the limit.
//! - [`confine`] resolves a reference made by a glTF or OBJ file (a buffer or image URI, an
//!   `mtllib`, a texture map) against the asset's folder and refuses it, naming the reference,
//!   when the result (after symlinks) leaves that folder's tree, unless external files are
//!   allowed (`--allow-external-files`). Nothing outside is opened, so an error can never
//!   quote bytes of a file the user did not name.

use std::fs::File;
use std::io::Read;
use std::path::{Component, Path, PathBuf};

use crate::scene::limits::{check_regular_file, read_regular_file};
use crate::ImportError;

/// One mebibyte.
const MIB: u64 = 1 << 20;

/// The kinds of file read, each with its own size limit: a limit proportional to what such a
/// file sensibly holds keeps a wrong or hostile reference from filling memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A scene or asset file named by the user or included: native JSON, glTF JSON or GLB,
    /// OBJ, a patch file (4 GiB).
    Scene,
    /// A binary buffer a native scene names (`buffer`), 4 GiB; a glTF buffer is read up to its
    /// declared `byteLength` instead.
    Buffer,
    /// A texture image file (PNG, JPEG, EXR), 1 GiB compressed.
    Image,
    /// A small text file that names other things: an MTL library, a reference case, a
    /// converter's report (256 MiB).
    Text,
}

impl Kind {
    /// The most bytes a file of this kind may have.
    pub const fn limit(self) -> u64 {
        match self {
            Kind::Scene | Kind::Buffer => 4096 * MIB,
            Kind::Image => 1024 * MIB,
            Kind::Text => 256 * MIB,
        }
    }

    /// What the file is, in messages.
    fn what(self) -> &'static str {
        match self {
            Kind::Scene => "a scene file",
            Kind::Buffer => "a buffer file",
            Kind::Image => "an image file",
            Kind::Text => "a text file of its kind",
        }
    }
}

/// An I/O error of `kind` saying `message`.
fn io_error(kind: std::io::ErrorKind, message: String) -> std::io::Error {
    std::io::Error::new(kind, message)
}

/// Reads the file at `path`, of kind `kind`, whole: a regular file of at most
/// [`Kind::limit`] bytes. The error names the file and, when the limit is exceeded, the limit.
pub fn read_bounded(path: &Path, kind: Kind) -> Result<Vec<u8>, ImportError> {
    read_regular_file(path, kind.limit()).map_err(|source| wrap(path, kind, source))
}

/// Reads the first `length` bytes of the regular file at `path` (a glTF buffer: its declared
/// `byteLength`); a file shorter than that is an error naming the file and both lengths.
pub fn read_prefix(path: &Path, length: u64) -> Result<Vec<u8>, ImportError> {
    let fail = |source| wrap(path, Kind::Buffer, source);
    if length > Kind::Buffer.limit() {
        return Err(fail(io_error(
            std::io::ErrorKind::InvalidData,
            format!("the buffer's byteLength {length} is more than the limit"),
        )));
    }
    let size = check_regular_file(path, u64::MAX).map_err(fail)?;
    if size < length {
        return Err(fail(io_error(
            std::io::ErrorKind::UnexpectedEof,
            format!("the file is shorter ({size} bytes) than the buffer's byteLength ({length})"),
        )));
    }
    let mut bytes = Vec::with_capacity(length as usize);
    File::open(path)
        .map_err(fail)?
        .take(length)
        .read_to_end(&mut bytes)
        .map_err(fail)?;
    if (bytes.len() as u64) < length {
        return Err(fail(io_error(
            std::io::ErrorKind::UnexpectedEof,
            "the file shrank while being read".to_string(),
        )));
    }
    Ok(bytes)
}

/// Checks that `path` is a regular file of at most [`Kind::limit`] bytes without opening it
/// (for files another program reads, such as a USD stage); the error names the file.
pub fn check_bounded(path: &Path, kind: Kind) -> Result<(), ImportError> {
    check_regular_file(path, kind.limit())
        .map(|_| ())
        .map_err(|source| wrap(path, kind, source))
}

/// Reads a text file of kind `kind` as UTF-8 (bad sequences replaced), bounded as
/// [`read_bounded`].
pub fn read_text_lossy(path: &Path, kind: Kind) -> Result<String, ImportError> {
    read_bounded(path, kind).map(|b| String::from_utf8_lossy(&b).into_owned())
}

fn wrap(path: &Path, kind: Kind, source: std::io::Error) -> ImportError {
    let source = match source.kind() {
        std::io::ErrorKind::InvalidData => io_error(
            source.kind(),
            format!(
                "{source} ({} may have at most {} bytes)",
                kind.what(),
                kind.limit()
            ),
        ),
        _ => source,
    };
    ImportError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Extensions of the files [`Sequence::open`](crate::sequence::Sequence::open) reads, as a
/// folder given in a scene file's place is searched for them.
const SCENE_EXTENSIONS: [&str; 9] = [
    "json", "gltf", "glb", "obj", "usd", "usda", "usdc", "usdz", "bpt",
];

/// Folders below a folder given as a scene that are searched for scene files to suggest.
const FOLDER_SEARCH_DEPTH: usize = 2;

/// Most folder entries read while searching (a large tree is not walked whole).
const FOLDER_SEARCH_ENTRIES: usize = 4096;

/// Most scene files a folder's error suggests.
const FOLDER_SUGGESTIONS: usize = 6;

/// Refuses a folder given where a scene file belongs, naming the scene files found in it (a
/// downloaded sample asset is a folder such as `Fox/` holding `glTF/Fox.gltf` and
/// `glTF-Binary/Fox.glb`); anything else passes, to be read or refused by its reader.
pub fn refuse_folder(path: &Path) -> Result<(), ImportError> {
    if !path.is_dir() {
        return Ok(());
    }
    let mut found = Vec::new();
    let mut folders = vec![(path.to_path_buf(), 0)];
    let mut read = 0;
    'walk: while let Some((folder, depth)) = folders.pop() {
        let Ok(entries) = std::fs::read_dir(&folder) else {
            continue;
        };
        for entry in entries.flatten() {
            if read == FOLDER_SEARCH_ENTRIES {
                break 'walk;
            }
            read += 1;
            let (p, Ok(kind)) = (entry.path(), entry.file_type()) else {
                continue;
            };
            if kind.is_dir() && depth < FOLDER_SEARCH_DEPTH {
                folders.push((p, depth + 1));
            } else if kind.is_file() && has_scene_extension(&p) {
                found.push(p);
            }
        }
    }
    found.sort();
    let message = if found.is_empty() {
        // Stopped at the cap, the walk may have missed some.
        let searched = if read == FOLDER_SEARCH_ENTRIES {
            format!(" (in the first {FOLDER_SEARCH_ENTRIES} entries read)")
        } else {
            String::new()
        };
        format!(
            "a folder, not a scene file, and no scene file ({}) is in it or {FOLDER_SEARCH_DEPTH} \
             folders below{searched}",
            SCENE_EXTENSIONS.map(|e| format!(".{e}")).join(", ")
        )
    } else {
        let more = found.len().saturating_sub(FOLDER_SUGGESTIONS);
        let names: Vec<String> = (found.iter().take(FOLDER_SUGGESTIONS))
            .map(|f| f.strip_prefix(path).unwrap_or(f).display().to_string())
            .collect();
        let more = if more > 0 {
            format!(" and {more} more")
        } else {
            String::new()
        };
        format!(
            "a folder, not a scene file: give one of the scene files in it: {}{more}",
            names.join(", ")
        )
    };
    Err(ImportError::Io {
        path: path.to_path_buf(),
        source: io_error(std::io::ErrorKind::InvalidInput, message),
    })
}

/// Whether `path` ends in one of [`SCENE_EXTENSIONS`] (in any case).
fn has_scene_extension(path: &Path) -> bool {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .is_some_and(|e| SCENE_EXTENSIONS.contains(&e.as_str()))
}

/// Whether an asset's references may leave its folder tree (`--allow-external-files`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum References {
    /// Only files inside the asset's folder tree, after symlinks (the default).
    #[default]
    Confined,
    /// Any file the asset names.
    External,
}

/// Resolves `reference`, a relative or absolute path (or a `file://` URI) that a file of an
/// asset names, against the folder `from` it is relative to (the asset file's, or an MTL
/// library's). Confined, the result must lie inside the folder tree `root` (the asset file's
/// folder), both as written and after symlinks; the error says why in words, naming the
/// reference. Nothing is opened here, so a refused file is never read and no error can quote
/// its bytes.
pub fn confine(
    root: &Path,
    from: &Path,
    reference: &str,
    refs: References,
) -> Result<PathBuf, String> {
    let stripped = reference.strip_prefix("file://").unwrap_or(reference);
    let joined = from.join(stripped);
    if refs == References::External {
        return Ok(joined);
    }
    let outside = || {
        format!(
            "`{reference}` is outside the asset's folder and is not read \
             (--allow-external-files allows it)"
        )
    };
    // As written first, so that `../x` is refused whether or not it exists.
    let (Some(root_lexical), Some(file_lexical)) = (lexical(root), lexical(&joined)) else {
        return Err(outside());
    };
    if !file_lexical.starts_with(&root_lexical) {
        return Err(outside());
    }
    // Then after symlinks: the file, or its nearest folder that exists, must resolve inside
    // the folder too (a folder that does not exist, as for a scene held in memory, has no
    // symlinks to follow).
    let Ok(real_root) = std::fs::canonicalize(&root_lexical) else {
        return Ok(joined);
    };
    let existing = file_lexical
        .ancestors()
        .find_map(|a| std::fs::canonicalize(a).ok());
    match existing {
        Some(real) if !real.starts_with(&real_root) => Err(outside()),
        _ => Ok(joined),
    }
}

/// `path` made absolute with `.` and `..` resolved as written (no symlinks followed); `None`
/// when it climbs above the file system's root.
fn lexical(path: &Path) -> Option<PathBuf> {
    let absolute = std::path::absolute(if path.as_os_str().is_empty() {
        Path::new(".")
    } else {
        path
    })
    .ok()?;
    let mut out = PathBuf::new();
    for c in absolute.components() {
        match c {
            Component::ParentDir => {
                if !out.pop() {
                    return None;
                }
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_given_as_a_scene_is_refused_with_the_scene_files_in_it() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        for (folder, file) in [
            ("glTF", "Fox.gltf"),
            ("glTF-Binary", "Fox.GLB"),
            ("glTF", "Texture.png"),
            ("a/b/c", "deep.obj"),
            ("textures", "Texture.png"),
        ] {
            std::fs::create_dir_all(root.join(folder)).unwrap();
            std::fs::write(root.join(folder).join(file), "").unwrap();
        }
        let e = refuse_folder(root).unwrap_err().to_string();
        assert!(e.starts_with(&root.display().to_string()), "{e}");
        assert!(
            e.ends_with("give one of the scene files in it: glTF/Fox.gltf, glTF-Binary/Fox.GLB"),
            "{e}: the scene files two folders deep, not the texture nor deeper files"
        );
        let e = refuse_folder(&root.join("textures"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no scene file (.json, .gltf"), "{e}");
        assert!(refuse_folder(&root.join("glTF/Fox.gltf")).is_ok());
        assert!(refuse_folder(&root.join("missing.gltf")).is_ok());
    }

    #[test]
    fn devices_and_oversized_files_are_refused_unopened() {
        let e = read_bounded(Path::new("/dev/zero"), Kind::Image).unwrap_err();
        assert!(e.to_string().contains("/dev/zero") && e.to_string().contains("not a regular"));
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("big.png");
        // A sparse file past the limit costs nothing to make.
        File::create(&big)
            .unwrap()
            .set_len(Kind::Image.limit() + 1)
            .unwrap();
        let e = read_bounded(&big, Kind::Image).unwrap_err().to_string();
        assert!(e.contains("big.png") && e.contains("1073741824"), "{e}");
        let small = dir.path().join("small.bin");
        std::fs::write(&small, b"0123456789").unwrap();
        assert_eq!(read_prefix(&small, 4).unwrap(), b"0123");
        let e = read_prefix(&small, 11).unwrap_err().to_string();
        assert!(e.contains("shorter (10 bytes)"), "{e}");
        assert_eq!(read_bounded(&small, Kind::Text).unwrap().len(), 10);
    }

    #[test]
    fn references_stay_inside_the_assets_folder() {
        let dir = tempfile::tempdir().unwrap();
        let asset = dir.path().join("asset");
        std::fs::create_dir_all(asset.join("textures")).unwrap();
        std::fs::write(asset.join("textures/a.png"), b"x").unwrap();
        std::fs::write(dir.path().join("secret"), b"x").unwrap();
        let ok = |r: &str| confine(&asset, &asset, r, References::Confined);
        assert_eq!(ok("textures/a.png").unwrap(), asset.join("textures/a.png"));
        assert!(ok("textures/../textures/a.png").is_ok());
        assert!(ok("missing.png").is_ok());
        assert!(ok("textures/new/missing.png").is_ok());
        for bad in [
            "../secret",
            "/etc/passwd",
            "file:///etc/passwd",
            "a/../../secret",
        ] {
            let e = ok(bad).unwrap_err();
            assert!(
                e.contains(bad) && e.contains("--allow-external-files"),
                "{e}"
            );
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(dir.path().join("secret"), asset.join("link")).unwrap();
            assert!(
                ok("link").is_err(),
                "a symlink out of the folder is outside"
            );
        }
        assert!(confine(&asset, &asset, "../secret", References::External).is_ok());
        // An MTL library's maps resolve against its own folder, inside the OBJ's.
        let maps = asset.join("textures");
        assert!(confine(&asset, &maps, "a.png", References::Confined).is_ok());
        assert!(confine(&asset, &maps, "../../secret", References::Confined).is_err());
    }
}
