//! CFD campaigns as they come: forces in wind or body axes, dimensional or
//! as coefficients, moments about any point of the hull axis, breakpoints
//! that are not uniform and combinations that were never run.
//!
//! Every row is first converted exactly to what the engines tabulate:
//! wind-axis forces P1, P2 (N) and the yaw moment about the design's G
//! (N m) at the file's reference density. The grid of breakpoints (the
//! distinct values of each axis) is then completed (a missing combination is
//! interpolated linearly between its nearest given neighbours along the
//! hull-angle, then the sail-angle, then the speed axis; one with no pair of
//! neighbours along any axis lies outside the campaign and takes the
//! out-of-range policy), and resampled once onto the uniform grid the
//! engines look up: linearly in the angles and, in speed, linearly in the
//! coefficient F / V^2 (forces follow the V^2 law between the campaign's
//! speeds), so that the engine's trilinear lookup reproduces the campaign
//! exactly at every breakpoint when the uniform step divides the
//! breakpoints' spacing (docs/table-format.md).

use super::table::{AeroTable, Axis, Source};
use super::{OutOfRange, SemiEmpirical, MAX_TABLE_CELLS};
use crate::error::{Error, Result};
use crate::model::design::Design;

/// The axes the forces of a file are given in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceAxes {
    /// P1 along the relative-wind flow (drag), P2 to the left of the flow.
    Wind,
    /// Fx along the hull axis towards the nose, Fy across it to the left.
    Body,
}

/// Whether values are forces and moments or coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Values {
    Dimensional,
    /// F = C q S and M = C_n q S L, q = rho_ref V^2 / 2.
    Coefficients {
        area_m2: f64,
        length_m: f64,
    },
}

/// How a file states its values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Form {
    pub axes: ForceAxes,
    pub values: Values,
    /// The moment reference point's distance from the nose along the hull
    /// axis, m; `None`: moments are about G.
    pub moment_reference_from_nose_m: Option<f64>,
}

impl Default for Form {
    fn default() -> Self {
        Self {
            axes: ForceAxes::Wind,
            values: Values::Dimensional,
            moment_reference_from_nose_m: None,
        }
    }
}

impl Form {
    /// The value columns of this form.
    pub fn columns(&self) -> [&'static str; 3] {
        match (self.axes, self.values) {
            (ForceAxes::Wind, Values::Dimensional) => ["p1_n", "p2_n", "mp_nm"],
            (ForceAxes::Body, Values::Dimensional) => ["fx_n", "fy_n", "mp_nm"],
            (ForceAxes::Wind, Values::Coefficients { .. }) => ["c_p1", "c_p2", "c_n"],
            (ForceAxes::Body, Values::Coefficients { .. }) => ["c_x", "c_y", "c_n"],
        }
    }

    /// Values in this form -> wind-axis forces and the moment about G (at
    /// `cg_from_nose_m`), at hull angle `beta` (rad), speed `v`, density `rho`.
    pub fn to_wind_at_g(
        &self,
        x: [f64; 3],
        beta: f64,
        v: f64,
        rho: f64,
        cg_from_nose_m: f64,
    ) -> [f64; 3] {
        let (fscale, mscale) = self.scales(v, rho);
        let (a, b, m) = (x[0] * fscale, x[1] * fscale, x[2] * mscale);
        let (s, c) = beta.sin_cos();
        let (p1, p2, fy) = match self.axes {
            ForceAxes::Wind => (a, b, a * s - b * c),
            ForceAxes::Body => (-c * a + s * b, -s * a - c * b, b),
        };
        let m_g = match self.moment_reference_from_nose_m {
            Some(d) => m + (cg_from_nose_m - d) * fy,
            None => m,
        };
        [p1, p2, m_g]
    }

    /// The inverse of `to_wind_at_g`.
    pub fn from_wind_at_g(
        &self,
        w: [f64; 3],
        beta: f64,
        v: f64,
        rho: f64,
        cg_from_nose_m: f64,
    ) -> [f64; 3] {
        let (s, c) = beta.sin_cos();
        let (p1, p2) = (w[0], w[1]);
        let fy = p1 * s - p2 * c;
        let (a, b) = match self.axes {
            ForceAxes::Wind => (p1, p2),
            ForceAxes::Body => (-(p1 * c + p2 * s), fy),
        };
        let m = match self.moment_reference_from_nose_m {
            Some(d) => w[2] - (cg_from_nose_m - d) * fy,
            None => w[2],
        };
        let (fscale, mscale) = self.scales(v, rho);
        [a / fscale, b / fscale, m / mscale]
    }

