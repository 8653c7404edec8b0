//! CSV import and export of aerodynamic tables (`docs/table-format.md`).
//!
//! Header lines start with `#`; those of the form `# key = value` (a bare
//! identifier before the `=`) declare the file: `rho_ref_kg_m3` (required),
//! `symmetric`, and the form of its values: `force_axes` (`wind` or `body`),
//! `values` (`dimensional` or `coefficients`, with `reference_area_m2` and
//! `reference_length_m`) and `moment_reference_from_nose_m`. The columns are
//! `beta_a_deg, gamma_s_deg, speed_mps` and the three of the form
//! (`Form::columns`), rows in any order, one per combination of the axes'
//! breakpoints, some of which may be missing (`campaign`).

use super::campaign::{fmt, Campaign, ForceAxes, Form, Point, Values};
use super::table::AeroTable;
use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

const AXES: [&str; 3] = ["beta_a_deg", "gamma_s_deg", "speed_mps"];

/// The header keys a table file may declare.
pub const KEYS: [&str; 7] = [
    "rho_ref_kg_m3",
    "symmetric",
    "force_axes",
    "values",
    "reference_area_m2",
    "reference_length_m",
    "moment_reference_from_nose_m",
];

/// Reads a table file.
pub fn read(path: &Path) -> Result<Campaign> {
    let file = path.display().to_string();
    let text = crate::input::read_text(path, crate::input::MAX_TABLE_BYTES)?;
    parse(&text, &file)
}

fn err(file: &str, msg: impl Into<String>) -> Error {
    Error::table(file, msg)
}

/// The first bytes of a table skysail writes (`table export`).
pub const SIGNATURE: &str = "# skysail aerodynamic table";

/// Speeds a table row may have, m/s: those of the built-in table's range
/// (`aero.speed_min_mps`, `aero.speed_max_mps`).
pub const MIN_SPEED_MPS: f64 = 0.1;
pub const MAX_SPEED_MPS: f64 = 100.0;

/// Largest magnitude of a force, moment or coefficient in a table (a
/// billion newtons is far beyond any aerostat; it keeps the resampling's
/// arithmetic finite).
pub const MAX_VALUE: f64 = 1e9;

