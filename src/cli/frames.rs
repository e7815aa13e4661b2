//! Frame lists and numbered output names: what `--frames` and `-o out.####.exr` mean.
//!
//! A frame list is written as Blender, Nuke and RenderMan farm tools write one: `1-48`, a step
//! `1-48x2`, single frames `1,5,9`, any mix of those (`1-10,20,30-40x5`), or `all` (the file's
//! own range, resolved once the file is read). An output name holds the frame number as a run
//! of `#` (zero-padded to the run's length: `out.####.exr` → `out.0007.exr`) or as printf's
//! `%d` / `%04d`.

use std::path::{Path, PathBuf};

/// Most frames one command renders (a guard against a typo such as `1-1000000000`).
pub const MAX_FRAMES: usize = 1_000_000;

/// What `--frames` asked for, before the file is read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FrameSpec {
    /// These frames, in the order given (repeats dropped).
    List(Vec<i32>),
    /// The file's own frame range (`all`).
    All,
}

/// Parses a `--frames` value. Errors say what is wrong with which part, so clap can show them
/// with the flag's name.
pub fn parse_frames(s: &str) -> Result<FrameSpec, String> {
    let s = s.trim();
    if s.eq_ignore_ascii_case("all") {
        return Ok(FrameSpec::All);
    }
    let mut frames = Vec::new();
    for part in s.split(',') {
        let part = part.trim();
        let (range, step) = match part.split_once(['x', 'X']) {
            Some((range, step)) => (range, Some(step)),
            None => (part, None),
        };
        let (first, last) = split_range(range)
            .ok_or_else(|| format!("'{part}' is not a frame, a range A-B or a range A-BxSTEP"))?;
        let step = match step {
            None => 1,
            Some(step) => step
                .trim()
                .parse::<i64>()
                .ok()
                .filter(|&n| n > 0)
                .ok_or_else(|| format!("'{part}': the step must be a positive whole number"))?,
        };
        if last < first {
            return Err(format!("'{part}': the range runs backwards"));
        }
        let count = (i64::from(last) - i64::from(first)) / step + 1;
        if frames.len() as i64 + count > MAX_FRAMES as i64 {
            return Err(format!("'{s}' is more than {MAX_FRAMES} frames"));
        }
        let mut frame = i64::from(first);
        while frame <= i64::from(last) {
            frames.push(frame as i32);
            frame += step;
        }
    }
    let mut seen = std::collections::HashSet::new();
    frames.retain(|f| seen.insert(*f));
    Ok(FrameSpec::List(frames))
}

/// `A` or `A-B` as whole frame numbers, either of which may be negative (`-5--1`).
fn split_range(range: &str) -> Option<(i32, i32)> {
    let range = range.trim();
    let number = |x: &str| x.trim().parse::<i32>().ok();
    if let Some(f) = number(range) {
        return Some((f, f));
    }
    // The separating '-' is the first one after a digit.
    let bytes = range.as_bytes();
    let at = (1..bytes.len()).find(|&i| bytes[i] == b'-' && bytes[i - 1].is_ascii_digit())?;
    Some((number(&range[..at])?, number(&range[at + 1..])?))
}

/// The frames from `first` to `last` inclusive, for `all` once a file's range is known.
pub fn frame_range(first: i32, last: i32) -> Result<Vec<i32>, String> {
    let count = i64::from(last) - i64::from(first) + 1;
    if count < 1 {
        return Err(format!("the range {first}-{last} holds no frames"));
    }
    if count > MAX_FRAMES as i64 {
        return Err(format!(
            "the range {first}-{last} is more than {MAX_FRAMES} frames"
        ));
    }
    Ok((first..=last).collect())
}

/// Where a frame number goes in an output name: a run of `#` or a printf `%d`/`%0Nd`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Slot {
    /// Byte range of the placeholder in the file name.
    start: usize,
    end: usize,
    /// Digits to pad to.
    width: usize,
}

/// The frame-number placeholder in `name`, if any: the first run of `#`, or the first `%d` /
/// `%0Nd`. Only one placeholder is allowed, so a name cannot be read two ways.
fn find_slot(name: &str) -> Result<Option<Slot>, String> {
    let mut slots = Vec::new();
    let bytes = name.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'#' {
            let start = i;
            while i < bytes.len() && bytes[i] == b'#' {
                i += 1;
            }
            slots.push(Slot {
                start,
                end: i,
                width: i - start,
            });
            continue;
        }
        if bytes[i] == b'%' {
            let digits_end = (i + 1..bytes.len())
                .find(|&j| !bytes[j].is_ascii_digit())
                .unwrap_or(bytes.len());
            if bytes.get(digits_end) == Some(&b'd') {
                let digits = &name[i + 1..digits_end];
                if !digits.is_empty() && !digits.starts_with('0') {
                    return Err(format!(
                        "'{name}': write the frame number as %d or %0Nd (zero-padded), not %{digits}d"
                    ));
                }
                let width = digits.parse::<usize>().unwrap_or(1).clamp(1, 9);
                slots.push(Slot {
                    start: i,
                    end: digits_end + 1,
                    width,
                });
                i = digits_end + 1;
                continue;
            }
        }
        i += 1;
    }
    match slots.len() {
        0 => Ok(None),
        1 => Ok(Some(slots[0])),
        _ => Err(format!(
            "'{name}' has {} frame-number placeholders: use one run of # or one %0Nd",
            slots.len()
        )),
    }
}

