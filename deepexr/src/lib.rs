//! Deep scanline OpenEXR files for reyes, through a thin C++ shim over OpenEXR's own library
//! (Debian's `libopenexr-dev`, OpenEXR 3): the `exr` crate writes no deep data.
//!
//! A deep pixel holds any number of [`DeepSample`]s, each premultiplied RGBA with the depth
//! range it covers (`Z` to `ZBack`), sorted front to back. [`DeepWriter`] writes a file a band
//! of whole rows at a time (so a caller can stream rows as they are finished), with float
//! channels `R`, `G`, `B`, `A`, `Z` and `ZBack` and ZIPS compression; [`read`] reads one back and
//! [`read_flattened`] composites each pixel with OpenEXR's `CompositeDeepScanLine`, the
//! flattening every deep tool agrees on. Every C++ exception becomes a [`DeepExrError`] naming
//! the file; nothing panics.

#![warn(missing_docs)]

mod ffi;

use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int};
use std::path::Path;
use std::ptr::NonNull;

/// One deep sample: what a surface (or a band of depth) adds to its pixel.
#[repr(C)]
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct DeepSample {
    /// Premultiplied colour and alpha (coverage × opacity of what is seen through the
    /// samples in front, as deep compositing defines it).
    pub rgba: [f32; 4],
    /// Nearest camera depth the sample covers.
    pub z: f32,
    /// Farthest camera depth the sample covers (`z` for a hard surface).
    pub z_back: f32,
}

/// Where an image's pixels lie: its data window inside the display window (the whole frame,
/// from 0, 0), as OpenEXR headers say it.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// The data window's first pixel in the frame (a crop window's corner).
    pub origin: [i32; 2],
    /// The data window's width and height.
    pub size: [usize; 2],
    /// The display window's width and height.
    pub display: [usize; 2],
}

impl Window {
    /// Pixels in the data window.
    pub fn pixels(&self) -> usize {
        self.size[0] * self.size[1]
    }
}

/// A deep image in memory: per pixel (row-major) a sample count, and the samples pixel after
/// pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct DeepImage {
    /// Where the pixels lie.
    pub window: Window,
    /// Samples of each pixel.
    pub counts: Vec<u32>,
    /// Every pixel's samples, front to back within a pixel.
    pub samples: Vec<DeepSample>,
}

impl DeepImage {
    /// Where each pixel's samples start in `samples`, and one past the last.
    pub fn offsets(&self) -> Vec<usize> {
        let mut at = 0;
        let mut out = Vec::with_capacity(self.counts.len() + 1);
        out.push(0);
        for &c in &self.counts {
            at += c as usize;
            out.push(at);
        }
        out
    }
}

/// A deep file could not be written or read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct DeepExrError {
    /// The file.
    pub path: String,
    /// What went wrong (OpenEXR's own message where it raised one).
    pub message: String,
}

/// Bytes of the buffer the shim writes its error messages into.
const ERR_LEN: usize = 1024;

/// The shim's error buffer as a message.
fn message(buf: &[c_char; ERR_LEN]) -> String {
    // SAFETY: the buffer is zeroed and the shim writes a NUL-terminated string of at most
    // ERR_LEN bytes (snprintf).
    let text = unsafe { CStr::from_ptr(buf.as_ptr()) }.to_string_lossy();
    if text.is_empty() {
        "OpenEXR failed without a message".into()
    } else {
        text.into_owned()
    }
}

/// `path` as a C string, or an error naming it.
fn c_path(path: &Path) -> Result<CString, DeepExrError> {
    CString::new(path.as_os_str().as_encoded_bytes()).map_err(|_| DeepExrError {
        path: path.display().to_string(),
        message: "the path holds a NUL byte".into(),
    })
}

/// A deep scanline file being written, row band after row band from the top.
pub struct DeepWriter {
    raw: Option<NonNull<ffi::DeepExrWriter>>,
    window: Window,
    rows_written: usize,
    path: String,
}

impl std::fmt::Debug for DeepWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DeepWriter")
            .field("path", &self.path)
            .field("window", &self.window)
            .field("rows_written", &self.rows_written)
            .finish()
    }
}