    /// Force and moment per unit value: 1 (dimensional), or q S and q S L.
    fn scales(&self, v: f64, rho: f64) -> (f64, f64) {
        match self.values {
            Values::Dimensional => (1.0, 1.0),
            Values::Coefficients { area_m2, length_m } => {
                let qs = 0.5 * rho * v * v * area_m2;
                (qs, qs * length_m)
            }
        }
    }

    /// The header lines that declare this form.
    pub fn header(&self) -> String {
        let mut s = format!(
            "# force_axes = {}\n# values = {}\n",
            match self.axes {
                ForceAxes::Wind => "wind",
                ForceAxes::Body => "body",
            },
            match self.values {
                Values::Dimensional => "dimensional",
                Values::Coefficients { .. } => "coefficients",
            }
        );
        if let Values::Coefficients { area_m2, length_m } = self.values {
            s += &format!("# reference_area_m2 = {area_m2}\n# reference_length_m = {length_m}\n");
        }
        if let Some(d) = self.moment_reference_from_nose_m {
            s += &format!("# moment_reference_from_nose_m = {d}\n");
        }
        s
    }
}

/// One row of a campaign as written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub line: u64,
    pub beta_deg: f64,
    pub gamma_deg: f64,
    pub speed_mps: f64,
    /// The three value columns of the file's form.
    pub values: [f64; 3],
}

/// A parsed campaign file.
#[derive(Clone, Debug, PartialEq)]
pub struct Campaign {
    pub file: String,
    pub rho_ref_kg_m3: f64,
    pub symmetric: bool,
    pub form: Form,
    pub points: Vec<Point>,
}

/// Uniform steps of the resampled grid (`None`: chosen, see `choose_step`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ResampleSteps {
    pub beta_deg: Option<f64>,
    pub gamma_deg: Option<f64>,
    pub speed_mps: Option<f64>,
}

/// What resampling did, for `skysail table check`.
#[derive(Clone, Debug, PartialEq)]
pub struct Resampling {
    /// Breakpoints of each axis (deg, deg, m/s).
    pub breakpoints: [Vec<f64>; 3],
    /// The uniform steps chosen (deg, deg, m/s), and whether each divides
    /// its breakpoints' spacing (the lookup is then exact at them).
    pub steps: [f64; 3],
    pub exact: [bool; 3],
    /// Combinations of breakpoints not in the file: interpolated inside the
    /// campaign, and outside it (taken from the policy).
    pub interpolated: usize,
    pub outside: usize,
    /// The resampled table evaluated back at every row of the file: largest
    /// and RMS difference per channel (P1 N, P2 N, M_P N m), and the rows.
    pub max_abs: [f64; 3],
    pub rms: [f64; 3],
    pub rows: usize,
}

fn err(file: &str, msg: impl Into<String>) -> Error {
    Error::table(file, msg)
}

/// Sorted distinct values (within 1e-9 relative).
fn breakpoints(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|b, a| (*b - *a).abs() <= 1e-9 * (1.0 + a.abs()));
    v
}

fn position(bps: &[f64], x: f64) -> usize {
    bps.partition_point(|&b| b < x - 1e-9 * (1.0 + x.abs()))
}

/// Largest speed step of a resampled table, m/s: the built-in table's, so
/// that the engine's linear lookup between speeds follows the V^2 law
/// resampling puts between the campaign's speeds (1 % at 5 m/s).
pub const MAX_SPEED_STEP_MPS: f64 = 1.0;

/// The largest step min_spacing / m (m = 1..16, and the step at most
/// `max_step`) that puts every breakpoint on the uniform grid from the
/// first; a quarter of that largest step when none does.
pub fn choose_step(bps: &[f64], max_step: f64) -> (f64, bool) {
    let min = bps
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    let first = (min / max_step).ceil().max(1.0) as usize;
    for m in first..first + 16 {
        let h = min / m as f64;
        if divides(bps, h) {
            return (h, true);
        }
    }
    (min / first as f64 / 4.0, false)
}

fn divides(bps: &[f64], h: f64) -> bool {
    bps.iter().all(|&x| {
        let f = (x - bps[0]) / h;
        (f - f.round()).abs() < 1e-6
    })
}

/// Index and fraction of `x` between breakpoints (clamped to the ends).
fn bracket(bps: &[f64], x: f64) -> (usize, f64) {
    let n = bps.len();
    if x <= bps[0] {
        return (0, 0.0);
    }
    if x >= bps[n - 1] {
        return (n - 2, 1.0);
    }
    let i = bps.partition_point(|&b| b <= x).clamp(1, n - 1) - 1;
    (i, (x - bps[i]) / (bps[i + 1] - bps[i]))
}

