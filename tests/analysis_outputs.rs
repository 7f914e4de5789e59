//! The analysis and output commands through the built binary: `actinet analyze` on a
//! synthetic run with known answers (and its error on a run shorter than its window),
//! `overview.png` after every run and `actinet plot`, `actinet export --vtk` read back by the
//! official VTK reader (Python `vtk` package: opt-in, run when `ACTINET_PYTHON` names a
//! python that has it, as `.ci/run` does), and `layers.csv` checked against the positions and
//! the total polymer length.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_actinet");

fn temp(tag: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("analysis-{tag}"));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

fn actinet(args: &[&str]) -> std::process::Output {
    Command::new(BIN).args(args).output().expect("runs actinet")
}

fn assert_ok(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn piston_toml() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/piston.toml")
        .display()
        .to_string()
}

/// Runs the reference scene for `duration` with positions and layers of slice height `dz`.
fn run_with_layers(tag: &str, duration: &str, dz: &str) -> PathBuf {
    let dir = temp(tag);
    let out = actinet(&[
        "run",
        &piston_toml(),
        "--out",
        dir.to_str().unwrap(),
        "--force",
        "--quiet",
        "--set",
        &format!("run.duration={duration}"),
        "--set",
        "output.positions=true",
        "--set",
        "output.layers=true",
        "--set",
        &format!("output.slice_height={dz}"),
    ]);
    assert_ok(&out);
    dir
}

/// The reference scene for 0.05 s (100 steps, 6 samples), slices of 0.05 µm.
fn small_run() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| run_with_layers("run", "0.05", "0.05"))
}

/// header + rows of a CSV file of numbers.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

/// A run folder whose timeseries.csv is h = 0.3·t^0.78 (µm), ρ = 40·t^0.2 (µm⁻²) and
/// Γ = 2t (pN·s/µm), sampled every 0.01 s to `duration`, under σ0 = 100 Pa, R = 0.5 µm.
fn synthetic(tag: &str, duration: f64) -> PathBuf {
    let dir = temp(tag);
    std::fs::write(
        dir.join("scene.toml"),
        "[run]\nseed = 4\n[piston]\nradius = 0.5\n[lid]\nstress = 100.0\n",
    )
    .unwrap();
    let mut s = String::from(
        "time,height,filaments,polymer_length,mean_length,density,lid_stress,bottom_stress,\
         drag,nucleators_free,nucleators_bound,nucleators_branched\n",
    );
    let n = (duration / 0.01).round() as usize;
    for i in 0..=n {
        let t = i as f64 * 0.01;
        let h = 0.3 * t.powf(0.78);
        let rho = 40.0 * t.powf(0.2);
        s.push_str(&format!(
            "{t},{h},5,1,0.2,{rho},100,100,{},0,0,0\n",
            2.0 * t
        ));
    }
    std::fs::write(dir.join("timeseries.csv"), s).unwrap();
    dir
}

