//! Every bundled scene (`scenes/*.json`, found when the test runs) renders at 160×120 without
//! error, covers some of the image, and has only finite pixel values.

mod common;

#[test]
fn every_bundled_scene_renders() {
    let mut paths: Vec<_> = std::fs::read_dir(common::root().join("scenes"))
        .expect("scenes/")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    assert!(
        paths.len() >= 4,
        "expected the bundled scenes, found {paths:?}"
    );
    let mut failures = Vec::new();
    for path in &paths {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        // A scene that includes a shared asset (duck-on-teapot.json) is skipped, with a note,
        // on a clone without ../shared; the others still render.
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let assets = common::shared_dir().is_some_and(|d| d.join("assets").is_dir());
        if text.contains("/shared/assets/") && !assets {
            eprintln!(
                "skipped: {name}: ../shared/assets not found (a clone without the shared assets)"
            );
            continue;
        }
        let mut desc = match reyes_importers::load_scene(path) {
            Ok(d) => d,
            Err(e) => {
                failures.push(format!("{name}: does not load: {e}"));
                continue;
            }
        };
        desc.options.resolution = [160, 120];
        let (frame, stats) = match reyes::render::render(
            &desc,
            reyes::hiding::Aovs { normal: true },
            Some(2),
            &|_, _| {},
        ) {
            Ok(r) => r,
            Err(e) => {
                failures.push(format!("{name}: render failed: {e}"));
                continue;
            }
        };
        let pixels = frame.width * frame.height;
        let coverage = common::alpha_sum(&frame) / pixels as f64;
        let non_finite = frame
            .rgba
            .iter()
            .filter(|p| p.iter().any(|v| !v.is_finite()))
            .count();
        let non_finite_aov = frame.aov.iter().filter(|v| !v.is_finite()).count();
        let lit = frame
            .rgba
            .iter()
            .filter(|p| p[0] > 0.0 || p[1] > 0.0 || p[2] > 0.0)
            .count();
        println!(
            "{name}: coverage {:.1}%, {lit} lit pixels, {} micropolygons, {non_finite} \
             non-finite pixels",
            coverage * 100.0,
            stats.micropolygons
        );
        if coverage <= 0.01 {
            failures.push(format!(
                "{name}: alpha covers only {:.2}% of the image",
                coverage * 100.0
            ));
        }
        if non_finite > 0 || non_finite_aov > 0 {
            failures.push(format!(
                "{name}: {non_finite} pixels with NaN or infinite RGBA, {non_finite_aov} \
                 non-finite normal values"
            ));
        }
        if lit == 0 {
            failures.push(format!("{name}: every pixel is black"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The example scene in README.md is valid and renders something.
#[test]
fn the_readme_example_renders() {
    let readme = std::fs::read_to_string(common::root().join("README.md")).expect("README.md");
    let section = readme
        .split("## Scene format")
        .nth(1)
        .expect("README.md has a `## Scene format` section");
    let example = section
        .split("```json")
        .nth(1)
        .and_then(|s| s.split("```").next())
        .expect("a ```json block in the scene format section");
    let desc = reyes_importers::load_scene_str(example, &common::root().join("README.md"))
        .unwrap_or_else(|e| panic!("the README example does not load: {e}"));
    let (frame, _) = common::render(&desc, 2);
    let coverage = common::alpha_sum(&frame) / (frame.width * frame.height) as f64;
    assert!(coverage > 0.01, "the README example covers {coverage}");
    assert!(
        frame.rgba.iter().any(|p| p[0] > 0.0),
        "the README example is black"
    );
}
