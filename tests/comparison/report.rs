//! The report of a reference run: for each case a PNG of the reference, our render and the
//! FLIP error map side by side, and an `index.html` listing every case with its figures, so a
//! failure can be looked at rather than guessed at.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{error_map_rgb8, Comparison, Image};

/// What became of one case.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Within tolerance, as expected.
    Pass,
    /// Outside tolerance (or not renderable) though nothing is expected to fail.
    Fail,
    /// Outside tolerance, waiting on the features named.
    ExpectedFail,
    /// Within tolerance though marked as waiting on features: the mark must go.
    UnexpectedPass,
}

impl Outcome {
    /// Whether the run as a whole may pass with this outcome.
    pub fn is_ok(&self) -> bool {
        matches!(self, Outcome::Pass | Outcome::ExpectedFail)
    }

    fn label(&self) -> &'static str {
        match self {
            Outcome::Pass => "pass",
            Outcome::Fail => "FAIL",
            Outcome::ExpectedFail => "expected fail",
            Outcome::UnexpectedPass => "UNEXPECTED PASS",
        }
    }
}

/// One case's entry in the report.
#[derive(Debug, Clone)]
pub struct Entry {
    /// The case name.
    pub name: String,
    /// The case file.
    pub case_path: PathBuf,
    /// What became of it.
    pub outcome: Outcome,
    /// The figures, when both images exist.
    pub comparison: Option<Comparison>,
    /// The tolerance in words.
    pub tolerance: String,
    /// Features the case waits on.
    pub fails_until: Vec<String>,
    /// Why it failed (missed thresholds or an error), or notes.
    pub detail: String,
}

/// Writes `NAME.png` (reference | ours | FLIP error map) for one case into `dir`.
pub fn write_panels(
    dir: &Path,
    name: &str,
    reference: &Image,
    ours: &Image,
    comparison: &Comparison,
) -> Result<(), String> {
    let (w, h) = (reference.width, reference.height);
    let panels = [
        reference.srgb8(),
        ours.srgb8(),
        error_map_rgb8(comparison, w, h),
    ];
    let mut out = image::RgbImage::new(3 * w as u32, h as u32);
    for (k, panel) in panels.iter().enumerate() {
        for y in 0..h {
            for x in 0..w {
                let i = 3 * (y * w + x);
                let px = image::Rgb([panel[i], panel[i + 1], panel[i + 2]]);
                out.put_pixel((k * w + x) as u32, y as u32, px);
            }
        }
    }
    let path = dir.join(format!("{name}.png"));
    out.save(&path)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes `index.html` in `dir` listing every entry; returns its path.
pub fn write_index(dir: &Path, entries: &[Entry]) -> Result<PathBuf, String> {
    let mut html = String::from(
        "<!doctype html>\n<meta charset=\"utf-8\">\n<title>reyes reference comparison</title>\n\
         <style>body{font-family:sans-serif;background:#222;color:#ddd}td,th{padding:4px 8px;\
         vertical-align:top}.FAIL,.UNEXPECTED{color:#f66;font-weight:bold}.pass{color:#6c6}\
         img{image-rendering:pixelated}</style>\n\
         <h1>reyes against Cycles</h1>\n<p>Each picture: Cycles reference | reyes | FLIP error \
         (magma: black none, yellow most).</p>\n<table>\n<tr><th>case</th><th>outcome</th>\
         <th>mean FLIP</th><th>PSNR dB</th><th>tolerance</th><th>waits on</th><th>detail</th>\
         </tr>\n",
    );
    for e in entries {
        let (flip, psnr) = match &e.comparison {
            Some(c) => (format!("{:.4}", c.flip_mean), format!("{:.2}", c.psnr_db)),
            None => ("—".into(), "—".into()),
        };
        let class = e.outcome.label().split(' ').next().unwrap_or("");
        let _ = writeln!(
            html,
            "<tr><td>{name}<br><small>{case}</small></td><td class=\"{class}\">{label}</td>\
             <td>{flip}</td><td>{psnr}</td><td>{tol}</td><td>{waits}</td><td>{detail}</td></tr>",
            name = escape(&e.name),
            case = escape(&e.case_path.display().to_string()),
            label = e.outcome.label(),
            tol = escape(&e.tolerance),
            waits = escape(&e.fails_until.join(", ")),
            detail = escape(&e.detail),
        );
        if e.comparison.is_some() {
            let _ = writeln!(
                html,
                "<tr><td colspan=\"7\"><img src=\"{}.png\" alt=\"{}\"></td></tr>",
                escape(&e.name),
                escape(&e.name)
            );
        }
    }
    html.push_str("</table>\n");
    let path = dir.join("index.html");
    std::fs::write(&path, html).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
