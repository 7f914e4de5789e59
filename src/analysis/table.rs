//! Reading the CSV files a run writes (`timeseries.csv`, `positions.csv`): a header row of
//! column names, then rows of numbers.

use super::AnalysisError;
use std::path::Path;

/// A numeric CSV file held column by column.
#[derive(Debug, Clone)]
pub struct Table {
    /// Where it was read from (for errors).
    pub path: String,
    /// Column names, in file order.
    pub header: Vec<String>,
    /// One vector per column.
    pub columns: Vec<Vec<f64>>,
}

impl Table {
    /// Reads `path`; every cell must parse as a number.
    pub fn read(path: &Path) -> Result<Table, AnalysisError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| AnalysisError::Io {
            path: name.clone(),
            reason: e.to_string(),
        })?;
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .ok_or_else(|| AnalysisError::Data(format!("{name}: empty file")))?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let mut columns = vec![Vec::new(); header.len()];
        for (row, line) in lines.enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != header.len() {
                return Err(AnalysisError::Data(format!(
                    "{name}: row {} has {} cells, the header {}",
                    row + 2,
                    cells.len(),
                    header.len()
                )));
            }
            for (c, cell) in cells.iter().enumerate() {
                // an empty cell is a value not measured (`crossings` without
                // `output.crossings`)
                if cell.trim().is_empty() {
                    columns[c].push(f64::NAN);
                    continue;
                }
                let v: f64 = cell.trim().parse().map_err(|_| {
                    AnalysisError::Data(format!(
                        "{name}: row {}, column {}: {cell:?} is not a number",
                        row + 2,
                        header[c]
                    ))
                })?;
                columns[c].push(v);
            }
        }
        Ok(Table {
            path: name,
            header,
            columns,
        })
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Result<&[f64], AnalysisError> {
        self.header
            .iter()
            .position(|h| h == name)
            .map(|i| self.columns[i].as_slice())
            .ok_or_else(|| {
                AnalysisError::Data(format!(
                    "{}: no column {name:?} (columns: {})",
                    self.path,
                    self.header.join(",")
                ))
            })
    }

    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }
}
