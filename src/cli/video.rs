//! What a sequence becomes once its frames are written: a video through ffmpeg (H.264 MP4 in
//! yuv420p, which browsers play, or an animated GIF) and a contact sheet (every frame shrunk
//! into one PNG, each labelled with its number), both made from the sequence's PNG frames.

use std::path::{Path, PathBuf};
use std::process::Command;

use clap::Args;
use image::{imageops, Rgba, RgbaImage};
use reyes::render::partial_path;
use reyes_scene::Output;

use super::frames::OutputPattern;
use super::Failure;

/// The flags that turn a sequence into a video and a contact sheet.
#[derive(Args, Default)]
pub struct MovieArgs {
    /// Make a video of the frames: .mp4 (H.264, yuv420p: plays in browsers) or .gif, through
    /// ffmpeg (Debian's `ffmpeg` package), from the sequence's PNG frames.
    #[arg(long, value_name = "FILE")]
    pub video: Option<PathBuf>,
    /// Tile the frames, each labelled with its number, into one PNG for a look at the whole
    /// sequence.
    #[arg(long, value_name = "FILE")]
    pub contact_sheet: Option<PathBuf>,
}

/// The video formats `--video` writes, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum VideoFormat {
    Mp4,
    Gif,
}

/// The format of a `--video` name.
fn video_format(path: &Path) -> Result<VideoFormat, String> {
    match path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .as_deref()
    {
        Some("mp4") => Ok(VideoFormat::Mp4),
        Some("gif") => Ok(VideoFormat::Gif),
        _ => Err(format!(
            "--video {}: use a .mp4 (H.264) or .gif name",
            path.display()
        )),
    }
}

/// Checks, before anything renders, that a `--video` can be made: a known format and ffmpeg
/// on PATH.
pub fn check_ffmpeg(args: &MovieArgs) -> Result<(), String> {
    let Some(video) = &args.video else {
        return Ok(());
    };
    video_format(video)?;
    let found = Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success());
    if found {
        Ok(())
    } else {
        Err(format!(
            "--video {}: ffmpeg is not on PATH; install it (Debian and Ubuntu: apt install \
             ffmpeg) or leave out --video",
            video.display()
        ))
    }
}

/// What to make after the frames, with the PNG frames it is made from.
pub struct Movie {
    video: Option<PathBuf>,
    sheet: Option<PathBuf>,
    frames: Option<OutputPattern>,
}

/// Plans the video and contact sheet `args` ask for from the sequence's `outputs`: both need a
/// PNG output (its frames are what they show).
pub fn plan(args: &MovieArgs, outputs: &[Output]) -> Result<Movie, String> {
    let wanted = args.video.is_some() || args.contact_sheet.is_some();
    let png = outputs.iter().find(|o| {
        o.path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    });
    if let Some(sheet) = &args.contact_sheet {
        if !sheet
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
        {
            return Err(format!(
                "--contact-sheet {}: the sheet is a .png",
                sheet.display()
            ));
        }
    }
    let frames = match png {
        Some(o) => Some(OutputPattern::new(&o.path)?),
        None if wanted => {
            return Err(
                "--video and --contact-sheet are made from the PNG frames: add an output such \
                 as -o frames.####.png"
                    .to_string(),
            )
        }
        None => None,
    };
    Ok(Movie {
        video: args.video.clone(),
        sheet: args.contact_sheet.clone(),
        frames,
    })
}

impl Movie {
    /// Makes the video and the sheet from the PNG frames `frames` (all written by now), the
    /// video at `fps` frames per second. Each file is written under a temporary name and
    /// renamed when whole.
    pub fn make(&self, frames: &[i32], fps: f32, quiet: bool) -> Result<(), Failure> {
        let Some(pattern) = &self.frames else {
            return Ok(());
        };
        let paths: Vec<PathBuf> = frames.iter().map(|&f| pattern.path_for(f)).collect();
        if let Some(video) = &self.video {
            make_video(&paths, fps, video)?;
            if !quiet {
                println!(
                    "wrote {} ({} frames at {fps} fps)",
                    video.display(),
                    paths.len()
                );
            }
        }
        if let Some(sheet) = &self.sheet {
            make_sheet(&paths, frames, sheet)?;
            if !quiet {
                println!("wrote {}", sheet.display());
            }
        }
        Ok(())
    }
}

