//! Readers for the two classic bicubic Bezier patch files: `.bpt` and Newell's teaset index
//! format.
//!
//! `.bpt`: the first line is the patch count; each patch is a line `3 3` (its degrees in u and
//! v; only bicubic is supported) and then 16 lines `x y z`, u varying fastest.
//!
//! Teaset (`teapot`, `teacup`, `teaspoon`, no extension): the first line is the patch count, then
//! one line per patch of 16 comma-separated 1-based vertex indices (u fastest), then the vertex
//! count, then one `x,y,z` line per vertex.
//!
//! Both give 16 control points per patch in file order. Errors name the file and the line; every
//! count is checked against the number of lines in the file before anything is allocated from
//! it, and numbers must be finite. Blank lines are ignored (line numbers still count them).

use crate::defaults;
use crate::files;
use crate::scene::{static_samples, Basis, Object, Options, Primitive, SceneDescription};
use crate::ImportError;
use glam::Vec3;
use std::path::Path;

/// Control points per bicubic patch.
const PATCH_POINTS: usize = 16;

/// A non-blank line and its 1-based line number.
type Line<'a> = (usize, &'a str);

/// The non-blank lines of `text` with their line numbers.
fn lines(text: &str) -> Vec<Line<'_>> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty())
        .collect()
}

/// Tokens of a line, separated by commas and/or white space.
fn tokens(line: &str) -> impl Iterator<Item = &str> {
    line.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
}

fn invalid(path: &Path, line: usize, message: impl Into<String>) -> ImportError {
    ImportError::Invalid {
        path: path.to_path_buf(),
        location: format!("line {line}"),
        message: message.into(),
    }
}

/// Reads a file as UTF-8 text, for the line-based readers and the native format, bounded as a
/// scene file ([`files::read_bounded`]).
pub(crate) fn read_text(path: &Path) -> Result<String, ImportError> {
    let bytes = files::read_bounded(path, files::Kind::Scene)?;
    String::from_utf8(bytes).map_err(|e| ImportError::Invalid {
        path: path.to_path_buf(),
        location: format!("byte {}", e.utf8_error().valid_up_to()),
        message: "the file is not UTF-8 text".to_string(),
    })
}

/// Parses a line holding exactly one count.
fn count_line(path: &Path, (n, line): Line<'_>, what: &str) -> Result<usize, ImportError> {
    let mut t = tokens(line);
    match (t.next().map(str::parse::<u32>), t.next()) {
        (Some(Ok(c)), None) => Ok(c as usize),
        _ => Err(invalid(
            path,
            n,
            format!("expected the {what} (one non-negative integer), found `{line}`"),
        )),
    }
}

/// Parses a line of exactly three finite numbers.
fn point_line(path: &Path, (n, line): Line<'_>) -> Result<Vec3, ImportError> {
    let mut xyz = [0.0f32; 3];
    let mut t = tokens(line);
    for v in xyz.iter_mut() {
        let tok = t.next().ok_or_else(|| {
            invalid(
                path,
                n,
                format!("expected three numbers `x y z`, found `{line}`"),
            )
        })?;
        *v = tok
            .parse::<f32>()
            .map_err(|_| invalid(path, n, format!("`{tok}` is not a number")))?;
        if !v.is_finite() {
            return Err(invalid(path, n, format!("`{tok}` is not a finite number")));
        }
    }
    if t.next().is_some() {
        return Err(invalid(
            path,
            n,
            format!("expected three numbers `x y z`, found `{line}`"),
        ));
    }
    Ok(Vec3::from_array(xyz))
}

/// The first non-blank line, which both formats start with, and the patch count it holds (one
/// or more).
fn patch_count<'a>(path: &Path, lines: &[Line<'a>]) -> Result<(Line<'a>, usize), ImportError> {
    let first = *lines
        .first()
        .ok_or_else(|| invalid(path, 1, "the file is empty; expected the patch count"))?;
    let count = count_line(path, first, "patch count")?;
    if count == 0 {
        return Err(invalid(path, first.0, "the patch count is 0"));
    }
    Ok((first, count))
}

