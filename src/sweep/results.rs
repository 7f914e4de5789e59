//! The key results of one run in `manifest.csv`, read back from the run's own files.
//!
//! Extension point: a new result (e.g. the stationary velocity v_s and density ρ_s of
//! `actinet analyze`) is one more entry of [`RESULT_COLUMNS`] and one more value pushed in
//! [`key_results`], computed from the run folder by the library function that computes it.

use std::path::Path;

/// Result columns of `manifest.csv`, after the swept keys, with their units:
/// * `simulated_time` — time reached (s), from `summary.json`;
/// * `final_height` — lid height h at the end (µm);
/// * `final_filaments` — filament count N at the end;
/// * `final_density` — polymer density at the end (µm⁻²);
/// * `mean_velocity` — (h_end − h_0)/(t_end − t_0) over the whole run (µm/s), from the first
///   and last rows of `timeseries.csv` (the growth speed averaged over the transient too; the
///   stationary velocity is `actinet analyze`'s job).
pub const RESULT_COLUMNS: [&str; 5] = [
    "simulated_time",
    "final_height",
    "final_filaments",
    "final_density",
    "mean_velocity",
];

/// The values of [`RESULT_COLUMNS`] for the completed run in `dir`, as CSV text (shortest
/// round-trip decimal), or a message saying which file is missing or unreadable.
pub fn key_results(dir: &Path, summary: &serde_json::Value) -> Result<Vec<String>, String> {
    let fs = &summary["final_state"];
    let num = |v: &serde_json::Value, what: &str| {
        v.as_f64()
            .ok_or_else(|| format!("summary.json has no number {what}"))
    };
    let t_end = num(&summary["simulated_time_s"], "simulated_time_s")?;
    let height = num(&fs["height"], "final_state.height")?;
    let filaments = fs["filaments"]
        .as_u64()
        .ok_or("summary.json has no integer final_state.filaments")?;
    let density = num(&fs["density"], "final_state.density")?;
    let (first, last) = first_and_last_rows(&dir.join("timeseries.csv"))?;
    let velocity = if last.0 > first.0 {
        (last.1 - first.1) / (last.0 - first.0)
    } else {
        0.0
    };
    Ok(vec![
        t_end.to_string(),
        height.to_string(),
        filaments.to_string(),
        density.to_string(),
        velocity.to_string(),
    ])
}

/// (time s, height µm) of one row of `timeseries.csv`.
type Sample = (f64, f64);

/// The first and last data rows of `timeseries.csv`.
fn first_and_last_rows(path: &Path) -> Result<(Sample, Sample), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("{}: no column {name}", path.display()))
    };
    let (ti, hi) = (col("time")?, col("height")?);
    let parse = |line: &str| -> Result<Sample, String> {
        let f: Vec<&str> = line.split(',').collect();
        let get = |i: usize| {
            f.get(i)
                .and_then(|s| s.parse::<f64>().ok())
                .ok_or_else(|| format!("{}: malformed row {line:?}", path.display()))
        };
        Ok((get(ti)?, get(hi)?))
    };
    let rows: Vec<&str> = lines.filter(|l| !l.trim().is_empty()).collect();
    match (rows.first(), rows.last()) {
        (Some(a), Some(b)) => Ok((parse(a)?, parse(b)?)),
        _ => Err(format!("{}: no data rows", path.display())),
    }
}
