//! Reports: well-formed figures and page, numbers equal to summary.json,
//! expected series, and re-rendering that reproduces the same files.

use crate::{skysail, SMALL};
use std::path::Path;

fn run_small(dir: &Path) -> std::path::PathBuf {
    let scenario = dir.join("small.toml");
    std::fs::write(&scenario, SMALL).unwrap();
    let out = dir.join("run");
    let ok = skysail()
        .args([
            "run",
            scenario.to_str().unwrap(),
            "--quiet",
            "--backend",
            "cpu",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    crate::assert_success(&ok);
    out
}

fn svgs(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .collect();
    v.sort();
    v
}

#[test]
fn figures_and_page_are_well_formed_and_agree_with_the_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_small(tmp.path());
    let figures = svgs(&out);
    let names: Vec<String> = figures
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for want in [
        "tracks.svg",
        "energy.svg",
        "cross_track.svg",
        "tradeoff.svg",
        "corridor.svg",
        "wind_rose.svg",
        "wind_speed.svg",
        "convergence.svg",
        "envelope.svg",
        "outcomes.svg",
        "energy_wind.svg",
        "trace_median.svg",
    ] {
        assert!(
            names.iter().any(|n| n == want),
            "{want} missing from {names:?}"
        );
    }
    for f in &figures {
        let text = std::fs::read_to_string(f).unwrap();
        let doc =
            roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        assert!(
            doc.descendants().any(|n| n.has_tag_name("text")),
            "{} has no text",
            f.display()
        );
    }
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let page = roxmltree::Document::parse_with_options(&html, options)
        .unwrap_or_else(|e| panic!("index.html: {e}"));
    assert!(
        !html.contains("http://") || html.matches("http://").count() == 1,
        "only the XHTML namespace may name a URL"
    );
    assert!(!html.contains("<script"));
    let by_id = |id: &str| {
        page.descendants()
            .find(|n| n.attribute("id") == Some(id))
            .unwrap_or_else(|| panic!("no #{id}"))
    };
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for (set, prefix) in [("metrics", "m"), ("metrics_flown", "f")] {
        for (key, metric) in summary[set].as_object().unwrap() {
            if key == "over" || key == "n" {
                continue;
            }
            for field in ["mean", "p50", "p90", "p95", "p99", "min", "max"] {
                let cell = by_id(&format!("{prefix}-{key}-{field}"));
                let shown: f64 = cell.attribute("data-value").unwrap().parse().unwrap();
                assert_eq!(shown, metric[field].as_f64().unwrap(), "{key}.{field}");
            }
            for field in ["mean_ci95", "p50_ci95"] {
                let ci = by_id(&format!("{prefix}-{key}-{field}"));
                for (k, attr) in ["data-lo", "data-hi"].iter().enumerate() {
                    assert_eq!(
                        ci.attribute(*attr).unwrap().parse::<f64>().unwrap(),
                        metric[field][k].as_f64().unwrap(),
                        "{set}.{key}.{field}"
                    );
                }
            }
        }
    }
    for o in ["completed", "timed_out", "blown_off", "numerical"] {
        assert_eq!(
            by_id(&format!("count-{o}"))
                .text()
                .unwrap()
                .parse::<u64>()
                .unwrap(),
            summary["outcomes"][o].as_u64().unwrap()
        );
    }
    assert_eq!(
        by_id("count-trajectories")
            .text()
            .unwrap()
            .parse::<u64>()
            .unwrap(),
        summary["trajectories"].as_u64().unwrap()
    );
    assert!(by_id("scenario")
        .text()
        .unwrap()
        .contains("kind = \"waypoints\""));
    for f in skysail::report::figures::FIGURES {
        let shown = (f.shown)(&skysail::report::data::RunData::load(&out).unwrap());
        assert_eq!(
            html.contains(&format!("src=\"{}\"", f.file)),
            shown,
            "page and registry disagree on {}",
            f.file
        );
        assert_eq!(out.join(f.file).exists(), shown, "{}", f.file);
    }

    // The track overview draws one polyline per sampled completed track
    // (plus its legend entry), in the completed colour.
    let tracks = std::fs::read_to_string(out.join("tracks.csv")).unwrap();
    let mut ids: Vec<&str> = tracks
        .lines()
        .skip(1)
        .filter(|l| l.contains(",completed,"))
        .map(|l| l.split(',').next().unwrap())
        .collect();
    ids.dedup();
    let svg = std::fs::read_to_string(out.join("tracks_overview.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let blue = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some("#1F77B4"))
        .count();
    assert!(!ids.is_empty());
    assert_eq!(blue, ids.len() + 1, "completed tracks drawn");
    let energy = std::fs::read_to_string(out.join("energy.svg")).unwrap();
    for marker in ["P50", "P95", "P99", "probability of exceeding"] {
        assert!(energy.contains(marker), "energy.svg lacks {marker}");
    }
}

#[test]
fn report_re_renders_the_same_files() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_small(tmp.path());
    let before: Vec<(std::path::PathBuf, Vec<u8>)> = svgs(&out)
        .into_iter()
        .chain([out.join("index.html")])
        .map(|p| (p.clone(), std::fs::read(&p).unwrap()))
        .collect();
    for (p, _) in &before {
        std::fs::remove_file(p).unwrap();
    }
    let ok = skysail().arg("report").arg(&out).output().unwrap();
    crate::assert_success(&ok);
    for (p, bytes) in before {
        assert_eq!(
            std::fs::read(&p).unwrap(),
            bytes,
            "{} differs after re-rendering",
            p.display()
        );
    }
}

#[test]
fn report_on_a_broken_run_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_small(tmp.path());
    std::fs::write(out.join("summary.json"), "{\"scenario\": 3}").unwrap();
    let bad = skysail().arg("report").arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        err.contains("summary.json") && !err.contains("panicked"),
        "{err}"
    );
    std::fs::create_dir_all(tmp.path().join("b")).unwrap();
    let out = run_small(&tmp.path().join("b"));
    std::fs::remove_file(out.join("trajectories.csv")).unwrap();
    let bad = skysail().arg("report").arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2));
    assert!(err.contains("trajectories.csv"), "{err}");
}

