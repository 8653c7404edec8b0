//! A record's statistics as a wind atlas gives them, and the parametric
//! climate they describe (`skysail wind fit`).
//!
//! Wind-atlas practice (MODEL.md section 11): the calm fraction apart (speed
//! below `calm_below_mps`), a Weibull fitted by maximum likelihood to the
//! non-calm samples, overall and in each of twelve 30 deg sectors (sector i
//! centred on 30 i deg from north), with the sectors' frequencies. The
//! equivalent parametric climate keeps the all-sector Weibull, the calm
//! fraction and the sector frequencies, carried to the flight altitude by
//! the wind profile; speed and direction are independent in it, which the
//! per-sector Weibulls show to be an approximation when they differ.

use super::measured::{Shear, Window};
use super::record::Record;
use crate::stats::weibull::{self, WeibullFit};

/// Sectors of a wind rose.
pub const SECTORS: usize = 12;

/// Fewest samples a sector needs for its own Weibull.
pub const MIN_SECTOR_SAMPLES: usize = 10;

/// One sector of the fit.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SectorFit {
    /// Centre of the sector, deg from north (the wind blows from there).
    pub from_deg: f64,
    /// Fraction of the non-calm samples in the sector.
    pub freq: f64,
    pub n: usize,
    pub mean_mps: f64,
    /// Weibull of the sector's speeds (absent with fewer than
    /// `MIN_SECTOR_SAMPLES` values).
    pub k: Option<f64>,
    pub c: Option<f64>,
}

/// What `skysail wind fit` reports.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ClimateFit {
    pub file: String,
    pub sha256: String,
    /// The start windows the samples were taken from.
    pub window: String,
    /// Samples used, and the time they cover (samples times the record
    /// step), h.
    pub samples: usize,
    pub hours: f64,
    pub calm_below_mps: f64,
    pub calm_frac: f64,
    /// Mean speed of every sample used, calms included, m/s.
    pub mean_mps: f64,
    /// All-sector Weibull of the non-calm samples at the record height.
    pub k: f64,
    pub k_se: f64,
    pub c: f64,
    pub c_se: f64,
    pub sectors: Vec<SectorFit>,
    /// Measurement height, the altitude the parametric block is for, the
    /// wind profile and U(altitude) / U(height).
    pub height_m: f64,
    pub altitude_m: f64,
    pub shear: String,
    pub height_factor: f64,
    /// The gaps of the record, as read.
    pub record: String,
}

/// Sector (0..12) of a from-direction, deg.
pub fn sector_of(from_deg: f64) -> usize {
    (((from_deg + 15.0).rem_euclid(360.0)) / 30.0) as usize % SECTORS
}

/// The first bytes of a block `skysail wind fit --out` writes.
pub const SIGNATURE: &str = "# Parametric climate fitted by `skysail wind fit`";

/// Fits `record`'s samples inside `window` (by their local time).
#[allow(clippy::too_many_arguments)]
pub fn fit(
    record: &Record,
    window: &Window,
    calm_below_mps: f64,
    height_m: f64,
    altitude_m: f64,
    shear: Shear,
) -> Result<ClimateFit, String> {
    let used: Vec<_> = record
        .samples
        .iter()
        .filter(|s| window.is_all() || window.contains(s.local_s))
        .collect();
    if used.len() < 2 {
        return Err(format!(
            "has {} samples within {}; a fit needs at least two",
            used.len(),
            window.describe()
        ));
    }
    let calm = used.iter().filter(|s| s.speed_mps < calm_below_mps).count();
    let windy: Vec<_> = used
        .iter()
        .filter(|s| s.speed_mps >= calm_below_mps)
        .collect();
    let all: Vec<f64> = windy.iter().map(|s| s.speed_mps).collect();
    let WeibullFit {
        k, k_se, c, c_se, ..
    } = weibull::fit(&all).ok_or_else(|| {
        format!(
            "has fewer than two distinct speeds of at least {calm_below_mps} m/s within {}; no Weibull can be fitted",
            window.describe()
        )
    })?;
    let mut by_sector: Vec<Vec<f64>> = vec![Vec::new(); SECTORS];
    for s in &windy {
        by_sector[sector_of(s.from_deg)].push(s.speed_mps);
    }
    let sectors = by_sector
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let f = if v.len() >= MIN_SECTOR_SAMPLES {
                weibull::fit(v)
            } else {
                None
            };
            SectorFit {
                from_deg: 30.0 * i as f64,
                freq: v.len() as f64 / windy.len().max(1) as f64,
                n: v.len(),
                mean_mps: if v.is_empty() {
                    0.0
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                },
                k: f.map(|f| f.k),
                c: f.map(|f| f.c),
            }
        })
        .collect();
    Ok(ClimateFit {
        file: record.file.clone(),
        sha256: record.sha256.clone(),
        window: window.describe(),
        samples: used.len(),
        hours: used.len() as f64 * record.step_s / 3600.0,
        calm_below_mps,
        calm_frac: calm as f64 / used.len() as f64,
        mean_mps: used.iter().map(|s| s.speed_mps).sum::<f64>() / used.len() as f64,
        k,
        k_se,
        c,
        c_se,
        sectors,
        height_m,
        altitude_m,
        shear: shear.describe(),
        height_factor: shear.factor(height_m, altitude_m),
        record: record.describe(),
    })
}

