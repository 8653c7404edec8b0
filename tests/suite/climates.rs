//! Measured and IEC climates: both record readers on small files (every
//! malformed case), the resampler's faithfulness (start times uniform over
//! the allowed windows, the record's speed distribution reproduced), window
//! restriction, the fit, the IEC values, and the draws' independence of
//! backend, threads and shards.

use skysail::engine::cpu::CpuEngine;
use skysail::engine::gpu::{GpuEngine, Want};
use skysail::engine::{Engine, Precision, RunOutput};
use skysail::model::wind::fit::{fit, sector_of};
use skysail::model::wind::measured::{Measured, Shear, Window};
use skysail::model::wind::philox;
use skysail::model::wind::record::{self, Format, ReadOptions, Record};
use skysail::model::wind::MeanSpeed;
use skysail::scenario::{self, Overrides};
use std::path::Path;

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn read(path: &Path, opts: &ReadOptions) -> skysail::error::Result<Record> {
    record::read(path, &path.display().to_string(), None, opts)
}

fn bundled_record() -> Record {
    let p = crate::root().join("scenarios/climates/synthetic-farm-2025.csv");
    read(&p, &ReadOptions::default()).unwrap()
}

/// The two-sample Kolmogorov-Smirnov statistic (ties handled).
fn ks2(mut a: Vec<f64>, mut b: Vec<f64>) -> f64 {
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0, 0, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

/// The 1 % critical value of the two-sample statistic.
fn ks2_critical(n: usize, m: usize) -> f64 {
    1.628 * ((n + m) as f64 / (n as f64 * m as f64)).sqrt()
}

#[test]
fn csv_reader_accepts_comments_calms_missing_values_and_both_time_forms() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "r.csv",
        "# station 17\ntime,speed_mps,from_deg,quality\n\
         2025-06-01T10:00+02:00,3.0,270,ok\n\
         2025-06-01T11:00+02:00,0,123,calm\n\
         2025-06-01T12:00+02:00,,90,missing\n\
         # a comment between rows\n\
         2025-06-01T13:00+02:00,4.5,360,ok\n",
    );
    let r = read(&p, &ReadOptions::default()).unwrap();
    assert_eq!((r.rows, r.samples.len(), r.missing_rows), (4, 3, 1));
    assert!(r.calendar);
    assert_eq!(r.samples[1].speed_mps, 0.0);
    assert_eq!(r.samples[1].from_deg, 0.0, "a calm has no direction");
    assert_eq!(r.samples[2].from_deg, 0.0, "360 deg is north");
    assert_eq!(r.samples[2].t_s, 3.0 * 3600.0);
    // The missing 12:00 leaves a two-hour spacing: a bridged gap.
    assert_eq!(r.gaps.len(), 1);
    assert!(r.gaps[0].bridged);
    // Local time is the clock written, not UTC.
    let local = record::local_time(r.samples[0].local_s);
    assert_eq!(local.to_string(), "2025-06-01 10:00:00");

    let p = write(
        dir.path(),
        "s.csv",
        "time_s,speed_mps,from_deg\n0,2,10\n600,2.5,20\n1200,3,30\n",
    );
    let r = read(&p, &ReadOptions::default()).unwrap();
    assert!(!r.calendar);
    assert_eq!(r.step_s, 600.0);
    let r = read(
        &p,
        &ReadOptions {
            record_start: Some("2024-12-31T23:55".into()),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(r.calendar);
    assert_eq!(
        record::local_time(r.local_at(600.0)).to_string(),
        "2025-01-01 00:05:00"
    );
}

#[test]
fn csv_reader_names_line_column_and_value_of_every_defect() {
    let dir = tempfile::tempdir().unwrap();
    let head = "time_s,speed_mps,from_deg\n";
    let cases = [
        (
            "0,2,10\n0,3,20\n",
            "line 3: the time repeats the time of line 2",
        ),
        (
            "0,2,10\n60,2,10\n30,3,20\n",
            "line 4: the time is earlier than line 3",
        ),
        (
            "0,2,10\n60,-1,10\n",
            "line 3, column 2 (speed_mps): speed -1 m/s is outside [0, 75] m/s",
        ),
        (
            "0,2,10\n60,80,10\n",
            "line 3, column 2 (speed_mps): speed 80 m/s",
        ),
        (
            "0,2,10\n60,2,361\n",
            "line 3, column 3 (from_deg): direction 361 deg is outside [0, 360] deg",
        ),
        ("0,2,10\n60,2,-5\n", "direction -5 deg"),
        (
            "0,2,10\n60,fast,10\n",
            "line 3, column 2 (speed_mps): \"fast\" is not a number",
        ),
        (
            "0,2,10\n60,2\n",
            "line 3: has 2 fields, the header names column 3 (from_deg)",
        ),
        ("0,2,10\n", "has 1 data rows; a record needs at least two"),
    ];
    for (body, want) in cases {
        let p = write(dir.path(), "bad.csv", &format!("{head}{body}"));
        let e = read(&p, &ReadOptions::default()).unwrap_err().to_string();
        assert!(e.contains("bad.csv") && e.contains(want), "{body:?}: {e}");
    }
    for (text, want) in [
        (
            "when,speed_mps,from_deg\n0,1,1\n1,1,1\n",
            "no `time_s` or `time` column",
        ),
        (
            "time_s,speed,from_deg\n0,1,1\n1,1,1\n",
            "no `speed_mps` column",
        ),
        (
            "time,speed_mps,from_deg\n2025-01-01T00:00,1,1\n2025-01-01T01:00Z,1,1\n",
            "line 3, column 1 (time): \"2025-01-01T01:00Z\" has a UTC offset, unlike the first time",
        ),
        (
            "time,speed_mps,from_deg\n2025-01-01T00:00,1,1\nJanuary 2nd,1,1\n",
            "line 3, column 1 (time): \"January 2nd\" is not an ISO 8601 time",
        ),
    ] {
        let p = write(dir.path(), "bad.csv", text);
        let e = read(&p, &ReadOptions::default()).unwrap_err().to_string();
        assert!(e.contains(want), "{text:?}: {e}");
    }
}

/// An EPW file: the header, then `rows` of (year, month, day, hour,
/// direction, speed).
fn epw(rows: &[(i32, u32, u32, u32, &str, &str)]) -> String {
    let mut s = String::from(
        "LOCATION,Testville,-,XX,synthetic,000000,52.0,5.0,1.0,10.0\n\
         DESIGN CONDITIONS,0\nTYPICAL/EXTREME PERIODS,0\nGROUND TEMPERATURES,0\n\
         HOLIDAYS/DAYLIGHT SAVINGS,No,0,0,0\nCOMMENTS 1,synthetic\nCOMMENTS 2,for tests\n\
         DATA PERIODS,1,1,Data,Sunday, 1/ 1,12/31\n",
    );
    for (y, m, d, h, dir, speed) in rows {
        s += &format!(
            "{y},{m},{d},{h},60,A7A7A7A7*0?9?9?9?9?9?9?9,10.0,5.0,80,101000,0,0,300,0,0,0,0,0,0,0,{dir},{speed},5,5,10.0,77777,9,999999999,0,0.1,0,88,0.0,0.0,0.0\n"
        );
    }
    s
}

#[test]
fn epw_reader_places_typical_year_rows_in_one_year_and_checks_fields() {
    let dir = tempfile::tempdir().unwrap();
    // A typical year: January from 1999, February from 2005.
    let mut rows = Vec::new();
    for (y, m) in [(1999, 1), (2005, 2)] {
        for d in 1..=2 {
            for h in 1..=24 {
                rows.push((y, m, d, h, "270", "3.5"));
            }
        }
    }
    rows[5].5 = "999";
    rows[6].4 = "999";
    rows[7] = (1999, 1, 1, 8, "0", "0.0");
    let p = write(dir.path(), "tmy.epw", &epw(&rows));
    let r = read(&p, &ReadOptions::default()).unwrap();
    assert_eq!(r.format, Format::Epw);
    assert_eq!((r.rows, r.missing_rows), (96, 2));
    let first = record::local_time(r.samples[0].local_s).to_string();
    assert_eq!(first, "2001-01-01 01:00:00", "hour 1 ends at 01:00");
    // 2 January 24:00 is 3 January 00:00; February follows in the same year.
    let feb = r
        .samples
        .iter()
        .find(|s| record::local_time(s.local_s).to_string() == "2001-02-01 01:00:00");
    assert!(feb.is_some());
    assert_eq!(
        r.gaps.iter().filter(|g| !g.bridged).count(),
        1,
        "2 Jan to 1 Feb is excluded"
    );
    // An actual record keeps its years.
    let actual: Vec<_> = (1..=24)
        .map(|h| (2019, 12, 31, h, "90", "2.0"))
        .chain((1..=24).map(|h| (2020, 1, 1, h, "90", "2.0")))
        .collect();
    let r = read(
        &write(dir.path(), "amy.epw", &epw(&actual)),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(
        record::local_time(r.samples[47].local_s).to_string(),
        "2020-01-02 00:00:00"
    );
    assert!(r.gaps.is_empty());

    for (bad, want) in [
        (
            (2001, 13, 1, 1, "270", "3"),
            "field 2 (month): 13 is outside [1, 12]",
        ),
        (
            (2001, 1, 1, 25, "270", "3"),
            "field 4 (hour): 25 is outside [1, 24]",
        ),
        (
            (2001, 1, 1, 3, "400", "3"),
            "column 21 (wind direction): direction 400 deg",
        ),
        (
            (2001, 1, 1, 3, "270", "-2"),
            "column 22 (wind speed): speed -2 m/s",
        ),
        (
            (2001, 1, 1, 3, "270", "x"),
            "field 22 (wind speed): \"x\" is not a number",
        ),
        ((2001, 2, 30, 3, "270", "3"), "2001-02-30 is not a date"),
        (
            (2001, 1, 1, 1, "270", "3"),
            "line 11: the time is earlier than line 10",
        ),
    ] {
        let rows = vec![
            (2001, 1, 1, 1, "270", "3"),
            (2001, 1, 1, 2, "270", "3"),
            bad,
        ];
        let p = write(dir.path(), "bad.epw", &epw(&rows));
        let e = read(&p, &ReadOptions::default()).unwrap_err().to_string();
        assert!(e.contains("bad.epw") && e.contains(want), "{bad:?}: {e}");
    }
    let short = epw(&[]) + "2001,1,1,1,60,A,1,2,3,4,5,6,7,8,9,10,11,12,13,14\n";
    let e = read(
        &write(dir.path(), "short.epw", &short),
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("line 9: has 20 fields"), "{e}");
    let e = read(
        &write(dir.path(), "nohead.epw", "1999,1,1,1\n"),
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("line 1: an EPW file starts with its LOCATION"),
        "{e}"
    );
}

fn measured(window: Window) -> Measured {
    Measured::new(
        bundled_record(),
        10.0,
        100.0,
        Shear::Log { roughness_m: 0.1 },
        window,
        1200.0,
    )
    .unwrap()
}

/// Where `t` lies in the allowed starts, as a fraction of their length.
fn allowed_fraction(m: &Measured, t: f64) -> f64 {
    let k = m.starts.iter().position(|s| s[0] <= t && t < s[1]);
    let k = k.unwrap_or_else(|| panic!("start {t} s is outside the allowed starts"));
    (m.cum[k] + (t - m.starts[k][0])) / m.allowed_s()
}

#[test]
fn start_times_are_uniform_over_the_windows_and_speeds_follow_the_record() {
    let window = Window::parse(Some("4-9"), Some("6-17")).unwrap();
    let m = measured(window);
    let key = philox::key_for_seed(7);
    let n = 4000u32;
    let starts: Vec<f64> = (0..n).map(|id| m.draw_start(key, id).start_s).collect();
    // Uniform over the allowed set: KS against the uniform distribution.
    let mut u: Vec<f64> = starts.iter().map(|&t| allowed_fraction(&m, t)).collect();
    u.sort_by(f64::total_cmp);
    let d = u
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            (x - i as f64 / n as f64)
                .abs()
                .max(((i + 1) as f64 / n as f64 - x).abs())
        })
        .fold(0.0, f64::max);
    assert!(d < 1.628 / (n as f64).sqrt(), "start times: KS {d}");
    // The window is honoured, and every mission lies inside the record and
    // clear of excluded gaps.
    for &t in &starts {
        let local = m.local_time(t);
        use chrono::{Datelike, Timelike};
        assert!(
            (4..=9).contains(&local.month()) && (6..=17).contains(&local.hour()),
            "{local}"
        );
        assert!(t + m.mission_s <= m.record.length_s());
        for g in m.record.gaps.iter().filter(|g| !g.bridged) {
            assert!(
                t + m.mission_s <= g.from_s || t >= g.to_s,
                "start {t} crosses {g:?}"
            );
        }
    }
    // Speeds at the start, the height correction undone, against the
    // record's own speed over the allowed starts.
    let sampled: Vec<f64> = starts
        .iter()
        .map(|&t| {
            let w = m.wind_at(t);
            w[0].hypot(w[1]) / m.factor
        })
        .collect();
    let reference: Vec<f64> = m
        .reference_winds()
        .iter()
        .map(|w| w[0].hypot(w[1]) / m.factor)
        .collect();
    let (na, nb) = (sampled.len(), reference.len());
    let d = ks2(sampled.clone(), reference.clone());
    assert!(
        d < ks2_critical(na, nb),
        "speeds: KS {d} >= {}",
        ks2_critical(na, nb)
    );
    // The reference is the record itself: its mean over the windows.
    let in_window: Vec<f64> = m
        .record
        .samples
        .iter()
        .filter(|s| window.contains(s.local_s))
        .map(|s| s.speed_mps)
        .collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!((mean(&reference) / mean(&in_window) - 1.0).abs() < 0.02);
    // And the window matters: summer nights are calmer than winter afternoons.
    let speeds_in = |months: &str, hours: &str| -> Vec<f64> {
        let m = measured(Window::parse(Some(months), Some(hours)).unwrap());
        (0..n)
            .map(|id| {
                let w = m.wind_at(m.draw_start(key, id).start_s);
                w[0].hypot(w[1]) / m.factor
            })
            .collect()
    };
    let (nights, afternoons) = (speeds_in("6-8", "0-4"), speeds_in("12-2", "12-16"));
    assert!(
        mean(&nights) < 0.7 * mean(&afternoons),
        "{} vs {}",
        mean(&nights),
        mean(&afternoons)
    );
    assert!(ks2(nights, afternoons) > ks2_critical(na, na));
}