impl Campaign {
    /// The campaign as the engines' table (wind axes, moments about the
    /// design's G, uniform axes covering the breakpoints), and what the
    /// resampling did. Cells from missing combinations are marked.
    pub fn to_table(
        &self,
        design: &Design,
        policy: OutOfRange,
        steps: &ResampleSteps,
    ) -> Result<(AeroTable<f64>, Resampling)> {
        let file = self.file.as_str();
        let cg = design.hull.cg_from_nose_m;
        let rho = self.rho_ref_kg_m3;
        let bps = [
            breakpoints(self.points.iter().map(|p| p.beta_deg)),
            breakpoints(self.points.iter().map(|p| p.gamma_deg)),
            breakpoints(self.points.iter().map(|p| p.speed_mps)),
        ];
        for (k, name) in ["beta_a_deg", "gamma_s_deg", "speed_mps"]
            .iter()
            .enumerate()
        {
            if bps[k].len() < 2 {
                return Err(err(
                    file,
                    format!(
                        "axis {name} has {} distinct value(s) ({}); a table needs at least 2 on each axis",
                        bps[k].len(),
                        bps[k].iter().map(|x| fmt(*x)).collect::<Vec<_>>().join(", ")
                    ),
                ));
            }
        }
        let [nb, ng, nv] = [bps[0].len(), bps[1].len(), bps[2].len()];
        let total = nb as f64 * ng as f64 * nv as f64;
        if total > MAX_TABLE_CELLS as f64 {
            return Err(err(
                file,
                format!("{nb} x {ng} x {nv} breakpoints make {total:.3e} combinations, more than the {MAX_TABLE_CELLS} a table may have"),
            ));
        }
        let index = |ib: usize, ig: usize, iv: usize| (iv * ng + ig) * nb + ib;
        // Each grid value: wind-axis dimensional at G, and the line it came from.
        let mut grid: Vec<Option<([f64; 3], u64)>> = vec![None; nb * ng * nv];
        for p in &self.points {
            let i = index(
                position(&bps[0], p.beta_deg),
                position(&bps[1], p.gamma_deg),
                position(&bps[2], p.speed_mps),
            );
            if let Some((_, first)) = grid[i] {
                return Err(err(
                    file,
                    format!(
                        "line {}: beta_a_deg = {}, gamma_s_deg = {}, speed_mps = {} repeats line {first}; give each combination once",
                        p.line,
                        fmt(p.beta_deg),
                        fmt(p.gamma_deg),
                        fmt(p.speed_mps)
                    ),
                ));
            }
            let w = self
                .form
                .to_wind_at_g(p.values, p.beta_deg.to_radians(), p.speed_mps, rho, cg);
            grid[i] = Some((w, p.line));
        }
        let present = grid.iter().filter(|g| g.is_some()).count();
        if (present as f64) < 0.5 * total {
            return Err(err(
                file,
                format!(
                    "the rows do not form a grid: {present} of the {nb} x {ng} x {nv} = {total} combinations of the axes' distinct values are given (at least half are needed); \
                     a table lists every combination of a few breakpoints per axis, some may be missing"
                ),
            ));
        }
        // Missing combinations: linear between the nearest given neighbours
        // along one axis, else outside the campaign.
        let model = SemiEmpirical::new(design);
        let mut full: Vec<[f64; 4]> = vec![[0.0; 4]; grid.len()];
        let (mut interpolated, mut outside) = (0, 0);
        for iv in 0..nv {
            for ig in 0..ng {
                for ib in 0..nb {
                    let i = index(ib, ig, iv);
                    if let Some((w, _)) = grid[i] {
                        full[i] = [w[0], w[1], w[2], 0.0];
                        continue;
                    }
                    let at = [ib, ig, iv];
                    let mut found = None;
                    for axis in 0..3 {
                        let n = bps[axis].len();
                        let step = |j: usize| {
                            let mut a = at;
                            a[axis] = j;
                            index(a[0], a[1], a[2])
                        };
                        let lo = (0..at[axis]).rev().find(|&j| grid[step(j)].is_some());
                        let hi = (at[axis] + 1..n).find(|&j| grid[step(j)].is_some());
                        if let (Some(lo), Some(hi)) = (lo, hi) {
                            let t = (bps[axis][at[axis]] - bps[axis][lo])
                                / (bps[axis][hi] - bps[axis][lo]);
                            let (a, b) = (grid[step(lo)].unwrap().0, grid[step(hi)].unwrap().0);
                            found = Some([0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * t));
                            break;
                        }
                    }
                    let w = match (found, policy) {
                        (Some(w), _) => {
                            interpolated += 1;
                            w
                        }
                        (None, OutOfRange::Error) => {
                            return Err(err(
                                file,
                                format!(
                                    "the combination beta_a_deg = {}, gamma_s_deg = {}, speed_mps = {} is missing and lies outside the campaign (no given neighbours on both sides along any axis); \
                                     give it, or use out_of_range = \"fill\" or \"clamp\"",
                                    fmt(bps[0][ib]),
                                    fmt(bps[1][ig]),
                                    fmt(bps[2][iv])
                                ),
                            ))
                        }
                        (None, OutOfRange::Fill) => {
                            outside += 1;
                            model.eval(
                                bps[0][ib].to_radians(),
                                bps[1][ig].to_radians(),
                                bps[2][iv],
                                rho,
                            )
                        }
                        (None, OutOfRange::Clamp) => {
                            outside += 1;
                            nearest_given(&grid, &at, [nb, ng, nv])
                        }
                    };
                    full[i] = [w[0], w[1], w[2], 1.0];
                }
            }
        }
        // Uniform axes from the first breakpoint, covering the last.
        let overrides = [steps.beta_deg, steps.gamma_deg, steps.speed_mps];
        let mut chosen = [0.0; 3];
        let mut exact = [false; 3];
        let mut axes = Vec::new();
        for k in 0..3 {
            let (h, e) = match overrides[k] {
                Some(h) => (h, divides(&bps[k], h)),
                None => choose_step(
                    &bps[k],
                    if k == 2 {
                        MAX_SPEED_STEP_MPS
                    } else {
                        f64::INFINITY
                    },
                ),
            };
            chosen[k] = h;
            exact[k] = e;
            let span = bps[k][bps[k].len() - 1] - bps[k][0];
            let n = ((span / h - 1e-6).ceil().max(1.0)) as usize + 1;
            axes.push((bps[k][0], h, n));
        }
        let cells = axes.iter().map(|a| a.2 as f64).product::<f64>();
        if cells > MAX_TABLE_CELLS as f64 {
            return Err(err(
                file,
                format!(
                    "resampling at steps {} deg, {} deg, {} m/s needs {cells:.3e} cells, more than the {MAX_TABLE_CELLS} a table may have; choose coarser steps",
                    fmt(chosen[0]),
                    fmt(chosen[1]),
                    fmt(chosen[2])
                ),
            ));
        }
        let (ub, ug, uv) = (axes[0], axes[1], axes[2]);
        let eval = |b: f64, g: f64, v: f64| -> [f64; 4] {
            let (i, fb) = bracket(&bps[0], b);
            let (j, fg) = bracket(&bps[1], g);
            let (l, fv) = bracket(&bps[2], v);
            let mut out = [0.0; 4];
            let beyond =
                b > bps[0][nb - 1] + 1e-9 || g > bps[1][ng - 1] + 1e-9 || v > bps[2][nv - 1] + 1e-9;
            // Linear in the angles; in speed linear in F / V^2 (the
            // coefficient), so that between coarse speed breakpoints forces
            // follow the V^2 law; exact at the breakpoints either way.
            let v_at = v.clamp(bps[2][0], bps[2][nv - 1]);
            for (db, wb) in [(0, 1.0 - fb), (1, fb)] {
                for (dg, wg) in [(0, 1.0 - fg), (1, fg)] {
                    for (dv, wv) in [(0, 1.0 - fv), (1, fv)] {
                        let w = wb * wg * wv;
                        if w <= 1e-12 {
                            continue;
                        }
                        let c = full[index(i + db, j + dg, l + dv)];
                        let law = (v_at / bps[2][l + dv]).powi(2);
                        for k in 0..3 {
                            out[k] += w * c[k] * law;
                        }
                        out[3] = out[3].max(c[3]);
                    }
                }
            }
            if beyond {
                out[3] = 1.0;
            }
            out
        };
        let mut cells = Vec::with_capacity(ub.2 * ug.2 * uv.2);
        for iv in 0..uv.2 {
            for ig in 0..ug.2 {
                for ib in 0..ub.2 {
                    cells.push(eval(
                        ub.0 + ub.1 * ib as f64,
                        ug.0 + ug.1 * ig as f64,
                        uv.0 + uv.1 * iv as f64,
                    ));
                }
            }
        }
        let table = AeroTable {
            beta: Axis::new(ub.0.to_radians(), ub.1.to_radians(), ub.2),
            gamma: Axis::new(ug.0.to_radians(), ug.1.to_radians(), ug.2),
            speed: Axis::new(uv.0, uv.1, uv.2),
            rho_ref_kg_m3: rho,
            cells,
            source: Source::Imported {
                path: file.to_string(),
                policy: policy.name().into(),
            },
            symmetric: self.symmetric,
        };
        // The engine's lookup at every row of the file.
        let lookup = table.lookup_at_density(rho);
        let mut max_abs = [0.0f64; 3];
        let mut sq = [0.0f64; 3];
        for p in &self.points {
            let w = self
                .form
                .to_wind_at_g(p.values, p.beta_deg.to_radians(), p.speed_mps, rho, cg);
            let got = lookup.table_lookup(
                p.beta_deg.to_radians(),
                p.gamma_deg.to_radians(),
                p.speed_mps,
            );
            for k in 0..3 {
                let d = (got[k] - w[k]).abs();
                max_abs[k] = max_abs[k].max(d);
                sq[k] += d * d;
            }
        }
        let rows = self.points.len();
        if self.symmetric {
            check_symmetry(&table, file)?;
        }
        Ok((
            table,
            Resampling {
                breakpoints: bps,
                steps: chosen,
                exact,
                interpolated,
                outside,
                max_abs,
                rms: sq.map(|s| (s / rows as f64).sqrt()),
                rows,
            },
        ))
    }