/// Runs ffmpeg on `frames` (linked into a temporary folder under consecutive numbers, so any
/// frame list and any output name work) to write `video`.
fn make_video(frames: &[PathBuf], fps: f32, video: &Path) -> Result<(), Failure> {
    let format = video_format(video).map_err(Failure::Usage)?;
    let work = tempfile::tempdir().map_err(|e| format!("a temporary folder: {e}"))?;
    for (i, frame) in frames.iter().enumerate() {
        let source = std::path::absolute(frame).map_err(|e| format!("{}: {e}", frame.display()))?;
        let link = work.path().join(format!("{i:06}.png"));
        std::os::unix::fs::symlink(&source, &link)
            .map_err(|e| format!("{}: {e}", link.display()))?;
    }
    let partial = partial_path(video);
    let mut command = Command::new("ffmpeg");
    command
        .args(["-hide_banner", "-loglevel", "error", "-y", "-framerate"])
        .arg(fps.to_string())
        .arg("-i")
        .arg(work.path().join("%06d.png"));
    match format {
        // Even sizes for yuv420p; the moov atom first so browsers start playing at once.
        VideoFormat::Mp4 => command.args([
            "-vf",
            "pad=ceil(iw/2)*2:ceil(ih/2)*2",
            "-c:v",
            "libx264",
            "-pix_fmt",
            "yuv420p",
            "-movflags",
            "+faststart",
        ]),
        // One palette made for the whole sequence; loop forever.
        VideoFormat::Gif => command.args([
            "-vf",
            "split[a][b];[a]palettegen[p];[b][p]paletteuse",
            "-loop",
            "0",
        ]),
    };
    command.arg(&partial);
    let out = command
        .output()
        .map_err(|e| format!("--video {}: cannot run ffmpeg: {e}", video.display()))?;
    if !out.status.success() {
        let _ = std::fs::remove_file(&partial);
        let stderr = String::from_utf8_lossy(&out.stderr);
        return Err(Failure::Failed(format!(
            "--video {}: ffmpeg failed ({}): {}",
            video.display(),
            out.status,
            stderr.trim().lines().last().unwrap_or("no message")
        )));
    }
    std::fs::rename(&partial, video).map_err(|e| {
        let _ = std::fs::remove_file(&partial);
        Failure::Failed(format!("{}: {e}", video.display()))
    })
}

/// Largest contact sheet side, in pixels: frames shrink to fit.
const MAX_SHEET_SIDE: u32 = 8192;

/// Largest width of one frame on the sheet, in pixels.
const MAX_TILE_WIDTH: u32 = 320;

/// Background of the sheet and of the frames' transparent parts.
const SHEET_BACKGROUND: Rgba<u8> = Rgba([32, 32, 32, 255]);