impl DeepWriter {
    /// Creates `path` (replacing any file there) for a deep image over `window`.
    pub fn create(path: &Path, window: Window) -> Result<DeepWriter, DeepExrError> {
        let shown = path.display().to_string();
        let error = |message: String| DeepExrError {
            path: shown.clone(),
            message,
        };
        let fits = |n: usize| c_int::try_from(n).is_ok();
        if window.pixels() == 0 || !window.size.into_iter().chain(window.display).all(fits) {
            return Err(error(format!(
                "cannot hold a {}x{} data window in a {}x{} frame",
                window.size[0], window.size[1], window.display[0], window.display[1]
            )));
        }
        let c = c_path(path)?;
        let w = ffi::DeepExrWindow {
            origin_x: window.origin[0],
            origin_y: window.origin[1],
            width: window.size[0] as c_int,
            height: window.size[1] as c_int,
            display_width: window.display[0] as c_int,
            display_height: window.display[1] as c_int,
        };
        let mut err = [0 as c_char; ERR_LEN];
        // SAFETY: the path and window outlive the call; err is ERR_LEN bytes.
        let raw =
            unsafe { ffi::deep_exr_create(c.as_ptr(), &w, err.as_mut_ptr(), ERR_LEN as c_int) };
        let raw = NonNull::new(raw).ok_or_else(|| error(message(&err)))?;
        Ok(DeepWriter {
            raw: Some(raw),
            window,
            rows_written: 0,
            path: shown,
        })
    }

    /// Writes the next whole rows: `counts` holds a sample count per pixel of those rows and
    /// `samples` their samples, pixel after pixel (each pixel's front to back).
    pub fn write_rows(
        &mut self,
        counts: &[u32],
        samples: &[DeepSample],
    ) -> Result<(), DeepExrError> {
        let width = self.window.size[0];
        let rows = counts.len() / width;
        let total: u64 = counts.iter().map(|&c| u64::from(c)).sum();
        let problem = if counts.len() % width != 0 || rows == 0 {
            Some(format!(
                "{} sample counts are not whole rows of {width}",
                counts.len()
            ))
        } else if self.rows_written + rows > self.window.size[1] {
            Some(format!(
                "{rows} more rows after {} of {}",
                self.rows_written, self.window.size[1]
            ))
        } else if total != samples.len() as u64 {
            Some(format!(
                "counts add up to {total} samples, {} given",
                samples.len()
            ))
        } else {
            None
        };
        if let Some(message) = problem {
            return Err(self.error(message));
        }
        let raw = self
            .raw
            .ok_or_else(|| self.error("already closed".into()))?;
        let mut err = [0 as c_char; ERR_LEN];
        // SAFETY: counts holds rows × width entries and samples their sum of DeepSamples, six
        // floats each (repr(C)); both outlive the call, which copies what it needs.
        let status = unsafe {
            ffi::deep_exr_write_rows(
                raw.as_ptr(),
                rows as c_int,
                counts.as_ptr(),
                samples.as_ptr().cast(),
                err.as_mut_ptr(),
                ERR_LEN as c_int,
            )
        };
        if status != 0 {
            return Err(self.error(message(&err)));
        }
        self.rows_written += rows;
        Ok(())
    }

    /// Closes the file once every row is written; an error if rows are missing or OpenEXR
    /// cannot finish it.
    pub fn finish(mut self) -> Result<(), DeepExrError> {
        self.close()
    }

    fn close(&mut self) -> Result<(), DeepExrError> {
        let Some(raw) = self.raw.take() else {
            return Ok(());
        };
        let mut err = [0 as c_char; ERR_LEN];
        // SAFETY: raw came from deep_exr_create and is closed (and freed) once, here.
        let status =
            unsafe { ffi::deep_exr_close(raw.as_ptr(), err.as_mut_ptr(), ERR_LEN as c_int) };
        if status != 0 {
            return Err(self.error(message(&err)));
        }
        Ok(())
    }

    fn error(&self, message: String) -> DeepExrError {
        DeepExrError {
            path: self.path.clone(),
            message,
        }
    }
}

impl Drop for DeepWriter {
    /// A writer dropped unfinished still frees OpenEXR's file (its error, rows missing, is the
    /// caller's to have asked for with [`DeepWriter::finish`]).
    fn drop(&mut self) {
        let _ = self.close();
    }
}

/// Reads a deep scanline file's samples, refusing one with more than `max_samples` samples
/// (or pixels).
pub fn read(path: &Path, max_samples: u64) -> Result<DeepImage, DeepExrError> {
    read_image(path, false, max_samples)
}

/// Reads a deep scanline file flattened: each pixel composited front to back by OpenEXR's
/// `CompositeDeepScanLine` into one sample (premultiplied RGBA, the composite's `Z`,
/// `z_back` 0). Refuses files of more than `max_pixels` pixels.
pub fn read_flattened(path: &Path, max_pixels: u64) -> Result<DeepImage, DeepExrError> {
    read_image(path, true, max_pixels)
}

