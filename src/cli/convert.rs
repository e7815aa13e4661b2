//! `reyes convert`: a USD stage written out as a native scene, so it can be inspected and edited
//! without USD.

use std::path::Path;

use reyes_importers::usd;

/// `reyes convert`: a USD stage to a native scene file, then read back to check it loads.
pub fn run_convert(
    file: &Path,
    output: &Path,
    frame: Option<f64>,
    camera: Option<String>,
    shutter: Option<Vec<f64>>,
) -> Result<(), String> {
    if !usd::is_usd(file) {
        return Err(format!(
            "{}: convert reads USD files (.usd, .usda, .usdc, .usdz)",
            file.display()
        ));
    }
    if let Some(f) = frame.filter(|f| !f.is_finite()) {
        return Err(format!("--frame {f}: must be a number"));
    }
    let options = usd::UsdOptions {
        frame,
        camera,
        shutter: shutter.map(|s| [s[0], s[1]]),
        max_objects: None,
    };
    let report = usd::convert(file, output, &options).map_err(|e| e.to_string())?;
    for w in &report.warnings {
        eprintln!("warning: {}: {w}", file.display());
    }
    for line in usd::describe(&report) {
        println!("{line}");
    }
    println!("wrote {} ({} objects)", output.display(), report.objects);
    if let Err(e) = reyes_importers::native::read(output) {
        eprintln!("warning: the converted scene does not load in this build: {e}");
    }
    Ok(())
}