/// Tiles `paths` (frames `numbers`) into one PNG: columns about √n, each frame shrunk to at
/// most 320 pixels wide (less when the sheet would pass 8192 pixels), composited over dark
/// grey, its number in the top-left corner.
fn make_sheet(paths: &[PathBuf], numbers: &[i32], sheet: &Path) -> Result<(), Failure> {
    let n = paths.len().max(1) as u32;
    let columns = (n as f64).sqrt().ceil() as u32;
    let rows = n.div_ceil(columns);
    let first = read_png(&paths[0])?;
    let (w, h) = first.dimensions();
    let gap = 4;
    let room = |count: u32| (MAX_SHEET_SIDE - gap * (count + 1)) / count;
    let mut tile_w = w.min(MAX_TILE_WIDTH).min(room(columns)).max(1);
    let mut tile_h = ((u64::from(h) * u64::from(tile_w)) / u64::from(w.max(1))).max(1) as u32;
    if tile_h > room(rows) {
        tile_h = room(rows).max(1);
        tile_w = ((u64::from(w) * u64::from(tile_h)) / u64::from(h.max(1))).max(1) as u32;
    }
    let mut out = RgbaImage::from_pixel(
        gap + columns * (tile_w + gap),
        gap + rows * (tile_h + gap),
        SHEET_BACKGROUND,
    );
    for (i, (path, &number)) in paths.iter().zip(numbers).enumerate() {
        let frame = if i == 0 {
            first.clone()
        } else {
            read_png(path)?
        };
        let tile = imageops::resize(&frame, tile_w, tile_h, imageops::FilterType::Triangle);
        let (x, y) = (
            gap + (i as u32 % columns) * (tile_w + gap),
            gap + (i as u32 / columns) * (tile_h + gap),
        );
        let mut backed = RgbaImage::from_pixel(tile_w, tile_h, SHEET_BACKGROUND);
        imageops::overlay(&mut backed, &tile, 0, 0);
        label(&mut backed, &number.to_string());
        imageops::replace(&mut out, &backed, i64::from(x), i64::from(y));
    }
    let partial = partial_path(sheet);
    out.save(&partial).map_err(|e| {
        let _ = std::fs::remove_file(&partial);
        Failure::Failed(format!("--contact-sheet {}: {e}", sheet.display()))
    })?;
    std::fs::rename(&partial, sheet).map_err(|e| {
        let _ = std::fs::remove_file(&partial);
        Failure::Failed(format!("{}: {e}", sheet.display()))
    })
}

/// Reads a frame written by this run.
fn read_png(path: &Path) -> Result<RgbaImage, Failure> {
    image::open(path)
        .map(|i| i.to_rgba8())
        .map_err(|e| Failure::Failed(format!("{}: {e}", path.display())))
}

/// Glyphs 3 wide and 5 tall, a row per byte (bit 2 the left column): the digits and '-'.
const GLYPHS: [[u8; 5]; 11] = [
    [7, 5, 5, 5, 7], // 0
    [2, 6, 2, 2, 7], // 1
    [7, 1, 7, 4, 7], // 2
    [7, 1, 7, 1, 7], // 3
    [5, 5, 7, 1, 1], // 4
    [7, 4, 7, 1, 7], // 5
    [7, 4, 7, 5, 7], // 6
    [7, 1, 1, 1, 1], // 7
    [7, 5, 7, 5, 7], // 8
    [7, 5, 7, 1, 7], // 9
    [0, 0, 7, 0, 0], // -
];

/// Writes `text` (digits and '-') in white on a black box in the top-left corner of `tile`, at
/// 2 pixels per glyph cell.
fn label(tile: &mut RgbaImage, text: &str) {
    const SCALE: u32 = 2;
    let glyphs: Vec<&[u8; 5]> = text
        .chars()
        .filter_map(|c| match c {
            '0'..='9' => Some(&GLYPHS[c as usize - '0' as usize]),
            '-' => Some(&GLYPHS[10]),
            _ => None,
        })
        .collect();
    let (box_w, box_h) = ((glyphs.len() as u32 * 4 + 1) * SCALE, 7 * SCALE);
    let (w, h) = tile.dimensions();
    for y in 0..box_h.min(h) {
        for x in 0..box_w.min(w) {
            tile.put_pixel(x, y, Rgba([0, 0, 0, 255]));
        }
    }
    for (k, glyph) in glyphs.iter().enumerate() {
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..3u32 {
                if bits & (4 >> col) == 0 {
                    continue;
                }
                for dy in 0..SCALE {
                    for dx in 0..SCALE {
                        let x = (1 + k as u32 * 4 + col) * SCALE + dx;
                        let y = (1 + row as u32) * SCALE + dy;
                        if x < w && y < h {
                            tile.put_pixel(x, y, Rgba([255, 255, 255, 255]));
                        }
                    }
                }
            }
        }
    }
}
