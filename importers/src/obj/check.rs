//! The validation pass run before `tobj` sees a file: the text normalised to the form `tobj`
//! parses reliably, then every line it will interpret checked, so that bad input is reported
//! with its line number and never reaches code that could panic.

use super::at_line;
use crate::ImportError;
use std::path::Path;
use std::str::SplitWhitespace;

/// The text with comments cut, each line trimmed and its keyword followed by one space, line
/// for line (so line numbers stay), which is the form `tobj` parses reliably (it splits
/// `usemtl`/`mtllib` at the first space and has no trailing comments).
pub(super) fn normalise(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        if let Some((keyword, rest)) = line.split_once(char::is_whitespace) {
            out.push_str(keyword);
            out.push(' ');
            let rest = rest.trim();
            // Vertex colours are not used, and tobj rejects a file where only some vertices
            // have them: keep x y z (and w).
            let words = rest.split_whitespace().count();
            if keyword == "v" && words == 6 {
                let xyz: Vec<&str> = rest.split_whitespace().take(3).collect();
                out.push_str(&xyz.join(" "));
            } else {
                out.push_str(rest);
            }
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

/// What [`check`] learned about a file.
pub(super) struct Summary {
    /// Polygons (faces of three or more vertices).
    pub(super) faces: usize,
    /// Every `usemtl` name with its line number.
    pub(super) usemtl: Vec<(String, usize)>,
}

/// Parses a number, requiring it to be finite.
pub(super) fn finite(
    word: Option<&str>,
    what: &str,
    path: &Path,
    line: usize,
) -> Result<f32, ImportError> {
    let word = word.ok_or_else(|| at_line(path, line, format!("{what} is missing")))?;
    let value: f32 = word
        .parse()
        .map_err(|_| at_line(path, line, format!("{what} `{word}` is not a number")))?;
    if !value.is_finite() {
        return Err(at_line(
            path,
            line,
            format!("{what} `{word}` is not a finite number"),
        ));
    }
    Ok(value)
}

/// How many elements of each kind (`v`, `vt`, `vn` lines) a file has, in all or so far.
#[derive(Clone, Copy, Default)]
struct Counts {
    /// Vertex positions.
    v: usize,
    /// Texture coordinates.
    vt: usize,
    /// Normals.
    vn: usize,
}

impl Counts {
    /// Counts one line by its keyword.
    fn add(&mut self, keyword: Option<&str>) {
        match keyword {
            Some("v") => self.v += 1,
            Some("vt") => self.vt += 1,
            Some("vn") => self.vn += 1,
            _ => {}
        }
    }
}

/// Checks every line `tobj` will interpret, so that it only sees input it handles without
/// error or panic, and reports problems with line numbers.
pub(super) fn check(
    text: &str,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<Summary, ImportError> {
    // Totals first: OBJ allows a face to name (by positive index) an element defined later.
    let mut total = Counts::default();
    for line in text.lines() {
        total.add(line.split_whitespace().next());
    }
    let mut seen = Counts::default();
    let mut summary = Summary {
        faces: 0,
        usemtl: Vec::new(),
    };
    let (mut small_faces, mut lines) = (0usize, 0usize);
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let mut words = line.split_whitespace();
        let keyword = words.next();
        match keyword {
            Some("v") => check_vertex(words, path, n)?,
            Some("vt") => {
                finite(words.next(), "texture coordinate u", path, n)?;
                finite(words.next(), "texture coordinate v", path, n)?;
            }
            Some("vn") => {
                for axis in ["x", "y", "z"] {
                    finite(words.next(), &format!("normal {axis}"), path, n)?;
                }
            }
            Some(keyword @ ("f" | "l")) => {
                let count = check_face(keyword, words, [total, seen], path, n)?;
                if keyword == "l" {
                    lines += 1;
                } else if count == 0 {
                    return Err(at_line(path, n, "a face has no vertices".to_string()));
                } else if count < 3 {
                    small_faces += 1;
                } else {
                    summary.faces += 1;
                }
            }
            Some("usemtl") => {
                let name = line.split_once(' ').map_or("", |(_, r)| r.trim());
                if name.is_empty() {
                    return Err(at_line(path, n, "usemtl names no material".to_string()));
                }
                summary.usemtl.push((name.to_string(), n));
            }
            _ => {}
        }
        seen.add(keyword);
    }
    if small_faces > 0 {
        warnings.push(format!(
            "{}: {small_faces} face(s) with fewer than three vertices ignored",
            path.display()
        ));
    }
    if lines > 0 {
        warnings.push(format!("{}: {lines} line(s) (`l`) ignored", path.display()));
    }
    Ok(summary)
}

/// Checks the words after `v` on line `n`: three finite coordinates, then nothing, a non-zero
/// w or an RGB colour.
fn check_vertex(mut words: SplitWhitespace<'_>, path: &Path, n: usize) -> Result<(), ImportError> {
    for axis in ["x", "y", "z"] {
        finite(words.next(), &format!("vertex {axis}"), path, n)?;
    }
    let rest: Vec<&str> = words.take(4).collect();
    match rest.len() {
        0 => {}
        1 => {
            let w = finite(Some(rest[0]), "vertex w", path, n)?;
            if w == 0.0 {
                return Err(at_line(path, n, "vertex w is zero".to_string()));
            }
        }
        3 => {
            for word in rest {
                finite(Some(word), "vertex colour", path, n)?;
            }
        }
        _ => {
            return Err(at_line(
                path,
                n,
                "a vertex has 3 coordinates, optionally followed by w or an RGB colour".to_string(),
            ))
        }
    }
    Ok(())
}

/// Checks the vertex references `v/vt/vn` of an `f` or `l` line against the elements the
/// file has (`[total, seen]`: in all, and before line `n`); returns how many there are.
fn check_face(
    keyword: &str,
    tokens: SplitWhitespace<'_>,
    [total, seen]: [Counts; 2],
    path: &Path,
    n: usize,
) -> Result<usize, ImportError> {
    let mut count = 0usize;
    for token in tokens {
        count += 1;
        let mut parts = token.split('/');
        let kinds = [
            ("vertex", total.v, seen.v, true),
            ("texture coordinate", total.vt, seen.vt, false),
            ("normal", total.vn, seen.vn, false),
        ];
        for (kind, total, seen, required) in kinds {
            let part = parts.next().unwrap_or("");
            if part.is_empty() {
                if required {
                    return Err(at_line(path, n, format!("`{token}` names no vertex")));
                }
                continue;
            }
            let index: i64 = part
                .parse()
                .map_err(|_| at_line(path, n, format!("`{token}` is not a vertex reference")))?;
            // Faces naming texture coordinates or normals the file lacks are accepted (the
            // control cages do it); tobj then ignores those parts.
            if keyword == "l" || (!required && total == 0) {
                continue;
            }
            check_index(kind, index, [total, seen], path, n)?;
        }
        if parts.next().is_some() {
            let message = format!("`{token}` has more than three indices");
            return Err(at_line(path, n, message));
        }
    }
    Ok(count)
}

/// Checks that a face's 1-based (or, negative, relative) `index` names one of the `kind`
/// elements the file has: `[total, seen]` in all and before the face.
fn check_index(
    kind: &str,
    index: i64,
    [total, seen]: [usize; 2],
    path: &Path,
    n: usize,
) -> Result<(), ImportError> {
    let valid = match index {
        0 => false,
        i if i > 0 => (i as u64) <= total as u64,
        i => i.unsigned_abs() <= seen as u64,
    };
    if valid {
        return Ok(());
    }
    let have = if index < 0 { seen } else { total };
    Err(at_line(
        path,
        n,
        format!(
            "a face refers to {kind} {index}, but the file has {have} {kind}{} {}",
            if have == 1 { "" } else { "s" },
            if index < 0 { "before it" } else { "in all" }
        ),
    ))
}