fn read_image(path: &Path, flatten: bool, max: u64) -> Result<DeepImage, DeepExrError> {
    let c = c_path(path)?;
    let mut err = [0 as c_char; ERR_LEN];
    // SAFETY: the path outlives the call; err is ERR_LEN bytes.
    let raw = unsafe {
        ffi::deep_exr_read(
            c.as_ptr(),
            c_int::from(flatten),
            max,
            err.as_mut_ptr(),
            ERR_LEN as c_int,
        )
    };
    let raw = NonNull::new(raw).ok_or_else(|| DeepExrError {
        path: path.display().to_string(),
        message: message(&err),
    })?;
    let mut w = ffi::DeepExrWindow::default();
    // SAFETY: raw is a live image; the buffers are sized from its own window and sample count
    // before the copy, and raw is freed once, after it.
    let image = unsafe {
        ffi::deep_exr_image_window(raw.as_ptr(), &mut w);
        let window = Window {
            origin: [w.origin_x, w.origin_y],
            size: [w.width as usize, w.height as usize],
            display: [
                w.display_width.max(0) as usize,
                w.display_height.max(0) as usize,
            ],
        };
        let mut counts = vec![0u32; window.pixels()];
        let mut samples =
            vec![DeepSample::default(); ffi::deep_exr_image_samples(raw.as_ptr()) as usize];
        ffi::deep_exr_image_copy(
            raw.as_ptr(),
            counts.as_mut_ptr(),
            samples.as_mut_ptr().cast(),
        );
        ffi::deep_exr_image_free(raw.as_ptr());
        DeepImage {
            window,
            counts,
            samples,
        }
    };
    Ok(image)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(rgba: [f32; 4], z: f32) -> DeepSample {
        DeepSample {
            rgba,
            z,
            z_back: z + 0.5,
        }
    }

    #[test]
    fn written_samples_read_back_and_flatten_front_to_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.deep.exr");
        let window = Window {
            origin: [2, 1],
            size: [3, 2],
            display: [8, 4],
        };
        // Pixel 1 of row 0: half-covering red in front of opaque blue; pixel 2 of row 1 one
        // green sample; the others empty.
        let counts = [0, 2, 0, 0, 0, 1];
        let samples = [
            sample([0.5, 0.0, 0.0, 0.5], 1.0),
            sample([0.0, 0.0, 1.0, 1.0], 3.0),
            sample([0.0, 0.25, 0.0, 0.25], 2.0),
        ];
        let mut w = DeepWriter::create(&path, window).unwrap();
        w.write_rows(&counts[..3], &samples[..2]).unwrap();
        w.write_rows(&counts[3..], &samples[2..]).unwrap();
        w.finish().unwrap();

        let back = read(&path, 1000).unwrap();
        assert_eq!(back.window, window);
        assert_eq!(back.counts, counts);
        assert_eq!(back.samples, samples);
        assert_eq!(back.offsets(), [0, 0, 2, 2, 2, 2, 3]);

        let flat = read_flattened(&path, 1000).unwrap();
        assert_eq!(flat.counts, [1; 6]);
        let rgba: Vec<[f32; 4]> = flat.samples.iter().map(|s| s.rgba).collect();
        // Red over blue: blue shows through the uncovered half.
        assert_eq!(rgba[1], [0.5, 0.0, 0.5, 1.0]);
        assert_eq!(rgba[5], [0.0, 0.25, 0.0, 0.25]);
        assert_eq!(rgba[0], [0.0; 4]);
    }

    #[test]
    fn bad_calls_and_files_are_errors_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.deep.exr");
        let window = Window {
            origin: [0, 0],
            size: [2, 2],
            display: [2, 2],
        };
        let mut w = DeepWriter::create(&path, window).unwrap();
        let e = w
            .write_rows(&[1, 0, 0], &[DeepSample::default()])
            .unwrap_err();
        assert!(e.message.contains("not whole rows"), "{e}");
        let e = w.write_rows(&[1, 0], &[]).unwrap_err();
        assert!(e.message.contains("add up to 1"), "{e}");
        w.write_rows(&[0, 0], &[]).unwrap();
        let e = w.finish().unwrap_err();
        assert!(e.message.contains("every row"), "{e}");
        assert!(e.to_string().starts_with(&path.display().to_string()));

        let e = DeepWriter::create(&path, Window::default()).unwrap_err();
        assert!(e.message.contains("0x0"), "{e}");

        // A file that is not an EXR, and one whose samples pass the limit.
        let junk = dir.path().join("junk.exr");
        std::fs::write(&junk, b"not an image").unwrap();
        let e = read(&junk, 100).unwrap_err();
        assert_eq!(e.path, junk.display().to_string());
        let mut w = DeepWriter::create(&path, window).unwrap();
        w.write_rows(&[3, 2, 0, 0], &[DeepSample::default(); 5])
            .unwrap();
        w.finish().unwrap();
        assert!(read(&path, 5).is_ok());
        let e = read(&path, 4).unwrap_err();
        assert!(e.message.contains("more than the 4 allowed"), "{e}");
        let e = read(&path, 3).unwrap_err();
        assert!(e.message.contains("too large"), "{e}");
        let e = read(&dir.path().join("missing.exr"), 10).unwrap_err();
        assert!(!e.message.is_empty());
    }
}