#[test]
fn gaps_are_bridged_or_excluded_as_configured() {
    let r = bundled_record();
    // The bundled record: 24 single missing hours and a two-hour hole
    // (bridged), a three-day outage (excluded).
    assert_eq!(r.missing_rows, 24);
    assert_eq!(r.gaps.iter().filter(|g| g.bridged).count(), 25);
    let excluded: Vec<_> = r.gaps.iter().filter(|g| !g.bridged).collect();
    assert_eq!(excluded.len(), 1);
    assert_eq!(excluded[0].to_s - excluded[0].from_s, 73.0 * 3600.0);
    // With a shorter bridge the single hours are excluded too.
    let p = crate::root().join("scenarios/climates/synthetic-farm-2025.csv");
    let strict = read(
        &p,
        &ReadOptions {
            bridge_gap_s: Some(3600.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(strict.gaps.iter().filter(|g| !g.bridged).count(), 26);
    assert_eq!(strict.spans().len(), 27);
    // A window no mission fits is an error naming the file and the window.
    let tiny = Measured::new(
        r,
        10.0,
        100.0,
        Shear::Power { exponent: 0.14 },
        Window::default(),
        400.0 * 86_400.0,
    );
    let e = tiny.unwrap_err();
    assert!(
        e.contains("no start time") && e.contains("synthetic-farm-2025.csv"),
        "{e}"
    );
}

#[test]
fn fit_recovers_a_synthetic_weibull_and_sector_record() {
    let (k, c, calm) = (2.2, 6.0, 0.05);
    let weights = [1.0, 2.0, 4.0, 2.0, 1.0, 0.5, 0.5, 1.0, 6.0, 8.0, 3.0, 1.0];
    let total: f64 = weights.iter().sum();
    let key = philox::key_for_seed(2024);
    let n = 17_520u32;
    let mut text = String::from("time_s,speed_mps,from_deg\n");
    for i in 0..n {
        let r = philox::draw(key, i, 40, 0);
        let u = philox::uniform_open0(r[0]);
        let (speed, from) = if philox::uniform01(r[1]) < calm {
            (0.0, 0.0)
        } else {
            let s = c * (-u.ln()).powf(1.0 / k);
            let mut x = philox::uniform01(r[2]) * total;
            let mut sector = 0;
            while x >= weights[sector] {
                x -= weights[sector];
                sector += 1;
            }
            let from =
                (30.0 * sector as f64 + 30.0 * (philox::uniform01(r[3]) - 0.5)).rem_euclid(360.0);
            (s.max(0.6), from)
        };
        text += &format!("{},{speed},{from}\n", i as f64 * 3600.0);
    }
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "weibull.csv", &text);
    let r = read(&p, &ReadOptions::default()).unwrap();
    let f = fit(
        &r,
        &Window::default(),
        0.5,
        10.0,
        100.0,
        Shear::Log { roughness_m: 0.03 },
    )
    .unwrap();
    assert!((f.k - k).abs() < 3.0 * f.k_se, "k = {} +- {}", f.k, f.k_se);
    assert!((f.c - c).abs() < 3.0 * f.c_se, "c = {} +- {}", f.c, f.c_se);
    let sd = (calm * (1.0 - calm) / n as f64).sqrt();
    assert!(
        (f.calm_frac - calm).abs() < 3.0 * sd,
        "calm {}",
        f.calm_frac
    );
    let windy = n as f64 * (1.0 - f.calm_frac);
    for (s, w) in f.sectors.iter().zip(weights) {
        let p = w / total;
        let sd = (p * (1.0 - p) / windy).sqrt();
        assert!(
            (s.freq - p).abs() < 3.5 * sd,
            "sector {}: {} vs {p}",
            s.from_deg,
            s.freq
        );
        // Speed and direction are independent: every sector's Weibull is the whole's.
        if let (Some(ks), true) = (s.k, s.n > 500) {
            assert!(
                (ks - k).abs() < 4.0 * 0.78 * k / (s.n as f64).sqrt(),
                "sector {} k {ks}",
                s.from_deg
            );
        }
    }
    assert_eq!(sector_of(359.0), 0);
    assert_eq!(sector_of(15.0), 1);
    // The block at 100 m parses as a climate with the fitted values.
    let block = f.toml("wind");
    let run = scenario::from_str(
        &format!("{}\n{block}", crate::SMALL),
        "fitted.toml",
        Path::new("."),
        &Overrides::default(),
    )
    .unwrap();
    match run.plan.climate.speed {
        MeanSpeed::Weibull {
            k: kk,
            c_mps,
            calm_frac,
            ..
        } => {
            assert!((kk - f.k).abs() < 1e-3);
            assert!((c_mps / (f.c * f.height_factor) - 1.0).abs() < 1e-3);
            assert!((calm_frac - f.calm_frac).abs() < 1e-3);
        }
        ref other => panic!("{other:?}"),
    }
}

fn climate_of(wind: &str) -> skysail::error::Result<skysail::scenario::Run> {
    scenario::from_str(
        &format!("{}\n{wind}", crate::SMALL),
        "iec.toml",
        &crate::root().join("scenarios"),
        &Overrides::default(),
    )
}

#[test]
fn iec_classes_and_categories_have_the_standard_values() {
    let gamma_1_5 = 0.886_226_925_452_758;
    for (class, v_ref) in [("I", 50.0), ("II", 42.5), ("III", 37.5)] {
        for (cat, i_ref) in [("A+", 0.18), ("A", 0.16), ("B", 0.14), ("C", 0.12)] {
            let run = climate_of(&format!(
                "[wind]\nclass = \"{class}\"\n[wind.turbulence]\nmodel = \"dryden\"\niec_category = \"{cat}\"\n"
            ))
            .unwrap();
            let c = &run.plan.climate;
            let MeanSpeed::Weibull { k, c_mps, .. } = c.speed else {
                panic!()
            };
            assert_eq!(k, 2.0, "Rayleigh");
            assert!(
                (c_mps * gamma_1_5 - 0.2 * v_ref).abs() < 1e-9,
                "{class}: mean {}",
                c_mps * gamma_1_5
            );
            let tw = c.trajectory(run.plan.key(), 3, 0.05, 100.0, &run.plan.uncertainty);
            let sigma = i_ref * (0.75 * tw.mean_speed_mps + 5.6);
            assert!((tw.turb_u_sigma - sigma).abs() < 1e-12, "{class}-{cat}");
        }
    }
    // From a hub height of 80 m to the 100 m flown, by the log law.
    let run = climate_of("[wind]\nclass = \"II\"\nheight_m = 80.0\nroughness_m = 0.05\n").unwrap();
    let MeanSpeed::Weibull { c_mps, .. } = run.plan.climate.speed else {
        panic!()
    };
    let f = (100.0f64 / 0.05).ln() / (80.0f64 / 0.05).ln();
    assert!((c_mps * gamma_1_5 - 8.5 * f).abs() < 1e-9);
    for (wind, want) in [
        ("[wind]\nclass = \"IV\"\n", "`wind.class` = \"IV\" is invalid: must be \"I\", \"II\" or \"III\""),
        ("[wind]\nclass = \"I\"\n[wind.speed]\ndistribution = \"fixed\"\nspeed_mps = 3.0\n", "give one of class or [wind.speed]"),
        ("[wind.turbulence]\nmodel = \"dryden\"\niec_category = \"D\"\n", "must be \"A+\", \"A\", \"B\" or \"C\""),
        ("[wind]\nheight_m = 10.0\n", "heights and shear apply to a wind class or a measured record"),
        ("[wind]\nmonths = \"4-9\"\n", "only a measured climate"),
        ("[wind]\nsource = \"measured\"\n", "`wind.file` = missing"),
        ("[wind]\nsource = \"forecast\"\n", "must be \"parametric\" or \"measured\""),
        ("[wind]\nsource = \"measured\"\nfile = \"climates/synthetic-farm-2025.csv\"\nmonths = \"4-13\"\n", "`wind.months` = \"4-13\" is invalid"),
        ("[wind]\nsource = \"measured\"\nfile = \"climates/synthetic-farm-2025.csv\"\n[wind.speed]\ndistribution = \"fixed\"\nspeed_mps = 3.0\n", "takes its speed and direction from the record"),
        ("[wind]\nsource = \"measured\"\nfile = \"climates/nothing.csv\"\n", "nothing.csv"),
        ("[wind]\nsource = \"measured\"\nfile = \"climates/synthetic-farm-2025.csv\"\nroughness_m = 0.1\nshear_exponent = 0.14\n", "give one: roughness_m for the log law"),
    ] {
        let e = climate_of(wind).unwrap_err().to_string();
        assert!(e.contains("iec.toml") && e.contains(want), "{wind:?}: {e}");
    }
    // The old name of the category field still reads.
    assert!(climate_of("[wind.turbulence]\nmodel = \"dryden\"\niec_class = \"B\"\n").is_ok());
}

/// A short measured run (a 300 s mission) in the bundled record.
fn measured_run(trajectories: u32) -> skysail::scenario::Run {
    let text = crate::SMALL.replace(
        "trajectories = 64\nseed = 11",
        &format!("trajectories = {trajectories}\nseed = 5"),
    ) + "[wind]\nsource = \"measured\"\nfile = \"climates/synthetic-farm-2025.csv\"\nmonths = \"4-9\"\nhours = \"6-17\"\n";
    scenario::from_str(
        &text,
        "measured.toml",
        &crate::root().join("scenarios"),
        &Overrides::default(),
    )
    .unwrap()
}

#[test]
fn draws_do_not_depend_on_threads_shards_or_backend() {
    let run = measured_run(40);
    let cpu = |threads: usize, plan: &skysail::model::Plan| {
        CpuEngine {
            threads: Some(threads),
            chunk: 3,
            precision: Precision::F32,
            ..Default::default()
        }
        .run(plan, 3, &|_| {})
        .unwrap()
    };
    let a = cpu(1, &run.plan);
    let b = cpu(2, &run.plan);
    assert_eq!(a.results, b.results);
    let starts = |o: &RunOutput| {
        o.results
            .iter()
            .map(|r| r.start.unwrap().start_s)
            .collect::<Vec<_>>()
    };
    // A shard of the first 15 trajectories draws the same starts.
    let shard = measured_run(15);
    assert_eq!(starts(&cpu(2, &shard.plan)), starts(&a)[..15].to_vec());
    let Ok(g) = GpuEngine::open(Want::Any) else {
        assert!(
            std::env::var("SKYSAIL_REQUIRE_GPU").as_deref() != Ok("1"),
            "no GPU adapter"
        );
        eprintln!("SKIPPED: the GPU half (no adapter)");
        return;
    };
    let gr = g.run(&run.plan, 3, &|_| {}).unwrap();
    assert_eq!(starts(&gr), starts(&a));
    for (r, s) in gr.results.iter().zip(&a.results) {
        assert_eq!(r.start, s.start);
        assert_eq!(r.mean_wind_speed_mps, s.mean_wind_speed_mps);
    }
    // The same wind along each traced trajectory, step by step, while both fly.
    for ((ic, tc), (ig, tg)) in a.traces.iter().zip(&gr.traces) {
        assert_eq!(ic, ig);
        let n = tc.len().min(tg.len());
        assert!(n > 200, "trace {ic}: {n} rows");
        let worst = tc[..n]
            .iter()
            .zip(&tg[..n])
            .map(|(x, y)| {
                (x.wind_x_mps - y.wind_x_mps)
                    .abs()
                    .max((x.wind_y_mps - y.wind_y_mps).abs())
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "trace {ic}: wind differs by {worst} m/s");
    }
}