/// Parses table text; `file` names it in errors.
pub fn parse(text: &str, file: &str) -> Result<Campaign> {
    let mut keys: std::collections::BTreeMap<&str, (usize, &str)> = Default::default();
    for (i, line) in text.lines().enumerate() {
        let Some(meta) = line.trim().strip_prefix('#') else {
            continue;
        };
        let Some((k, v)) = meta.split_once('=') else {
            continue;
        };
        let (k, v) = (k.trim(), v.trim());
        if k.is_empty() || !k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            continue;
        }
        if !KEYS.contains(&k) {
            return Err(err(
                file,
                format!(
                    "line {}: unknown header key `{}`; the keys are {}",
                    i + 1,
                    crate::input::shown(k),
                    KEYS.join(", ")
                ),
            ));
        }
        if let Some((first, earlier)) = keys.get(k) {
            if *earlier != v {
                return Err(err(
                    file,
                    format!(
                        "line {}: {k} = {} contradicts {} on line {first}; give it once",
                        i + 1,
                        crate::input::shown(v),
                        crate::input::shown(earlier)
                    ),
                ));
            }
        }
        keys.insert(k, (i + 1, v));
    }
    let number = |k: &str, lo: f64, hi: f64, unit: &str| -> Result<Option<f64>> {
        let Some(&(line, v)) = keys.get(k) else {
            return Ok(None);
        };
        let x: f64 = v.parse().map_err(|_| {
            err(
                file,
                format!(
                    "line {line}: {k} = {} is not a number",
                    crate::input::shown(v)
                ),
            )
        })?;
        if !(x.is_finite() && x >= lo && x <= hi) {
            return Err(err(
                file,
                format!(
                    "line {line}: {k} = {} is outside [{lo}, {hi}] {unit}",
                    crate::input::shown(v)
                ),
            ));
        }
        Ok(Some(x))
    };
    // From a high-altitude balloon (about 0.01 kg/m^3 at 30 km) to cold air
    // at sea level (1.5 kg/m^3), with margin.
    let rho_ref = number("rho_ref_kg_m3", 0.005, 2.0, "kg/m^3")?.ok_or_else(|| {
        err(
            file,
            "missing header line `# rho_ref_kg_m3 = <density>` (the density the forces are given at)",
        )
    })?;
    let choice = |k: &str, options: &[&str], default: &str| -> Result<String> {
        match keys.get(k) {
            None => Ok(default.to_string()),
            Some(&(_, v)) if options.contains(&v) => Ok(v.to_string()),
            Some(&(line, v)) => Err(err(
                file,
                format!(
                    "line {line}: {k} = {} must be {}",
                    crate::input::shown(v),
                    options
                        .iter()
                        .map(|o| format!("`{o}`"))
                        .collect::<Vec<_>>()
                        .join(" or ")
                ),
            )),
        }
    };
    let symmetric = choice("symmetric", &["true", "false"], "false")? == "true";
    let axes = match choice("force_axes", &["wind", "body"], "wind")?.as_str() {
        "body" => ForceAxes::Body,
        _ => ForceAxes::Wind,
    };
    let area = number("reference_area_m2", 1e-6, 1e6, "m^2")?;
    let length = number("reference_length_m", 1e-6, 1e4, "m")?;
    let values = match choice("values", &["dimensional", "coefficients"], "dimensional")?.as_str() {
        "coefficients" => match (area, length) {
            (Some(area_m2), Some(length_m)) => Values::Coefficients { area_m2, length_m },
            _ => {
                return Err(err(
                    file,
                    format!(
                        "line {}: values = coefficients needs `# reference_area_m2 = <m^2>` and `# reference_length_m = <m>` (F = C q S, M = C_n q S L)",
                        keys["values"].0
                    ),
                ))
            }
        },
        _ => {
            if let Some(k) = ["reference_area_m2", "reference_length_m"]
                .into_iter()
                .find(|k| keys.contains_key(k))
            {
                return Err(err(
                    file,
                    format!(
                        "line {}: {k} is given but the values are dimensional; declare `# values = coefficients` or remove it",
                        keys[k].0
                    ),
                ));
            }
            Values::Dimensional
        }
    };
    let form = Form {
        axes,
        values,
        moment_reference_from_nose_m: number("moment_reference_from_nose_m", -1e4, 1e4, "m")?,
    };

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
                format!(
                    "column `{}` appears twice in the header; give each column once",
                    crate::input::shown(h)
                ),
            ));
        }
    }
    let names: Vec<&str> = AXES.iter().chain(form.columns().iter()).copied().collect();
    let mut col = [0usize; 6];
    for (j, name) in names.iter().enumerate() {
        col[j] = headers.iter().position(|h| h == *name).ok_or_else(|| {
            err(
                file,
                format!(
                    "missing column `{name}`; a table {} has the columns {}",
                    describe(&form),
                    names.join(", ")
                ),
            )
        })?;
    }
    let mut points = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| err(file, format!("malformed CSV: {e}")))?;
        let line = rec.position().map_or(0, |p| p.line());
        let mut v = [0.0; 6];
        for j in 0..6 {
            let s = rec.get(col[j]).unwrap_or("");
            let x: f64 = s.parse().map_err(|_| {
                err(
                    file,
                    format!(
                        "line {line}: {} = `{}` is not a number",
                        names[j],
                        crate::input::shown(s)
                    ),
                )
            })?;
            if !x.is_finite() {
                return Err(err(
                    file,
                    format!(
                        "line {line}: {} = {} is not finite (values must be finite numbers)",
                        names[j],
                        crate::input::shown(s)
                    ),
                ));
            }
            v[j] = x;
        }
        if !(MIN_SPEED_MPS..=MAX_SPEED_MPS).contains(&v[2]) {
            return Err(err(
                file,
                format!(
                    "line {line}: speed_mps = {} is outside [{MIN_SPEED_MPS}, {MAX_SPEED_MPS}] m/s",
                    v[2]
                ),
            ));
        }
        if let Some(j) = (3..6).find(|&j| v[j].abs() > MAX_VALUE) {
            return Err(err(
                file,
                format!(
                    "line {line}: {} = {} is outside [-{MAX_VALUE:e}, {MAX_VALUE:e}] (N, N m or coefficients)",
                    names[j], v[j]
                ),
            ));
        }
        if v[0].abs() > 180.0 || v[1].abs() > 180.0 {
            return Err(err(
                file,
                format!(
                    "line {line}: beta_a_deg = {}, gamma_s_deg = {}: angles must be within -180..180 deg",
                    v[0], v[1]
                ),
            ));
        }
        points.push(Point {
            line,
            beta_deg: v[0],
            gamma_deg: v[1],
            speed_mps: v[2],
            values: [v[3], v[4], v[5]],
        });
    }
    if points.len() < 8 {
        return Err(err(
            file,
            format!(
                "{} data rows; a table needs at least 2 points on each of its 3 axes",
                points.len()
            ),
        ));
    }
    Ok(Campaign {
        file: file.to_string(),
        rho_ref_kg_m3: rho_ref,
        symmetric,
        form,
        points,
    })
}

