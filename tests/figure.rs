//! `actinet figure` end to end at the smoke scale (two runs of 0.6 s in a piston of
//! R = 0.12 µm, about 10–30 s on the project's 2-core machine): the sweep runs into
//! DIR/stress/, each run is analysed, and fig2.png/.svg/.csv are written with one CSV row per
//! run, values that agree with each run's analysis.json, and a drawn plot; a second call
//! resumes (no run redone) and writes the same CSV bytes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_actinet");

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let p = std::env::temp_dir().join(format!("actinet-figure-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn actinet(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the binary runs")
}

fn rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

#[test]
fn fig2_at_smoke_scale_writes_png_svg_and_one_csv_row_per_run_and_resumes() {
    let dir = TempDir::new("fig2");
    let out = dir.0.to_str().unwrap();
    let args = [
        "figure", "fig2", "--out", out, "--scale", "smoke", "--jobs", "2",
    ];
    let o = actinet(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");

    // the sweep went through the sweep machinery: plan, runs, manifest
    let manifest = rows(&dir.0.join("stress/manifest.csv"));
    let header = &manifest[0];
    let stress_col = header.iter().position(|h| h == "lid.stress").unwrap();
    let runs: Vec<&Vec<String>> = manifest[1..].iter().collect();
    assert_eq!(runs.len(), 2, "the smoke stress study has 2 runs");
    assert!(runs.iter().all(|r| r[2] == "completed"), "{manifest:?}");

    // the CSV: the documented columns, one row per run, in manifest order
    let csv = rows(&dir.0.join("fig2.csv"));
    assert_eq!(
        csv[0],
        [
            "run",
            "seed",
            "replicate",
            "stress",
            "status",
            "v_s",
            "rho_s",
            "flux",
            "height_exponent",
            "drag_ratio"
        ]
    );
    assert_eq!(csv.len() - 1, runs.len(), "one row per run");
    for (row, m) in csv[1..].iter().zip(&runs) {
        assert_eq!((&row[0], &row[1]), (&m[0], &m[1]), "run name and seed");
        assert_eq!(row[3], m[stress_col], "stress");
        assert_eq!(row[4], "completed");
        // the points are each run's own analysis (analysis.json written beside it)
        let a: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(
                dir.0
                    .join("stress/runs")
                    .join(&row[0])
                    .join("analysis.json"),
            )
            .unwrap(),
        )
        .unwrap();
        let v_s: f64 = row[5].parse().unwrap();
        let rho_s: f64 = row[6].parse().unwrap();
        assert_eq!(v_s, a["v_s"].as_f64().unwrap());
        assert_eq!(rho_s, a["rho_s"].as_f64().unwrap());
        let flux: f64 = row[7].parse().unwrap();
        assert!(
            (flux - v_s * rho_s).abs() <= 1e-12 * flux.abs(),
            "flux = v_s·ρ_s"
        );
        assert!(rho_s > 0.0, "a network has a positive density");
    }

    // the plot is drawn: a PNG of the figure's size with more than a blank page's bytes, an
    // SVG with the axis labels, the legend, the caption's scale and one marker per run per
    // scatter panel (C and D)
    let png = std::fs::read(dir.0.join("fig2.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let (w, h) = (
        u32::from_be_bytes(png[16..20].try_into().unwrap()),
        u32::from_be_bytes(png[20..24].try_into().unwrap()),
    );
    assert!(w >= 1600 && h >= 1200, "2×2 panels: {w}×{h}");
    // a blank 1800×1400 PNG compresses to a few kB; lines, text and points take far more
    assert!(png.len() > 40_000, "PNG of {} bytes looks empty", png.len());
    let svg = std::fs::read_to_string(dir.0.join("fig2.svg")).unwrap();
    for text in [
        "height h (µm)",
        "density ρ (µm⁻²)",
        "applied stress σ₀ (Pa)",
        "stationary velocity",
        "σ₀ = 20 Pa",
        "smoke scale: R = 0.12 µm",
        "master seed 2026: 2 of 2 runs analysed",
    ] {
        assert!(svg.contains(text), "{text:?} not in the SVG");
    }
    assert!(
        svg.matches("<circle").count() >= 2 * runs.len(),
        "one marker per run in panels C and D"
    );
    assert!(svg.matches("<polyline").count() >= 4, "h(t) and ρ(t) lines");

    // a second call resumes: nothing is run again and the CSV is the same bytes
    let before = std::fs::read(dir.0.join("fig2.csv")).unwrap();
    let o = actinet(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("2 completed (2 already done)"), "{err}");
    assert_eq!(std::fs::read(dir.0.join("fig2.csv")).unwrap(), before);
}

#[test]
fn an_unknown_figure_or_scale_is_an_error_naming_the_choices() {
    let dir = TempDir::new("bad");
    let out = dir.0.to_str().unwrap();
    let o = actinet(&["figure", "fig9", "--out", out]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("\"fig9\"") && err.contains("fig2, fig3, fig4"),
        "{err}"
    );
    let o = actinet(&["figure", "fig2", "--out", out, "--scale", "huge"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("huge") && err.contains("quick"), "{err}");
    assert!(
        !dir.0.join("stress").exists(),
        "nothing is written before the arguments are checked"
    );
}

/// Columns of a figure CSV by name.
fn col(csv: &[Vec<String>], name: &str) -> usize {
    csv[0]
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name:?} in {:?}", csv[0]))
}

/// (time, lid_stress) of a run's timeseries.csv.
fn lid_stress(run: &Path) -> Vec<(f64, f64)> {
    let ts = rows(&run.join("timeseries.csv"));
    let (t, s) = (col(&ts, "time"), col(&ts, "lid_stress"));
    ts[1..]
        .iter()
        .map(|r| (r[t].parse().unwrap(), r[s].parse().unwrap()))
        .collect()
}

/// S1–S4 at the smoke scale (8 runs of 0.6 s at R = 0.12 µm, about 20–40 s on the project's
/// 2-core machine): S1 and S2 share the confinement study (S2 runs nothing new), every figure
/// writes PNG, SVG and a CSV with one row per grid value, whose window statistics are those
/// of the runs' own time series; the lid never sinks below its initial height, rises further
/// under the lower stress, and the grid values give different curves.
#[test]
fn s1_to_s4_at_smoke_scale_cover_their_grids_and_s2_reuses_s1s_runs() {
    let dir = TempDir::new("s1s4");
    let out = dir.0.to_str().unwrap();
    let run = |name: &str| {
        let o = actinet(&[
            "figure", name, "--out", out, "--scale", "smoke", "--jobs", "2",
        ]);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{name}: {err}");
        err
    };
    for name in ["s1", "s2", "s3", "s4"] {
        let err = run(name);
        if name == "s2" {
            assert!(err.contains("4 completed (4 already done)"), "{err}");
        }
        let png = std::fs::read(dir.0.join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert!(png.len() > 30_000, "{name}.png of {} bytes", png.len());
        let svg = std::fs::read_to_string(dir.0.join(format!("{name}.svg"))).unwrap();
        for text in [
            "time t (s)",
            "smoke scale: R = 0.12 µm, T = 0.6 s",
            "master seed 2026",
        ] {
            assert!(svg.contains(text), "{text:?} not in {name}.svg");
        }
    }

    // the grid of each figure, one CSV row per value, each with its own run
    let expect: [(&str, &str, &[&str]); 4] = [
        ("s1", "confine_stiffness", &["250", "4000"]),
        ("s2", "confine_stiffness", &["250", "250", "4000", "4000"]),
        ("s3", "steric_stiffness", &["1250", "20000"]),
        ("s4", "attenuation", &["0.25", "1"]),
    ];
    let study = |name| match name {
        "s1" | "s2" => "confinement",
        "s3" => "steric",
        _ => "attenuation",
    };
    for (name, key, values) in expect {
        let csv = rows(&dir.0.join(format!("{name}.csv")));
        let k = col(&csv, key);
        let mut got: Vec<&str> = csv[1..].iter().map(|r| r[k].as_str()).collect();
        got.sort_by(|a, b| a.parse::<f64>().unwrap().total_cmp(&b.parse().unwrap()));
        assert_eq!(got, values, "{name}: one row per grid point");
        let (status, end, h) = (
            col(&csv, "status"),
            col(&csv, "end_time"),
            col(&csv, "final_height"),
        );
        let (mean, sd) = (col(&csv, "sigma_top_mean"), col(&csv, "sigma_top_sd"));
        let mut means = Vec::new();
        for r in &csv[1..] {
            assert_eq!(r[status], "completed", "{name}: {r:?}");
            assert_eq!(r[end], "0.6", "a completed run ends at T");
            // the lid law never lets the lid sink below its initial height 0.1 µm
            assert!(r[h].parse::<f64>().unwrap() >= 0.1 - 1e-12, "{name}: {r:?}");
            // σ_top's window mean and sd are those of the run's own samples in [0.4, 0.6] s
            let s: Vec<f64> = lid_stress(&dir.0.join(study(name)).join("runs").join(&r[0]))
                .into_iter()
                .filter(|(t, _)| (0.4..=0.6).contains(t))
                .map(|p| p.1)
                .collect();
            let m = s.iter().sum::<f64>() / s.len() as f64;
            let v = s.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / s.len() as f64;
            let (gm, gs): (f64, f64) = (r[mean].parse().unwrap(), r[sd].parse().unwrap());
            assert!(
                (gm - m).abs() <= 1e-9 * m.abs().max(1.0),
                "{name}: {gm} vs {m}"
            );
            assert!((gs - v.sqrt()).abs() <= 1e-9 * gs.max(1.0), "{name}: {gs}");
            assert!(gm > 0.0, "{name}: the network presses on the lid: {r:?}");
            means.push(gm);
        }
        // different grid values, different runs: the lid stress differs
        means.sort_by(f64::total_cmp);
        means.dedup();
        assert_eq!(means.len(), csv.len() - 1, "{name}: {means:?}");
    }

    // S2: at each K_confine the lid ends higher under 63.66 Pa than under 636.6 Pa
    let csv = rows(&dir.0.join("s2.csv"));
    let (k, s, h) = (
        col(&csv, "confine_stiffness"),
        col(&csv, "stress"),
        col(&csv, "final_height"),
    );
    for kc in ["250", "4000"] {
        let at = |s0: &str| -> f64 {
            csv[1..].iter().find(|r| r[k] == kc && r[s] == s0).unwrap()[h]
                .parse()
                .unwrap()
        };
        assert!(at("63.66") > at("636.6"), "K_confine = {kc}");
    }
    let svg = std::fs::read_to_string(dir.0.join("s1.svg")).unwrap();
    assert!(svg.contains("target σ₀ = 637 Pa") && svg.contains("K_confine = 4000 pN/µm"));
}
