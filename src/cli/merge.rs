//! `reyes merge TILE... -o FRAME.exr`: tiles of one frame (EXRs rendered with `--crop`, each a
//! data window inside the frame's display window) assembled into the frame, checked to cover
//! every pixel exactly once with matching headers, and written as EXR and PNG (the EXR
//! compressed as the first tile was, unless asked otherwise).

use std::path::{Path, PathBuf};

use exr::prelude::{read_all_flat_layers_from_file, Compression, FlatSamples};
use reyes::film::Image;
use reyes::render::write_outputs;
use reyes_scene::limits::MAX_PIXELS;
use reyes_scene::ExrCompression;
use reyes_scene::Output;

use super::Failure;

/// One tile as read: its place in the frame, the frame's size, and its channels by name.
struct Tile {
    path: PathBuf,
    origin: [usize; 2],
    size: [usize; 2],
    frame: [usize; 2],
    half: bool,
    /// How its blocks were compressed, as the frame is written by default.
    compression: ExrCompression,
    channels: Vec<(String, Vec<f32>)>,
}

/// The compression we write nearest to a tile's: its own where we write it, else ZIP.
fn ours(compression: Compression) -> ExrCompression {
    match compression {
        Compression::Uncompressed => ExrCompression::None,
        Compression::ZIP1 => ExrCompression::Zips,
        _ => ExrCompression::Zip,
    }
}

/// Reads a tile: one flat layer inside a display window that starts at 0, 0.
fn read_tile(path: &Path) -> Result<Tile, Failure> {
    let fail = |m: String| Failure::Failed(format!("{}: {m}", path.display()));
    // A regular file whose header asks for a frame and data windows of a size this renderer
    // could have written, checked before any pixel is read or allocated.
    let meta = std::fs::metadata(path).map_err(|e| fail(e.to_string()))?;
    if !meta.is_file() {
        return Err(fail("not a regular file".into()));
    }
    let header =
        exr::meta::MetaData::read_from_file(path, false).map_err(|e| fail(e.to_string()))?;
    for h in header.headers.iter() {
        let display = h.shared_attributes.display_window.size;
        for (what, size) in [("display", display), ("data", h.layer_size)] {
            if size.0 as u64 * size.1 as u64 > MAX_PIXELS {
                return Err(fail(format!(
                    "its {what} window of {}×{} is more than {MAX_PIXELS} pixels",
                    size.0, size.1
                )));
            }
        }
    }
    let image = read_all_flat_layers_from_file(path).map_err(|e| fail(e.to_string()))?;
    let display = image.attributes.display_window;
    if display.position.0 != 0 || display.position.1 != 0 {
        return Err(fail("the display window does not start at 0, 0".into()));
    }
    let [layer] = image.layer_data.as_slice() else {
        return Err(fail(format!(
            "{} layers: a tile has one",
            image.layer_data.len()
        )));
    };
    let position = layer.attributes.layer_position;
    if position.0 < 0 || position.1 < 0 {
        return Err(fail("the data window starts outside the frame".into()));
    }
    let origin = [position.0 as usize, position.1 as usize];
    let size = [layer.size.0, layer.size.1];
    let frame = [display.size.0, display.size.1];
    if origin[0] + size[0] > frame[0] || origin[1] + size[1] > frame[1] {
        return Err(fail(
            "the data window reaches past the display window".into(),
        ));
    }
    let mut half = false;
    let channels = layer
        .channel_data
        .list
        .iter()
        .map(|c| {
            let values = match &c.sample_data {
                FlatSamples::F32(v) => v.clone(),
                FlatSamples::F16(v) => {
                    half = true;
                    v.iter().map(|x| x.to_f32()).collect()
                }
                FlatSamples::U32(v) => v.iter().map(|&x| x as f32).collect(),
            };
            (c.name.to_string(), values)
        })
        .collect();
    Ok(Tile {
        path: path.to_path_buf(),
        origin,
        size,
        frame,
        half,
        compression: ours(layer.encoding.compression),
        channels,
    })
}