impl ClimateFit {
    /// The equivalent parametric climate as TOML tables under `table`
    /// (`wind` for a scenario, `axis.options.NAME` for a study's climate
    /// axis), at the flight altitude.
    pub fn toml(&self, table: &str) -> String {
        let f = self.height_factor;
        let weights: Vec<String> = self
            .sectors
            .iter()
            .map(|s| format!("{:.4}", s.freq))
            .collect();
        format!(
            "{SIGNATURE} to {file}\n\
             # (sha256 {sha}), {n} samples, {window}: Weibull of the non-calm\n\
             # samples by maximum likelihood (k = {k:.3} +- {kse:.3}, c = {c:.3} +- {cse:.3} m/s\n\
             # at {h} m), calm fraction below {calm} m/s, 12-sector frequencies;\n\
             # speeds carried from {h} m to {alt} m by the {shear} (x {f:.4}).\n\
             # Speed and direction are independent here; the record's drift is not fitted.\n\
             [{table}.speed]\n\
             distribution = \"weibull\"\n\
             k = {k:.4}\n\
             c_mps = {cs:.4}\n\
             calm_frac = {cf:.4}\n\
             calm_below_mps = {cb:.4}\n\n\
             [{table}.direction]\n\
             distribution = \"sectors\"\n\
             weights = [{w}]\n\n\
             [{table}.drift]\n\
             speed_sigma_mps = 0.0\n\
             direction_sigma_deg = 0.0\n",
            file = self.file,
            sha = &self.sha256[..16.min(self.sha256.len())],
            n = self.samples,
            window = self.window,
            k = self.k,
            kse = self.k_se,
            c = self.c,
            cse = self.c_se,
            h = self.height_m,
            calm = self.calm_below_mps,
            alt = self.altitude_m,
            shear = self.shear,
            cs = self.c * f,
            cf = self.calm_frac,
            cb = self.calm_below_mps * f,
            w = weights.join(", "),
        )
    }

    /// The human-readable report.
    pub fn text(&self) -> String {
        let mut s = format!(
            "{}\n  window: {}\n  samples: {} ({:.0} h)\n  calm (below {} m/s): {:.1} %\n  mean speed: {:.2} m/s at {} m\n  Weibull of non-calm samples: k = {:.3} +- {:.3}, c = {:.3} +- {:.3} m/s (maximum likelihood, asymptotic standard errors)\n\n  sector  from_deg  freq_%   n      mean_mps  k      c_mps\n",
            self.record,
            self.window,
            self.samples,
            self.hours,
            self.calm_below_mps,
            100.0 * self.calm_frac,
            self.mean_mps,
            self.height_m,
            self.k,
            self.k_se,
            self.c,
            self.c_se,
        );
        for (i, x) in self.sectors.iter().enumerate() {
            let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
            s += &format!(
                "  {:<6}  {:>8.0}  {:>6.2}  {:<5}  {:>8.2}  {:<5}  {}\n",
                i,
                x.from_deg,
                100.0 * x.freq,
                x.n,
                x.mean_mps,
                opt(x.k),
                opt(x.c)
            );
        }
        s
    }
}