#[test]
fn table_plot_is_valid_svg() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("table.svg");
    let ok = skysail()
        .args(["table", "plot", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    crate::assert_success(&ok);
    let text = std::fs::read_to_string(&out).unwrap();
    roxmltree::Document::parse(&text).unwrap();
    assert!(text.contains("M_P, yaw moment"));
}

#[test]
fn figures_do_not_grow_with_the_trajectory_count() {
    // The small run's files with a million synthetic trajectories in place
    // of its own: every figure must stay near its small-run size.
    use skysail::model::flight::{FlightResult, Outcome};
    use skysail::report::data::RunData;
    use skysail::report::figures;
    let tmp = tempfile::tempdir().unwrap();
    let out = run_small(tmp.path());
    let mut d = RunData::load(&out).unwrap();
    let n = 1_000_000u32;
    d.results = (0..n)
        .map(|i| {
            let u = (i as f64 * 0.618_033_988_75).fract();
            let v = (i as f64 * 0.414_213_562_37).fract();
            FlightResult {
                id: i,
                outcome: if u < 0.8 {
                    Outcome::Completed
                } else if v < 0.5 {
                    Outcome::TimedOut
                } else {
                    Outcome::BlownOff
                },
                energy_j: 1e4 * (1.0 + 50.0 * v * v),
                rms_cross_track_m: 0.5 + 20.0 * u * v,
                max_cross_track_m: 2.0 + 60.0 * u * v,
                time_in_corridor_frac: 1.0 - 0.2 * u * v,
                progress_frac: if u < 0.8 { 1.0 } else { v },
                mean_wind_speed_mps: 12.0 * u,
                mean_wind_from_deg: 360.0 * v,
                ..Default::default()
            }
        })
        .collect();
    d.summary.trajectories = n;
    let all: Vec<(&str, String)> = figures::FIGURES
        .iter()
        .filter(|f| (f.shown)(&d))
        .map(|f| (f.file, (f.draw)(&d).unwrap()))
        .collect();
    assert!(all.len() >= 12, "{} figures drawn", all.len());
    for (name, svg) in all {
        assert!(
            svg.len() < 1_000_000,
            "{name} is {} bytes at 1e6 trajectories",
            svg.len()
        );
    }
}
