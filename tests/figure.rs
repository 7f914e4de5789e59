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