/// `reyes merge`: the frame the tiles make, written to every output (.exr, .png); its EXR
/// compressed as `compression` says, else as the first tile was.
pub fn run_merge(
    tiles: &[PathBuf],
    outputs: &[PathBuf],
    compression: Option<ExrCompression>,
) -> Result<(), Failure> {
    if let Some(bad) = outputs.iter().find(|o| {
        !o.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("exr") || e.eq_ignore_ascii_case("png"))
    }) {
        return Err(Failure::Usage(format!(
            "{}: unknown image format (use .exr or .png)",
            bad.display()
        )));
    }
    let tiles = tiles
        .iter()
        .map(|p| read_tile(p))
        .collect::<Result<Vec<_>, _>>()?;
    let first = tiles
        .first()
        .ok_or_else(|| Failure::Usage("no tiles".into()))?;
    let names: Vec<&String> = first.channels.iter().map(|(n, _)| n).collect();
    for t in &tiles[1..] {
        let theirs: Vec<&String> = t.channels.iter().map(|(n, _)| n).collect();
        if t.frame != first.frame || theirs != names {
            return Err(Failure::Failed(format!(
                "{}: its frame ({}×{}, channels {theirs:?}) is not {}'s ({}×{}, {names:?})",
                t.path.display(),
                t.frame[0],
                t.frame[1],
                first.path.display(),
                first.frame[0],
                first.frame[1]
            )));
        }
    }
    let [w, h] = first.frame;
    let mut covered = vec![0u32; w * h];
    let mut planes: Vec<Vec<f32>> = names.iter().map(|_| vec![0.0; w * h]).collect();
    for t in &tiles {
        for y in 0..t.size[1] {
            for x in 0..t.size[0] {
                let at = (t.origin[1] + y) * w + t.origin[0] + x;
                covered[at] += 1;
                for (plane, (_, values)) in planes.iter_mut().zip(&t.channels) {
                    plane[at] = values[y * t.size[0] + x];
                }
            }
        }
    }
    if let Some(at) = covered.iter().position(|&c| c != 1) {
        let times = covered[at];
        return Err(Failure::Failed(format!(
            "the tiles cover pixel ({}, {}) {times} times: each pixel of the {w}×{h} frame \
             needs exactly one tile",
            at % w,
            at / w
        )));
    }
    let plane = |name: &str| names.iter().position(|n| *n == name).map(|i| &planes[i]);
    let (Some(r), Some(g), Some(b), Some(a)) = (plane("R"), plane("G"), plane("B"), plane("A"))
    else {
        return Err(Failure::Failed(format!(
            "{}: a tile needs R, G, B and A channels",
            first.path.display()
        )));
    };
    let normals = [plane("N.X"), plane("N.Y"), plane("N.Z")];
    let has_normals = normals.iter().all(Option::is_some);
    let mut frame = Image::new(w, h, if has_normals { 3 } else { 0 });
    for k in 0..w * h {
        frame.rgba[k] = [r[k], g[k], b[k], a[k]];
    }
    if let Some(z) = plane("Z") {
        frame.depth.clone_from(z);
    }
    if has_normals {
        for (c, n) in normals.iter().flatten().enumerate() {
            for k in 0..w * h {
                frame.aov[k * 3 + c] = n[k];
            }
        }
    }
    let mut aovs = Vec::new();
    if plane("Z").is_some() {
        aovs.push("Z".to_string());
    }
    if has_normals {
        aovs.push("N".to_string());
    }
    let outputs: Vec<Output> = outputs
        .iter()
        .map(|path| Output {
            path: path.clone(),
            aovs: aovs.clone(),
            half_float: first.half,
            compression: compression.unwrap_or(first.compression),
        })
        .collect();
    write_outputs(&frame, &outputs, [0.0; 3]).map_err(|e| Failure::Failed(e.to_string()))?;
    for out in &outputs {
        println!("wrote {}", out.path.display());
    }
    Ok(())
}