    /// The rows as wind-axis forces and moments about G (for plots).
    pub fn wind_points(&self, design: &Design) -> Vec<(Point, [f64; 3])> {
        self.points
            .iter()
            .map(|p| {
                (
                    *p,
                    self.form.to_wind_at_g(
                        p.values,
                        p.beta_deg.to_radians(),
                        p.speed_mps,
                        self.rho_ref_kg_m3,
                        design.hull.cg_from_nose_m,
                    ),
                )
            })
            .collect()
    }
}

/// The given value nearest (in index steps) to a missing combination.
fn nearest_given(grid: &[Option<([f64; 3], u64)>], at: &[usize; 3], n: [usize; 3]) -> [f64; 3] {
    let mut best = (usize::MAX, [0.0; 3]);
    for iv in 0..n[2] {
        for ig in 0..n[1] {
            for ib in 0..n[0] {
                if let Some((w, _)) = grid[(iv * n[1] + ig) * n[0] + ib] {
                    let d = ib.abs_diff(at[0]) + ig.abs_diff(at[1]) + iv.abs_diff(at[2]);
                    if d < best.0 {
                        best = (d, w);
                    }
                }
            }
        }
    }
    best.1
}

pub fn fmt(x: f64) -> String {
    let r = (x * 1e6).round() / 1e6;
    // f64's Display writes every digit of a large number (1e300 as 301).
    if r.abs() >= 1e12 {
        crate::input::number(r)
    } else {
        format!("{r}")
    }
}

