//! A custom surface shader: stripes along the surface's s texture coordinate, lit by a
//! Lambertian term, installed on every object of the teapot scene.
//!
//! ```sh
//! cargo run --release --example custom_shader -- stripes.png
//! ```
//!
//! A shader implements [`SurfaceShader`]: it gets the whole grid (structure of arrays: P, N,
//! Ng, dPdu, dPdv, u, v, s, t, du, dv, ...) and the lights, and writes a colour and an opacity
//! per vertex. The stripes are antialiased the Reyes way: each vertex knows how far s moves to
//! its neighbour (the grid's own derivative), and the stripe function is box-filtered over that
//! width, so stripes finer than a micropolygon fade to their average instead of aliasing.

use std::f32::consts::PI;
use std::path::PathBuf;
use std::sync::Arc;

use glam::Vec3;
use reyes::grid::Grid;
use reyes::hiding::Aovs;
use reyes::render::{render_scene, write_outputs};
use reyes::scene::Scene;
use reyes::shading::{ShadingContext, SurfaceOutput, SurfaceShader};
use reyes_scene::Output;

/// Two colours alternating along s, `frequency` stripe pairs per unit of s.
#[derive(Debug)]
struct Stripes {
    a: Vec3,
    b: Vec3,
    frequency: f32,
}

/// The integral of a square wave of period 1 (0 on [0, ½), 1 on [½, 1)) from 0 to x.
fn square_wave_integral(x: f32) -> f32 {
    let whole = x.floor();
    whole * 0.5 + (x - whole - 0.5).max(0.0)
}

impl SurfaceShader for Stripes {
    fn shade(&self, grid: &Grid, ctx: &ShadingContext, out: &mut SurfaceOutput) {
        let w = grid.nu + 1;
        out.color = (0..grid.len())
            .map(|k| {
                // The stripe pattern box-filtered over the s step to the next vertex along u.
                let (i, j) = (k % w, k / w);
                let next = j * w + (i + 1).min(grid.nu);
                let prev = j * w + i.saturating_sub(1);
                let width = ((grid.s[next] - grid.s[prev]).abs() * 0.5 * self.frequency).max(1e-4);
                let x = grid.s[k] * self.frequency;
                let mix = (square_wave_integral(x + width / 2.0)
                    - square_wave_integral(x - width / 2.0))
                    / width;
                let albedo = self.a.lerp(self.b, mix);
                // Lambert under every light, the normal turned towards the eye.
                let view = ctx.to_eye(grid.p[k]);
                let n = if grid.n[k].dot(view) < 0.0 {
                    -grid.n[k]
                } else {
                    grid.n[k]
                };
                ctx.lights
                    .iter()
                    .flat_map(|l| l.illuminate(grid.p[k], n))
                    .map(|(l, e)| albedo * e * (n.dot(l).max(0.0) / PI))
                    .sum()
            })
            .collect();
        out.opacity = vec![Vec3::ONE; grid.len()];
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let output = PathBuf::from(std::env::args().nth(1).unwrap_or("stripes.png".into()));
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/teapot.json");
    let mut desc = reyes_importers::load_scene(&path)?;
    desc.options.resolution = [480, 360];
    let mut scene = Scene::build(&desc)?;
    let stripes = Arc::new(Stripes {
        a: Vec3::new(0.8, 0.1, 0.1),
        b: Vec3::new(0.9, 0.85, 0.7),
        frequency: 12.0,
    });
    for object in 0..scene.objects.len() {
        scene.set_surface(object as u32, stripes.clone());
    }
    let pool = rayon::ThreadPoolBuilder::new().build()?;
    let (frame, stats) = render_scene(&scene, Aovs { normal: false }, &pool, &|_, _| {})?;
    let outputs = [Output {
        path: output.clone(),
        aovs: Vec::new(),
        half_float: false,
        compression: Default::default(),
    }];
    write_outputs(&frame, &outputs, desc.options.background)?;
    println!("{stats}\nwrote {}", output.display());
    Ok(())
}