#[test]
fn analyze_recovers_the_known_answers_of_a_synthetic_run() {
    let dir = synthetic("syn", 8.0);
    let out = actinet(&["analyze", dir.to_str().unwrap()]);
    assert_ok(&out);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("v_s (µm/s)") && table.contains("height exponent"),
        "{table}"
    );
    let a: serde_json::Value = read_json(&dir.join("analysis.json"));
    let f = |k: &str| a[k].as_f64().unwrap_or_else(|| panic!("{k} in {a}"));
    // v = 0.234·t^−0.22; its mean over the samples of [5, 7] s (the SG derivative of this
    // smooth curve is exact to ~1e-7 there)
    let samples: Vec<f64> = (500..=700)
        .map(|i| 0.234 * (i as f64 * 0.01).powf(-0.22))
        .collect();
    let v_s = samples.iter().sum::<f64>() / samples.len() as f64;
    assert!(
        (f("v_s") - v_s).abs() < 1e-6 * v_s,
        "v_s {} vs {v_s}",
        f("v_s")
    );
    // ρ_s: mean of 40·t^0.2 over the samples of the last second [7, 8] s
    let rs: Vec<f64> = (700..=800)
        .map(|i| 40.0 * (i as f64 * 0.01).powf(0.2))
        .collect();
    let rho_s = rs.iter().sum::<f64>() / rs.len() as f64;
    assert!((f("rho_s") - rho_s).abs() < 1e-9 * rho_s);
    // noiseless power laws: exact exponents and prefactors, degenerate intervals
    assert!((f("height_exponent") - 0.78).abs() < 1e-9);
    assert!((f("height_prefactor") - 0.3).abs() < 1e-9);
    let ci = a["height_exponent_ci"].as_array().unwrap();
    assert!(ci[0].as_f64().unwrap() <= 0.78 + 1e-9 && ci[1].as_f64().unwrap() >= 0.78 - 1e-9);
    assert!((a["density_fit"]["exponent"].as_f64().unwrap() - 0.2).abs() < 1e-9);
    assert_eq!(a["fit_window"][0].as_f64(), Some(1.0));
    // drag stress σ_d = Γ·v/S over [5, 7] s, against σ0 = 100 Pa
    let s = std::f64::consts::PI * 0.25;
    let sd: Vec<f64> = (500..=700)
        .map(|i| {
            let t = i as f64 * 0.01;
            2.0 * t * 0.234 * t.powf(-0.22) / s
        })
        .collect();
    let sd_mean = sd.iter().sum::<f64>() / sd.len() as f64;
    let ratio = a["drag_stress"]["ratio_mean_in_window"].as_f64().unwrap();
    assert!((ratio - sd_mean / 100.0).abs() < 1e-6 * ratio);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn analyze_of_a_run_shorter_than_its_window_is_an_error_naming_the_option() {
    let dir = synthetic("short", 3.0);
    let out = actinet(&["analyze", dir.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--window-start/--window-end") && err.contains("t = 3"),
        "{err}"
    );
    assert!(
        !dir.join("analysis.json").exists(),
        "no analysis written on error"
    );
    // with a window inside the run it works
    let out = actinet(&[
        "analyze",
        dir.to_str().unwrap(),
        "--window-start",
        "1",
        "--window-end",
        "2",
        "--fit-start",
        "0.5",
    ]);
    assert_ok(&out);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn every_run_draws_overview_png_and_plot_redraws_it() {
    let dir = small_run();
    let png = dir.join("overview.png");
    let bytes = std::fs::read(&png).expect("overview.png written by actinet run");
    assert_eq!(&bytes[1..4], b"PNG");
    std::fs::remove_file(&png).unwrap();
    let out = actinet(&["plot", dir.to_str().unwrap(), "--svg"]);
    assert_ok(&out);
    assert!(png.is_file());
    let svg = std::fs::read_to_string(dir.join("overview.svg")).unwrap();
    // the footer names the version as text, not as a quoted TOML string
    let version = format!("actinet {}", env!("CARGO_PKG_VERSION"));
    assert!(svg.contains(&version), "footer lacks {version:?}");
    assert!(
        !svg.contains("actinet &quot;") && !svg.contains("actinet \""),
        "the footer quotes the version"
    );
    for label in [
        "time t (s)",
        "height h (µm)",
        "density ρ (µm⁻²)",
        "lid stress σ_top (Pa)",
    ] {
        assert!(
            svg.contains(label),
            "overview lacks the axis label {label:?}"
        );
    }
    // a folder without timeseries.csv: an error, not a panic
    let empty = temp("empty");
    let out = actinet(&["plot", empty.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("timeseries.csv"));
    std::fs::remove_dir_all(&empty).ok();
}

/// The interpreter with the `vtk` package, opted into by `ACTINET_PYTHON` (`.ci/run` sets it
/// to the virtual environment it makes, `target/ci-venv`); `None` when it is not set.
fn python_with_vtk() -> Option<String> {
    std::env::var("ACTINET_PYTHON")
        .ok()
        .filter(|p| !p.is_empty())
}

const READ_BACK: &str = r#"
import json, sys, xml.etree.ElementTree as ET, os
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader
from vtkmodules.util.numpy_support import vtk_to_numpy
pvd = sys.argv[1]
out = []
for ds in ET.parse(pvd).getroot().iter("DataSet"):
    r = vtkXMLPolyDataReader()
    r.SetFileName(os.path.join(os.path.dirname(pvd), ds.get("file")))
    r.Update()
    if r.GetErrorCode() != 0:
        sys.exit("vtk could not read " + ds.get("file"))
    pd = r.GetOutput()
    lines, ids = [], pd.GetLines()
    ids.InitTraversal()
    import vtkmodules.vtkCommonCore as cc
    l = cc.vtkIdList()
    while ids.GetNextCell(l):
        lines.append([l.GetId(i) for i in range(l.GetNumberOfIds())])
    cd = pd.GetCellData()
    out.append({
        "time": float(ds.get("timestep")),
        "points": [list(map(float, pd.GetPoint(i))) for i in range(pd.GetNumberOfPoints())],
        "lines": lines,
        "filament_id": [int(v) for v in vtk_to_numpy(cd.GetArray("filament_id"))],
        "birth_time": [float(v) for v in vtk_to_numpy(cd.GetArray("birth_time"))],
    })
print(json.dumps(out))
"#;

#[test]
fn vtk_export_reads_back_with_the_official_vtk_reader() {
    let dir = small_run();
    let out = actinet(&["export", dir.to_str().unwrap(), "--vtk"]);
    assert_ok(&out);
    let pvd = dir.join("vtk/positions.pvd");
    assert!(pvd.is_file(), "{} not written", pvd.display());
    let Some(py) = python_with_vtk() else {
        eprintln!(
            "\nvtk_export_reads_back_with_the_official_vtk_reader: the export ran, the read-back \
             with VTK's reader did not (it is opt-in). To run it: python3 -m venv /tmp/vtk-venv \
             && /tmp/vtk-venv/bin/pip install vtk && ACTINET_PYTHON=/tmp/vtk-venv/bin/python \
             cargo test --release --test analysis_outputs vtk (.ci/run does this)\n"
        );
        return;
    };
    let res = Command::new(&py)
        .args(["-c", READ_BACK, pvd.to_str().unwrap()])
        .output()
        .unwrap_or_else(|e| panic!("ACTINET_PYTHON={py} cannot be started: {e}"));
    assert!(
        res.status.success(),
        "the VTK reader failed; is the `vtk` package installed for ACTINET_PYTHON={py}? \
         (python3 -m venv target/ci-venv && target/ci-venv/bin/pip install vtk): {}",
        String::from_utf8_lossy(&res.stderr)
    );
    let samples: serde_json::Value = serde_json::from_slice(&res.stdout).unwrap();
    let samples = samples.as_array().unwrap();
    // what positions.csv holds, grouped by sample and filament
    let (h, rows) = csv(&dir.join("positions.csv"));
    let (ct, cf, cv) = (col(&h, "time"), col(&h, "filament"), col(&h, "vertex"));
    let (cx, cb) = (col(&h, "x"), col(&h, "birth_time"));
    let mut times: Vec<f64> = rows.iter().map(|r| r[ct]).collect();
    times.dedup();
    assert_eq!(samples.len(), times.len(), "one .vtp per sample");
    assert_eq!(times.len(), 6);
    for (s, &t) in samples.iter().zip(&times) {
        assert_eq!(s["time"].as_f64(), Some(t), "pvd timestep");
        let rows: Vec<&Vec<f64>> = rows.iter().filter(|r| r[ct] == t).collect();
        let points = s["points"].as_array().unwrap();
        assert_eq!(points.len(), rows.len(), "points at t = {t}");
        for (p, r) in points.iter().zip(&rows) {
            for k in 0..3 {
                assert_eq!(
                    p[k].as_f64(),
                    Some(r[cx + k]),
                    "coordinates read back exactly"
                );
            }
        }
        let starts: Vec<usize> = (0..rows.len()).filter(|&i| rows[i][cv] == 0.0).collect();
        let lines = s["lines"].as_array().unwrap();
        assert_eq!(
            lines.len(),
            starts.len(),
            "one polyline per filament at t = {t}"
        );
        for (k, (line, &i0)) in lines.iter().zip(&starts).enumerate() {
            let end = starts.get(k + 1).copied().unwrap_or(rows.len());
            let ids: Vec<usize> = line
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap() as usize)
                .collect();
            assert_eq!(
                ids,
                (i0..end).collect::<Vec<_>>(),
                "polyline through its vertices in order"
            );
            assert_eq!(s["filament_id"][k].as_f64(), Some(rows[i0][cf]));
            assert_eq!(s["birth_time"][k].as_f64(), Some(rows[i0][cb]));
        }
    }
    // filaments nucleated during the run carry their birth time
    let last = samples.last().unwrap();
    assert!(last["birth_time"]
        .as_array()
        .unwrap()
        .iter()
        .any(|b| b.as_f64().unwrap() > 0.0));
}

/// Segments (z0, z1, length, filament) per sample time, from positions.csv (length: the
/// distance between the vertices).
fn segments_at(pos: &[Vec<f64>], h: &[String], t: f64) -> Vec<(f64, f64, f64)> {
    let (pt, pf, px) = (col(h, "time"), col(h, "filament"), col(h, "x"));
    let rows: Vec<&Vec<f64>> = pos.iter().filter(|r| r[pt] == t).collect();
    rows.windows(2)
        .filter(|w| w[0][pf] == w[1][pf])
        .map(|w| {
            let d: f64 = (0..3).map(|k| (w[1][px + k] - w[0][px + k]).powi(2)).sum();
            (w[0][px + 2], w[1][px + 2], d.sqrt())
        })
        .collect()
}

#[test]
fn layers_densities_are_the_polymer_length_in_the_slice_around_each_segment() {
    let dir = small_run();
    let (lh, layers) = csv(&dir.join("layers.csv"));
    assert_eq!(
        lh.join(","),
        "time,filament,segment,height,birth_time,local_density"
    );
    let (ph, pos) = csv(&dir.join("positions.csv"));
    let (volume, dz) = (std::f64::consts::PI * 0.25 * 0.05, 0.05);
    let mut times: Vec<f64> = layers.iter().map(|r| r[0]).collect();
    times.dedup();
    assert_eq!(times.len(), 6);
    let mut partial = 0;
    for t in times {
        let segs = segments_at(&pos, &ph, t);
        let here: Vec<&Vec<f64>> = layers.iter().filter(|r| r[0] == t).collect();
        assert_eq!(
            here.len(),
            segs.len(),
            "one layers.csv row per segment at t = {t}"
        );
        let total: f64 = segs.iter().map(|s| s.2).sum();
        for (r, s) in here.iter().zip(&segs) {
            let z = 0.5 * (s.0 + s.1);
            assert!((r[3] - z).abs() < 1e-15, "height = midpoint z");
            // brute force: each segment's length times the share of its z-extent in the slice
            let (w0, w1) = (z - dz / 2.0, z + dz / 2.0);
            let inside: f64 = segs
                .iter()
                .map(|&(a, b, len)| {
                    let (lo, hi) = (a.min(b), a.max(b));
                    if hi - lo > 1e-9 {
                        len * (hi.min(w1) - lo.max(w0)).max(0.0) / (hi - lo)
                    } else {
                        len * ((lo > w0 && lo <= w1) as u8 as f64)
                    }
                })
                .sum();
            // vertex distances equal the filament's segment length to the solver's length
            // restoration (relative 1e-6 here, far below the effect of a wrong slice)
            assert!(
                (r[5] * volume - inside).abs() < 1e-6 * total,
                "t = {t}, z = {z}: {} vs {inside}",
                r[5] * volume
            );
            partial += (inside < 0.9 * total) as usize;
        }
    }
    assert!(partial > 0, "some slices hold only part of the network");
}

#[test]
fn layers_densities_integrate_back_to_the_total_polymer_length() {
    // with a slice taller than twice the network (lid at its 0.1 µm floor in this short run)
    // every slice holds all the polymer: ρ·S·δz = polymer_length of timeseries.csv, exactly
    let dir = run_with_layers("tall", "0.02", "1.0");
    let (_, layers) = csv(&dir.join("layers.csv"));
    let (ph, pos) = csv(&dir.join("positions.csv"));
    let (th, ts) = csv(&dir.join("timeseries.csv"));
    let (tt, tl) = (col(&th, "time"), col(&th, "polymer_length"));
    let volume = std::f64::consts::PI * 0.25 * 1.0;
    for row in &ts {
        let here: Vec<&Vec<f64>> = layers.iter().filter(|r| r[0] == row[tt]).collect();
        assert!(!here.is_empty());
        let segs = segments_at(&pos, &ph, row[tt]);
        let lo = segs
            .iter()
            .map(|s| s.0.min(s.1))
            .fold(f64::INFINITY, f64::min);
        let hi = segs
            .iter()
            .map(|s| s.0.max(s.1))
            .fold(f64::NEG_INFINITY, f64::max);
        for r in here {
            assert!(
                r[3] - 0.5 < lo && r[3] + 0.5 >= hi,
                "the slice holds the whole network"
            );
            let total = r[5] * volume;
            assert!(
                (total - row[tl]).abs() < 1e-12 * row[tl],
                "t = {}: {total} µm in the slice, polymer_length {}",
                row[tt],
                row[tl]
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_run_whose_overview_cannot_be_drawn_still_succeeds_with_a_warning() {
    // a folder in the way of overview.png makes the final rename fail
    let dir = temp("noplot");
    std::fs::create_dir_all(dir.join("overview.png/blocked")).unwrap();
    let out = actinet(&[
        "run",
        &piston_toml(),
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
        "--set",
        "run.duration=0.01",
    ]);
    assert_ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warning: overview.png") && err.contains("actinet plot"),
        "{err}"
    );
    let summary: serde_json::Value = read_json(&dir.join("summary.json"));
    assert_eq!(summary["status"], "completed");
    let warned = summary["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w["key"] == "overview.png");
    assert!(warned, "summary.json keeps the warning: {summary}");
    let (_, rows) = csv(&dir.join("timeseries.csv"));
    assert_eq!(rows.len(), 2, "timeseries.csv complete (t = 0 and 0.01 s)");
    assert!(
        !dir.join("overview.tmp.png").exists(),
        "no temporary left behind"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A run whose lid never left its floor: `analyze` says so in its table and in
/// `analysis.json` (`lid_on_floor_in_window`), rather than reporting v_s = 0 as growth under
/// load; the synthetic run above, whose lid rises, does not.
#[test]
fn analyze_says_when_the_lid_never_left_its_floor() {
    let dir = synthetic("floor", 8.0);
    let ts = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = ts.lines();
    let mut flat = format!("{}\n", lines.next().unwrap());
    for l in lines {
        let mut f: Vec<&str> = l.split(',').collect();
        f[1] = "0.1";
        flat += &(f.join(",") + "\n");
    }
    std::fs::write(
        dir.join("scene.toml"),
        "[run]\nseed = 4\n[piston]\nradius = 0.5\ninitial_height = 0.1\n[lid]\nstress = 100.0\n",
    )
    .unwrap();
    std::fs::write(dir.join("timeseries.csv"), flat).unwrap();
    let out = actinet(&["analyze", dir.to_str().unwrap()]);
    assert_ok(&out);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("the lid sat on its floor"), "{table}");
    let a: serde_json::Value = read_json(&dir.join("analysis.json"));
    assert_eq!(a["lid_on_floor_in_window"], true);
    let rising = synthetic("rising", 8.0);
    assert_ok(&actinet(&["analyze", rising.to_str().unwrap()]));
    let a: serde_json::Value = read_json(&rising.join("analysis.json"));
    assert_eq!(a["lid_on_floor_in_window"], false);
}