/// Checks a table declared mirror-symmetric: P1(-beta, -gamma) =
/// P1(beta, gamma), P2 and M_P opposite (1e-3 of the largest value at that
/// speed).
fn check_symmetry(t: &AeroTable<f64>, file: &str) -> Result<()> {
    for iv in 0..t.speed.n {
        let scale = (0..t.beta.n * t.gamma.n)
            .map(|i| t.cells[iv * t.beta.n * t.gamma.n + i])
            .flat_map(|c| [c[0].abs(), c[1].abs(), c[2].abs()])
            .fold(1e-9, f64::max);
        for ig in 0..t.gamma.n {
            for ib in 0..t.beta.n {
                let (b, g) = (t.beta.value(ib), t.gamma.value(ig));
                let (Some(mb), Some(mg)) = (t.beta.index_of(-b), t.gamma.index_of(-g)) else {
                    continue;
                };
                let c = t.cell(ib, ig, iv);
                let m = t.cell(mb, mg, iv);
                let bad = [(c[0] - m[0]), (c[1] + m[1]), (c[2] + m[2])]
                    .iter()
                    .any(|d| d.abs() > 1e-3 * scale);
                if bad {
                    return Err(err(
                        file,
                        format!(
                            "declared symmetric, but at beta_a_deg = {}, gamma_s_deg = {}, speed_mps = {} \
                             (P1, P2, M_P) = ({}, {}, {}) does not mirror ({}, {}, {}) at the opposite angles \
                             (expected P1 equal, P2 and M_P opposite)",
                            fmt(b.to_degrees()),
                            fmt(g.to_degrees()),
                            fmt(t.speed.value(iv)),
                            c[0], c[1], c[2], m[0], m[1], m[2]
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}
