//! CSV import and export of aerodynamic tables (`docs/table-format.md`).
//!
//! Header lines start with `#` and carry `key = value` metadata
//! (`rho_ref_kg_m3` is required, `symmetric` optional). The data columns are
//! `beta_a_deg, gamma_s_deg, speed_mps, p1_n, p2_n, mp_nm`, one row per grid
//! point in grid order: hull angle fastest, then sail angle, then speed. The
//! loader checks that every axis is strictly increasing and uniform, that
//! every grid point is present exactly once, that values are finite, and
//! that a table declaring `symmetric = true` is.

use super::table::{AeroTable, Axis, Source};
use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

const COLUMNS: [&str; 6] = [
    "beta_a_deg",
    "gamma_s_deg",
    "speed_mps",
    "p1_n",
    "p2_n",
    "mp_nm",
];

struct Row {
    line: u64,
    v: [f64; 6],
}

/// Reads and validates a table file.
pub fn read(path: &Path) -> Result<AeroTable<f64>> {
    let file = path.display().to_string();
    let text = crate::input::read_text(path, crate::input::MAX_TABLE_BYTES)?;
    parse(&text, &file)
}

fn err(file: &str, msg: impl Into<String>) -> Error {
    Error::table(file, msg)
}

/// Parses table text; `file` names it in errors.
pub fn parse(text: &str, file: &str) -> Result<AeroTable<f64>> {
    let mut rho_ref = None;
    let mut symmetric = false;
    for (i, line) in text.lines().enumerate() {
        let Some(meta) = line.trim().strip_prefix('#') else {
            continue;
        };
        let Some((k, v)) = meta.split_once('=') else {
            continue;
        };
        let (k, v) = (k.trim(), v.trim());
        match k {
            "rho_ref_kg_m3" => {
                let rho: f64 = v.parse().map_err(|_| {
                    err(
                        file,
                        format!("line {}: rho_ref_kg_m3 = {v} is not a number", i + 1),
                    )
                })?;
                // From a high-altitude balloon (about 0.01 kg/m^3 at 30 km)
                // to cold air at sea level (1.5 kg/m^3), with margin.
                if !(rho.is_finite() && (0.005..=2.0).contains(&rho)) {
                    return Err(err(
                        file,
                        format!(
                            "line {}: rho_ref_kg_m3 = {v} is outside [0.005, 2] kg/m^3",
                            i + 1
                        ),
                    ));
                }
                if let Some(earlier) = rho_ref.filter(|r: &f64| *r != rho) {
                    return Err(err(
                        file,
                        format!(
                            "line {}: rho_ref_kg_m3 = {v} contradicts the earlier {earlier}; give it once",
                            i + 1
                        ),
                    ));
                }
                rho_ref = Some(rho);
            }
            "symmetric" => {
                symmetric = match v {
                    "true" => true,
                    "false" => false,
                    _ => {
                        return Err(err(
                            file,
                            format!("line {}: symmetric = {v} must be true or false", i + 1),
                        ))
                    }
                }
            }
            _ => {}
        }
    }
    let rho_ref = rho_ref.ok_or_else(|| {
        err(file, "missing header line `# rho_ref_kg_m3 = <density>` (the density the forces are given at)")
    })?;

    let mut reader = ::csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(::csv::Trim::All)
        .from_reader(text.as_bytes());
    let headers = reader
        .headers()
        .map_err(|e| err(file, format!("cannot read the column header: {e}")))?
        .clone();
    for (j, h) in headers.iter().enumerate() {
        if headers.iter().take(j).any(|g| g == h) {
            return Err(err(
                file,
                format!("column `{h}` appears twice in the header; give each column once"),
            ));
        }
    }
    let mut col = [0usize; 6];
    for (j, name) in COLUMNS.iter().enumerate() {
        col[j] = headers.iter().position(|h| h == *name).ok_or_else(|| {
            err(
                file,
                format!(
                    "missing column `{name}`; the columns are {}",
                    COLUMNS.join(", ")
                ),
            )
        })?;
    }
    let mut rows = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| err(file, format!("malformed CSV: {e}")))?;
        let line = rec.position().map_or(0, |p| p.line());
        let mut v = [0.0; 6];
        for j in 0..6 {
            let s = rec.get(col[j]).unwrap_or("");
            let x: f64 = s.parse().map_err(|_| {
                err(
                    file,
                    format!("line {line}: {} = `{s}` is not a number", COLUMNS[j]),
                )
            })?;
            if !x.is_finite() {
                return Err(err(
                    file,
                    format!(
                        "line {line}: {} = {s} is not finite (values must be finite numbers)",
                        COLUMNS[j]
                    ),
                ));
            }
            v[j] = x;
        }
        rows.push(Row { line, v });
    }
    if rows.len() < 8 {
        return Err(err(
            file,
            format!(
                "{} data rows; a table needs at least 2 points on each of its 3 axes",
                rows.len()
            ),
        ));
    }

    // Hull-angle axis: the leading rows sharing the first (gamma, speed).
    let first = &rows[0];
    let nb = rows
        .iter()
        .take_while(|r| r.v[1] == first.v[1] && r.v[2] == first.v[2])
        .count();
    let beta = axis_from(file, "beta_a_deg", rows.iter().take(nb), 0)?;
    let ng = rows
        .iter()
        .step_by(nb)
        .take_while(|r| r.v[2] == first.v[2])
        .count();
    let gamma = axis_from(file, "gamma_s_deg", rows.iter().step_by(nb).take(ng), 1)?;
    let plane = nb * ng;
    if rows.len() % plane != 0 {
        return Err(err(
            file,
            format!(
                "incomplete grid: {} rows is not a whole number of {nb} hull angles x {ng} sail angles; \
                 a grid point is missing or repeated",
                rows.len()
            ),
        ));
    }
    let nv = rows.len() / plane;
    let speed = axis_from(file, "speed_mps", rows.iter().step_by(plane), 2)?;
    if speed.start <= 0.0 {
        return Err(err(
            file,
            format!(
                "speed_mps axis starts at {}; speeds must be > 0",
                speed.start
            ),
        ));
    }
    let mut cells = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        let (ib, ig, iv) = (i % nb, (i / nb) % ng, i / plane);
        let want = [beta.value(ib), gamma.value(ig), speed.value(iv)];
        let got = [r.v[0].to_radians(), r.v[1].to_radians(), r.v[2]];
        if (0..3).any(|k| (want[k] - got[k]).abs() > 1e-6 * (1.0 + want[k].abs())) {
            return Err(err(
                file,
                format!(
                    "line {}: expected grid point beta_a_deg = {}, gamma_s_deg = {}, speed_mps = {} \
                     but found {}, {}, {}: a grid point is missing or out of order \
                     (hull angle fastest, then sail angle, then speed)",
                    r.line,
                    fmt(want[0].to_degrees()),
                    fmt(want[1].to_degrees()),
                    fmt(want[2]),
                    r.v[0],
                    r.v[1],
                    r.v[2]
                ),
            ));
        }
        cells.push([r.v[3], r.v[4], r.v[5], 0.0]);
    }
    let _ = nv;
    let table = AeroTable {
        beta,
        gamma,
        speed,
        rho_ref_kg_m3: rho_ref,
        cells,
        source: Source::Imported {
            path: file.to_string(),
            policy: "none".into(),
        },
        symmetric,
    };
    if symmetric {
        check_symmetry(&table, file)?;
    }
    Ok(table)
}