/// An output path with a place for the frame number (or none, for a single frame).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputPattern {
    path: PathBuf,
    slot: Option<Slot>,
}

impl OutputPattern {
    /// Reads the placeholder of `path`'s file name (only the file name may hold one).
    pub fn new(path: &Path) -> Result<OutputPattern, String> {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let slot = find_slot(&name)?;
        if slot.is_none() {
            if let Some(parent) = path.parent() {
                if find_slot(&parent.to_string_lossy())?.is_some() {
                    return Err(format!(
                        "{}: the frame number may only be in the file name",
                        path.display()
                    ));
                }
            }
        }
        Ok(OutputPattern {
            path: path.to_path_buf(),
            slot,
        })
    }

    /// Whether the name has a place for the frame number.
    pub fn is_numbered(&self) -> bool {
        self.slot.is_some()
    }

    /// The path as given, for messages.
    pub fn pattern(&self) -> &Path {
        &self.path
    }

    /// The output of `frame`: the placeholder replaced by the number, zero-padded to its
    /// width (a negative frame keeps its sign before the digits: `-007`).
    pub fn path_for(&self, frame: i32) -> PathBuf {
        let Some(slot) = self.slot else {
            return self.path.clone();
        };
        let name = self
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let digits = format!("{:0width$}", frame.unsigned_abs(), width = slot.width);
        let sign = if frame < 0 { "-" } else { "" };
        let numbered = format!("{}{sign}{digits}{}", &name[..slot.start], &name[slot.end..]);
        self.path.with_file_name(numbered)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn list(s: &str) -> Vec<i32> {
        match parse_frames(s).unwrap() {
            FrameSpec::List(v) => v,
            FrameSpec::All => panic!("{s} read as all"),
        }
    }

    #[test]
    fn frame_lists_read_as_farm_tools_write_them() {
        assert_eq!(list("1-5"), [1, 2, 3, 4, 5]);
        assert_eq!(list("1-9x4"), [1, 5, 9]);
        assert_eq!(list("1-10x4"), [1, 5, 9]);
        assert_eq!(list("1,5,9"), [1, 5, 9]);
        assert_eq!(list("3"), [3]);
        assert_eq!(list("1-3,2-4,10"), [1, 2, 3, 4, 10]);
        assert_eq!(list("-2-1"), [-2, -1, 0, 1]);
        assert_eq!(list("-5--3"), [-5, -4, -3]);
        assert_eq!(parse_frames("ALL"), Ok(FrameSpec::All));
        for bad in [
            "", "1-", "a-b", "5-1", "1-9x0", "1-9x-2", "1.5", "1,,2", "1-2-3",
        ] {
            assert!(parse_frames(bad).is_err(), "{bad} accepted");
        }
        assert!(parse_frames("1-2000000000").is_err());
        assert_eq!(frame_range(1, 3), Ok(vec![1, 2, 3]));
        assert!(frame_range(3, 1).is_err());
    }

    #[test]
    fn output_names_take_the_frame_number() {
        let p = |s: &str| OutputPattern::new(Path::new(s)).unwrap();
        assert_eq!(p("out.####.exr").path_for(7), Path::new("out.0007.exr"));
        assert_eq!(p("out.#.png").path_for(123), Path::new("out.123.png"));
        assert_eq!(
            p("a/b/out.%04d.exr").path_for(12),
            Path::new("a/b/out.0012.exr")
        );
        assert_eq!(p("out%d.png").path_for(5), Path::new("out5.png"));
        assert_eq!(p("out.###.exr").path_for(-7), Path::new("out.-007.exr"));
        assert!(!p("out.exr").is_numbered());
        assert_eq!(p("out.exr").path_for(9), Path::new("out.exr"));
        for bad in ["a.##.#.exr", "a.%4d.exr", "a.%d.%d.png", "dir##/a.png"] {
            assert!(
                OutputPattern::new(Path::new(bad)).is_err(),
                "{bad} accepted"
            );
        }
        // A percent sign that is not a placeholder is part of the name.
        assert!(!p("100%.png").is_numbered());
    }
}
