//! The CSV of the points behind a figure: a header and rows of text, written atomically.

use crate::sweep::manifest::csv_line;
use std::path::Path;

/// A table to write as CSV.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Csv {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    /// An empty table with these columns.
    pub fn new(header: &[&str]) -> Csv {
        Csv {
            header: header.iter().map(|h| h.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row (as many fields as columns).
    pub fn push(&mut self, row: Vec<String>) {
        assert_eq!(row.len(), self.header.len(), "a CSV row per column");
        self.rows.push(row);
    }

    /// The CSV text; fields holding a comma, quote or newline are quoted.
    pub fn render(&self) -> String {
        let mut s = csv_line(&self.header);
        for r in &self.rows {
            s.push_str(&csv_line(r));
        }
        s
    }

    /// Writes the table to `path` atomically.
    pub fn write(&self, path: &Path) -> Result<(), String> {
        crate::output::atomic::write_atomic(path, self.render().as_bytes())
            .map_err(|e| e.to_string())
    }
}

/// A number as CSV text: shortest round-trip decimal, empty when not finite.
pub fn f(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// An optional number as CSV text.
pub fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, f)
}

/// One row per run: `run, seed, replicate`, then the swept values under `params` (column
/// name, swept key), `status`, and the columns `extra` with their values from `values`.
pub fn per_run(
    runs: &[super::study::StudyRun],
    params: &[(&str, &str)],
    extra: &[&str],
    values: impl Fn(&super::study::StudyRun) -> Vec<String>,
) -> Csv {
    let mut header = vec!["run", "seed", "replicate"];
    header.extend(params.iter().map(|p| p.0));
    header.push("status");
    header.extend_from_slice(extra);
    let mut table = Csv::new(&header);
    for r in runs {
        let mut row = vec![r.name.clone(), r.seed.to_string(), r.replicate.to_string()];
        row.extend(params.iter().map(|p| f(r.param(p.1))));
        row.push(r.status());
        row.extend(values(r));
        table.push(row);
    }
    table
}