fn fmt(x: f64) -> String {
    let r = (x * 1e6).round() / 1e6;
    format!("{r}")
}

/// A uniform, strictly increasing axis from the `k`-th column of `rows`
/// (angles converted to radians).
fn axis_from<'a>(
    file: &str,
    name: &str,
    rows: impl Iterator<Item = &'a Row>,
    k: usize,
) -> Result<Axis> {
    let pts: Vec<(u64, f64)> = rows.map(|r| (r.line, r.v[k])).collect();
    if pts.len() < 2 {
        return Err(err(
            file,
            format!(
                "axis {name} has {} value(s); at least 2 are needed",
                pts.len()
            ),
        ));
    }
    for w in pts.windows(2) {
        if w[1].1 <= w[0].1 {
            return Err(err(
                file,
                format!(
                    "line {}: axis {name} is not strictly increasing ({} after {})",
                    w[1].0, w[1].1, w[0].1
                ),
            ));
        }
    }
    let (x0, x1) = (pts[0].1, pts[pts.len() - 1].1);
    let step = (x1 - x0) / (pts.len() - 1) as f64;
    for (i, &(line, x)) in pts.iter().enumerate() {
        let want = x0 + step * i as f64;
        if (x - want).abs() > 1e-6 * step.abs().max(1e-9) * 1e3 {
            return Err(err(
                file,
                format!(
                    "line {line}: axis {name} is not uniform: {x} where a uniform axis has {} \
                     (lookups need equal spacing)",
                    fmt(want)
                ),
            ));
        }
    }
    let conv = if k < 2 { f64::to_radians } else { |x: f64| x };
    Ok(Axis::new(conv(x0), conv(step), pts.len()))
}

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

/// Writes `table` in the import format; returns the text.
pub fn to_string(table: &AeroTable<f64>) -> String {
    let mut out = Vec::new();
    let source = match &table.source {
        Source::Builtin => "builtin semi-empirical model".to_string(),
        Source::Imported { path, policy } => {
            format!("imported from {path}, out_of_range = {policy}")
        }
    };
    let _ = writeln!(
        out,
        "# skysail aerodynamic table, format 1 (docs/table-format.md)"
    );
    let _ = writeln!(out, "# source: {source}");
    let _ = writeln!(out, "# rho_ref_kg_m3 = {}", table.rho_ref_kg_m3);
    let _ = writeln!(out, "# symmetric = {}", table.symmetric);
    let _ = writeln!(out, "{}", COLUMNS.join(","));
    for iv in 0..table.speed.n {
        for ig in 0..table.gamma.n {
            for ib in 0..table.beta.n {
                let c = table.cell(ib, ig, iv);
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{}",
                    fmt(table.beta.value(ib).to_degrees()),
                    fmt(table.gamma.value(ig).to_degrees()),
                    fmt(table.speed.value(iv)),
                    c[0],
                    c[1],
                    c[2]
                );
            }
        }
    }
    String::from_utf8(out).expect("table text is ASCII")
}