/// "in wind axes, dimensional, moments about G" and the like.
pub fn describe(form: &Form) -> String {
    format!(
        "in {} axes, {}, moments about {}",
        match form.axes {
            ForceAxes::Wind => "wind",
            ForceAxes::Body => "body",
        },
        match form.values {
            Values::Dimensional => "dimensional".to_string(),
            Values::Coefficients { area_m2, length_m } =>
                format!("as coefficients (S = {area_m2} m^2, L = {length_m} m)"),
        },
        match form.moment_reference_from_nose_m {
            Some(d) => format!("the point {d} m aft of the nose"),
            None => "G".to_string(),
        }
    )
}

/// Writes `table` in `form` at the table's grid points, or at the given
/// breakpoints (deg, deg, m/s; values by the engine's lookup at rho_ref),
/// for a design with G `cg_from_nose_m` aft of the nose; returns the text.
pub fn to_string(
    table: &AeroTable<f64>,
    form: &Form,
    cg_from_nose_m: f64,
    at: Option<&[Vec<f64>; 3]>,
) -> String {
    let mut out = Vec::new();
    let source = match &table.source {
        super::Source::Builtin => "builtin semi-empirical model".to_string(),
        super::Source::Imported { path, policy } => {
            format!("imported from {path}, out_of_range = {policy}")
        }
    };
    let _ = writeln!(out, "{SIGNATURE}, format 2 (docs/table-format.md)");
    let _ = writeln!(out, "# source: {source}; {}", describe(form));
    let _ = writeln!(out, "# rho_ref_kg_m3 = {}", table.rho_ref_kg_m3);
    let _ = writeln!(out, "# symmetric = {}", table.symmetric);
    let _ = write!(out, "{}", form.header());
    let _ = writeln!(out, "{},{}", AXES.join(","), form.columns().join(","));
    let grid = match at {
        Some(a) => a.clone(),
        None => [
            table.beta.values().map(f64::to_degrees).collect(),
            table.gamma.values().map(f64::to_degrees).collect(),
            table.speed.values().collect(),
        ],
    };
    let lookup = table.lookup_at_density(table.rho_ref_kg_m3);
    // Converted at the angles as written, so that reading the file back
    // inverts the conversion exactly.
    let written = |x: f64| fmt(x).parse::<f64>().unwrap_or(x);
    for &v in &grid[2] {
        for &g in &grid[1] {
            for &b in &grid[0] {
                let (b, g, v) = (written(b), written(g), written(v));
                let w = match at {
                    None => {
                        let c = table.cell(
                            table.beta.index_of(b.to_radians()).unwrap_or(0),
                            table.gamma.index_of(g.to_radians()).unwrap_or(0),
                            table.speed.index_of(v).unwrap_or(0),
                        );
                        [c[0], c[1], c[2]]
                    }
                    Some(_) => {
                        let c = lookup.table_lookup(b.to_radians(), g.to_radians(), v);
                        [c[0], c[1], c[2]]
                    }
                };
                let x =
                    form.from_wind_at_g(w, b.to_radians(), v, table.rho_ref_kg_m3, cg_from_nose_m);
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{}",
                    fmt(b),
                    fmt(g),
                    fmt(v),
                    x[0],
                    x[1],
                    x[2]
                );
            }
        }
    }
    String::from_utf8(out).expect("table text is ASCII")
}