/// Parses `.bpt` text (see the module documentation); `path` is used in messages. It exists so
/// tests and embedded data can be read without a file.
pub fn parse_bpt(text: &str, path: &Path) -> Result<Vec<Vec3>, ImportError> {
    let lines = lines(text);
    let (first, count) = patch_count(path, &lines)?;
    let per_patch = 1 + PATCH_POINTS;
    let needed = count
        .checked_mul(per_patch)
        .and_then(|n| n.checked_add(1))
        .unwrap_or(usize::MAX);
    if lines.len() < needed {
        let last = lines.last().map_or(first.0, |l| l.0);
        return Err(invalid(
            path,
            last,
            format!(
                "the file ends early: {count} patches need {needed} non-blank lines, \
                 the file has {}",
                lines.len()
            ),
        ));
    }
    if lines.len() > needed {
        return Err(invalid(
            path,
            lines[needed].0,
            format!("unexpected content after the last of {count} patches"),
        ));
    }
    let mut points = Vec::with_capacity(count * PATCH_POINTS);
    for patch in lines[1..].chunks_exact(per_patch) {
        let (n, header) = patch[0];
        let degrees: Vec<&str> = tokens(header).collect();
        let parsed: Option<Vec<u32>> = degrees.iter().map(|t| t.parse().ok()).collect();
        match parsed.as_deref() {
            Some([3, 3]) => {}
            Some([du, dv]) => {
                return Err(invalid(
                    path,
                    n,
                    format!(
                        "patch {} has degrees {du} {dv}; only bicubic patches (`3 3`) are \
                         supported",
                        points.len() / PATCH_POINTS + 1
                    ),
                ))
            }
            _ => {
                return Err(invalid(
                    path,
                    n,
                    format!("expected the patch degrees `3 3`, found `{header}`"),
                ))
            }
        }
        for &line in &patch[1..] {
            points.push(point_line(path, line)?);
        }
    }
    Ok(points)
}

/// Parses Newell teaset index text (see the module documentation); `path` is used in messages.
/// It exists so tests and embedded data can be read without a file.
pub fn parse_teaset(text: &str, path: &Path) -> Result<Vec<Vec3>, ImportError> {
    let lines = lines(text);
    let (first, count) = patch_count(path, &lines)?;
    // The patch lines, then the vertex-count line.
    if lines.len() < count.saturating_add(2) {
        let last = lines.last().map_or(first.0, |l| l.0);
        return Err(invalid(
            path,
            last,
            format!(
                "the file ends early: {count} patch lines and a vertex count need {} \
                 non-blank lines, the file has {}",
                count + 2,
                lines.len()
            ),
        ));
    }
    let patch_lines = &lines[1..=count];
    let mut indices = Vec::with_capacity(count * PATCH_POINTS);
    for &(n, line) in patch_lines {
        let toks: Vec<&str> = tokens(line).collect();
        if toks.len() != PATCH_POINTS {
            return Err(invalid(
                path,
                n,
                format!(
                    "expected 16 comma-separated vertex indices, found {}",
                    toks.len()
                ),
            ));
        }
        for tok in toks {
            let i: u32 = tok.parse().map_err(|_| {
                invalid(
                    path,
                    n,
                    format!("`{tok}` is not a vertex index (a positive integer)"),
                )
            })?;
            indices.push((n, i));
        }
    }
    let vcount_line = lines[count + 1];
    let vcount = count_line(path, vcount_line, "vertex count")?;
    let vertex_lines = &lines[count + 2..];
    if vertex_lines.len() != vcount {
        let at = if vertex_lines.len() > vcount {
            vertex_lines[vcount].0
        } else {
            lines.last().map_or(vcount_line.0, |l| l.0)
        };
        return Err(invalid(
            path,
            at,
            format!(
                "the vertex count on line {} is {vcount} but {} vertex lines follow it",
                vcount_line.0,
                vertex_lines.len()
            ),
        ));
    }
    let vertices = vertex_lines
        .iter()
        .map(|&l| point_line(path, l))
        .collect::<Result<Vec<_>, _>>()?;
    indices
        .iter()
        .map(|&(n, i)| {
            if i == 0 || i as usize > vcount {
                Err(invalid(
                    path,
                    n,
                    format!("vertex index {i} is out of range 1..={vcount}"),
                ))
            } else {
                Ok(vertices[i as usize - 1])
            }
        })
        .collect()
}

/// Whether `text` looks like a Newell teaset index file: a lone count on the first non-blank
/// line and 16 comma-separated integers on the second. It exists so extension-less files can be
/// recognised without guessing from their names.
pub fn looks_like_teaset(text: &str) -> bool {
    let mut it = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let (Some(first), Some(second)) = (it.next(), it.next()) else {
        return false;
    };
    first.parse::<u32>().is_ok()
        && second.contains(',')
        && second.split(',').count() == PATCH_POINTS
        && second.split(',').all(|t| t.trim().parse::<u32>().is_ok())
}

/// Reads a `.bpt` file. It exists for `load_scene` and the `patch_file` primitive.
pub fn read_bpt(path: &Path) -> Result<Vec<Vec3>, ImportError> {
    parse_bpt(&read_text(path)?, path)
}

/// Reads a Newell teaset index file. It exists for `load_scene` and the `patch_file` primitive.
pub fn read_teaset(path: &Path) -> Result<Vec<Vec3>, ImportError> {
    parse_teaset(&read_text(path)?, path)
}

