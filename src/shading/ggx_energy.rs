//! Energy the single-scattering GGX lobe loses, given back as Cycles does.
//!
//! A microfacet lobe that counts only one bounce off the microsurface loses the light that
//! bounces more than once: a rough metal (roughness 1) reflects about a third of what it
//! receives. Cycles' Principled BSDF (multiscatter GGX, its default) keeps that energy by
//! scaling the single-scattering lobe by `1 + F_ms · (1 − E(μo)) / E(μo)` (Cycles'
//! `microfacet_ggx_preserve_energy`), with `F_ms = F_avg · E_avg / (1 − F_avg (1 − E_avg))`
//! after Kulla and Conty 2017 ("Revisiting physically based shading at Imageworks"), where
//! E(μ) is the lobe's directional albedo with Fresnel 1, tabulated here once by importance
//! sampling, E_avg its cosine-weighted mean and F_avg the Fresnel term's.

use std::f32::consts::PI;
use std::sync::LazyLock;

use glam::Vec3;

/// Table entries along roughness (alpha) and along cos θ.
const N: usize = 32;
/// Stratified samples per axis for each table entry.
const STRATA: usize = 32;

/// E(μ) per alpha row, and E_avg per alpha.
struct Table {
    albedo: [[f32; N]; N],
    average: [f32; N],
}

static TABLE: LazyLock<Table> = LazyLock::new(build);

/// The directional albedo of the GGX lobe (alpha `alpha`, separable Smith visibility, Fresnel
/// 1) seen at cos θ `mu`, by importance sampling the distribution of normals.
fn albedo(alpha: f32, mu: f32) -> f32 {
    let a2 = alpha * alpha;
    let mu = mu.max(1e-3);
    let v = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let g1 = |c: f32| 1.0 / (c + (a2 + (1.0 - a2) * c * c).sqrt());
    let mut sum = 0.0;
    for i in 0..STRATA {
        for j in 0..STRATA {
            let xi = (i as f32 + 0.5) / STRATA as f32;
            let phi = 2.0 * PI * (j as f32 + 0.5) / STRATA as f32;
            let cos2 = (1.0 - xi) / (1.0 + (a2 - 1.0) * xi);
            let (c, s) = (cos2.sqrt(), (1.0 - cos2).max(0.0).sqrt());
            let h = Vec3::new(s * phi.cos(), s * phi.sin(), c);
            let vh = v.dot(h);
            let l = 2.0 * vh * h - v;
            if l.z <= 0.0 || vh <= 0.0 {
                continue;
            }
            // D · V · cos θl over the pdf D · cos θh / (4 v·h).
            sum += g1(l.z) * g1(mu) * l.z * 4.0 * vh / c;
        }
    }
    (sum / (STRATA * STRATA) as f32).clamp(0.0, 1.0)
}

fn build() -> Table {
    let mut albedo_rows = [[0.0; N]; N];
    let mut average = [0.0; N];
    for (r, row) in albedo_rows.iter_mut().enumerate() {
        let alpha = (r as f32 / (N - 1) as f32).max(1e-3);
        for (k, e) in row.iter_mut().enumerate() {
            *e = albedo(alpha, k as f32 / (N - 1) as f32);
        }
        // E_avg = 2 ∫ E(μ) μ dμ, by the trapezoid rule over the table.
        let step = 1.0 / (N - 1) as f32;
        average[r] = (0..N - 1)
            .map(|k| {
                let (m0, m1) = (k as f32 * step, (k + 1) as f32 * step);
                (row[k] * m0 + row[k + 1] * m1) * step
            })
            .sum::<f32>()
            .min(1.0);
    }
    Table {
        albedo: albedo_rows,
        average,
    }
}

/// The energy compensation of a GGX surface of one roughness and Fresnel.
#[derive(Debug, Clone, Copy)]
pub struct MultipleScattering {
    /// Fractional row of the table.
    row: f32,
    /// `F_ms` per channel.
    fms: Vec3,
}

impl MultipleScattering {
    /// The compensation for GGX alpha `alpha` and normal-incidence reflectance `f0` (its
    /// Schlick mean is `f0 + (1 − f0) / 21`).
    pub fn new(alpha: f32, f0: Vec3) -> MultipleScattering {
        let t = &*TABLE;
        let row = alpha.clamp(0.0, 1.0) * (N - 1) as f32;
        let e_avg = lerp_row(&t.average, row);
        let f_avg = f0 + (Vec3::ONE - f0) / 21.0;
        MultipleScattering {
            row,
            fms: f_avg * e_avg / (Vec3::ONE - f_avg * (1.0 - e_avg)),
        }
    }

    /// What the single-scattering lobe is multiplied by, seen at cos θ `nv`.
    #[inline]
    pub fn energy_scale(&self, nv: f32) -> Vec3 {
        let e = self.albedo(nv).max(1e-3);
        Vec3::ONE + self.fms * ((1.0 - e) / e)
    }

    /// E(μ) at this roughness, bilinear in the table.
    #[inline]
    fn albedo(&self, mu: f32) -> f32 {
        let t = &*TABLE;
        let r0 = (self.row as usize).min(N - 2);
        let fr = self.row - r0 as f32;
        let col = mu.clamp(0.0, 1.0) * (N - 1) as f32;
        let a = lerp_row(&t.albedo[r0], col);
        let b = lerp_row(&t.albedo[r0 + 1], col);
        a + (b - a) * fr
    }
}

/// `row` read at fractional index `x` (in `0..=N-1`), linearly.
#[inline]
fn lerp_row(row: &[f32; N], x: f32) -> f32 {
    let i = (x as usize).min(N - 2);
    let f = x - i as f32;
    row[i] + (row[i + 1] - row[i]) * f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_lobes_lose_nothing_and_rough_ones_lose_most() {
        // A mirror-like lobe keeps (nearly) all its energy; a roughness-1 lobe keeps about a third
        // (separable Smith visibility).
        assert!(albedo(0.05, 0.8) > 0.97, "{}", albedo(0.05, 0.8));
        let rough = albedo(1.0, 0.8);
        assert!((0.25..0.6).contains(&rough), "{rough}");
    }

    #[test]
    fn a_white_metal_scaled_reflects_what_it_receives_and_a_dark_one_less() {
        // F = 1: the scaled lobe's albedo is 1 at every roughness and view angle between the
        // table's entries; a darker Fresnel gets less back than the light lost.
        for alpha in [0.3f32, 0.55, 1.0] {
            let white = MultipleScattering::new(alpha, Vec3::ONE);
            let grey = MultipleScattering::new(alpha, Vec3::splat(0.5));
            for mu in [0.3f32, 0.71, 1.0] {
                let total = albedo(alpha, mu) * white.energy_scale(mu).x;
                assert!(
                    (total - 1.0).abs() < 0.02,
                    "alpha {alpha}, mu {mu}: {total}"
                );
                let (w, g) = (white.energy_scale(mu).x, grey.energy_scale(mu).x);
                assert!(g > 1.0 && g < w, "{g} vs {w}");
            }
        }
    }
}