/// Reads either patch format: `.bpt` by its extension, otherwise a teaset index file if the
/// contents look like one. It exists so the `patch_file` primitive accepts both.
pub fn read_patch_file(path: &Path) -> Result<Vec<Vec3>, ImportError> {
    let text = read_text(path)?;
    let is_bpt = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("bpt"));
    if is_bpt {
        parse_bpt(&text, path)
    } else if looks_like_teaset(&text) {
        parse_teaset(&text, path)
    } else {
        Err(invalid(
            path,
            1,
            "not a patch file: expected a .bpt file or a Newell teaset index file \
             (patch count, then lines of 16 comma-separated vertex indices)",
        ))
    }
}

/// A whole scene around a patch file loaded on its own: the patches as one Bezier object with
/// the default material, turned from Newell's Z-up to Y-up, default options, the
/// [`defaults::auto_camera`] framing for the default aspect, and [`defaults::default_lights`].
/// It exists so `reyes render teapot.bpt` needs no scene file.
pub fn patch_scene(points: Vec<Vec3>, path: &Path) -> SceneDescription {
    let options = Options::default();
    let object_to_world = defaults::z_up_to_y_up();
    let object = Object {
        name: path.file_stem().map_or_else(
            || "patches".to_string(),
            |s| s.to_string_lossy().into_owned(),
        ),
        material: None,
        object_to_world: static_samples(object_to_world),
        deformation: Vec::new(),
        primitive: Primitive::BicubicPatches {
            u_basis: Basis::Bezier,
            v_basis: Basis::Bezier,
            points,
        },
    };
    let objects = vec![object];
    let (min, max) = defaults::world_bound(&objects).unwrap_or((Vec3::ZERO, Vec3::ZERO));
    let aspect = options.resolution[0] as f32 / options.resolution[1] as f32;
    SceneDescription {
        camera: defaults::auto_camera(min, max, aspect),
        options,
        lights: defaults::default_lights(),
        materials: Vec::new(),
        objects,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("t.bpt")
    }

    fn one_patch(header: &str) -> String {
        let mut s = format!("1\n{header}\n");
        for i in 0..16 {
            s += &format!("{} {} 0\n", i % 4, i / 4);
        }
        s
    }

    #[test]
    fn bpt_one_patch() {
        let pts = parse_bpt(&one_patch("3 3"), p()).unwrap();
        assert_eq!(pts.len(), 16);
        assert_eq!(pts[5], Vec3::new(1.0, 1.0, 0.0));
    }

    #[test]
    fn bpt_errors_name_lines() {
        let e = parse_bpt(&one_patch("3 2"), p()).unwrap_err().to_string();
        assert!(
            e.contains("t.bpt: line 2:") && e.contains("degrees 3 2"),
            "{e}"
        );
        let e = parse_bpt(&one_patch("x"), p()).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("`3 3`"), "{e}");
        let e = parse_bpt(&one_patch("3 3").replace("2 1 0", "2 nan 0"), p())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 9:") && e.contains("not a finite"), "{e}");
        let e = parse_bpt(&one_patch("3 3").replace("2 1 0", "2 1"), p())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 9:") && e.contains("three numbers"), "{e}");
        let e = parse_bpt("4000000000\n3 3\n", p()).unwrap_err().to_string();
        assert!(e.contains("ends early"), "{e}");
        let e = parse_bpt("", p()).unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("empty"), "{e}");
        let e = parse_bpt(&(one_patch("3 3") + "1 2 3\n"), p())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 19:") && e.contains("after the last"),
            "{e}"
        );
    }

    #[test]
    fn teaset_small() {
        let mut s = "1\n".to_string();
        s += &(1..=16)
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(",");
        s += "\n16\n";
        for i in 0..16 {
            s += &format!("{},{},0.5\n", i % 4, i / 4);
        }
        assert!(looks_like_teaset(&s));
        let pts = parse_teaset(&s, p()).unwrap();
        assert_eq!(pts[15], Vec3::new(3.0, 3.0, 0.5));
        let bad = s.replacen(",16\n", ",17\n", 1);
        let e = parse_teaset(&bad, p()).unwrap_err().to_string();
        assert!(
            e.contains("line 2:") && e.contains("17 is out of range"),
            "{e}"
        );
        let bad = s.replacen("1,2,3", "1,3", 1);
        let e = parse_teaset(&bad, p()).unwrap_err().to_string();
        assert!(e.contains("line 2:") && e.contains("found 15"), "{e}");
        let bad = s.replacen("\n16\n", "\n99999999\n", 1);
        let e = parse_teaset(&bad, p()).unwrap_err().to_string();
        assert!(e.contains("vertex count on line 3 is 99999999"), "{e}");
        assert!(!looks_like_teaset(&one_patch("3 3")));
    }
}
