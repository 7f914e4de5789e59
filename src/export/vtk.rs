//! The VTK XML PolyData writer and the `.pvd` collection.

use super::ExportError;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// What an export wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct VtkExport {
    /// The `.pvd` collection.
    pub collection: PathBuf,
    /// The `.vtp` files, one per sample, in time order.
    pub files: Vec<PathBuf>,
}

/// One filament at one sample.
struct Polyline {
    id: u64,
    birth_time: f64,
    points: Vec<[f64; 3]>,
}

/// Converts `dir/positions.csv` into `out/positions_NNNNNN.vtp` and `out/positions.pvd`.
/// The rows of one sample are contiguous, and those of one filament within it (the order
/// `actinet run` writes them in); `positions.csv` needs the `birth_time` column (written by
/// actinet 0.1 from this version on).
pub fn export_vtk(dir: &Path, out: &Path) -> Result<VtkExport, ExportError> {
    let src = dir.join("positions.csv");
    let name = src.display().to_string();
    let data = |reason: String| ExportError::Data {
        path: name.clone(),
        reason,
    };
    let file = File::open(&src).map_err(|e| ExportError::Io {
        path: name.clone(),
        reason: if dir.join("scene.toml").is_file() {
            format!(
                "{e}; a run writes positions.csv only with output.positions = true: run the \
                 scene again with --set output.positions=true"
            )
        } else {
            format!("{e}; {}", crate::output::not_a_run_folder(dir))
        },
    })?;
    std::fs::create_dir_all(out).map_err(|e| io(out, e))?;
    let mut lines = BufReader::new(file).lines();
    let header = lines
        .next()
        .ok_or_else(|| data("empty file".into()))?
        .map_err(|e| io(&src, e))?;
    let cols: Vec<&str> = header.split(',').collect();
    let at = |c: &str| {
        cols.iter().position(|h| *h == c).ok_or_else(|| {
            data(format!(
                "no column {c:?} (columns: {header}); re-run the scene with this actinet to get it"
            ))
        })
    };
    let [ct, cf, cv, cx, cy, cz, cb] = [
        at("time")?,
        at("filament")?,
        at("vertex")?,
        at("x")?,
        at("y")?,
        at("z")?,
        at("birth_time")?,
    ];
    let mut files = Vec::new();
    let mut times = Vec::new();
    let mut current: Option<(String, Vec<Polyline>)> = None;
    for (k, line) in lines.enumerate() {
        let line = line.map_err(|e| io(&src, e))?;
        if line.is_empty() {
            continue;
        }
        let row = k + 2;
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != cols.len() {
            return Err(data(format!(
                "row {row}: {} cells, expected {}",
                cells.len(),
                cols.len()
            )));
        }
        let num = |c: usize| -> Result<f64, ExportError> {
            cells[c]
                .parse()
                .map_err(|_| data(format!("row {row}: {:?} is not a number", cells[c])))
        };
        let id: u64 = cells[cf]
            .parse()
            .map_err(|_| data(format!("row {row}: filament {:?}", cells[cf])))?;
        let vertex: usize = cells[cv]
            .parse()
            .map_err(|_| data(format!("row {row}: vertex {:?}", cells[cv])))?;
        let p = [num(cx)?, num(cy)?, num(cz)?];
        let time = cells[ct];
        if current.as_ref().is_some_and(|(t, _)| t != time) {
            let (t, fils) = current.take().expect("checked");
            files.push(write_sample(out, files.len(), &fils)?);
            times.push(t);
        }
        let (_, fils) = current.get_or_insert_with(|| (time.to_string(), Vec::new()));
        match fils.last_mut() {
            Some(f) if f.id == id && vertex == f.points.len() => f.points.push(p),
            _ if vertex == 0 => fils.push(Polyline {
                id,
                birth_time: num(cb)?,
                points: vec![p],
            }),
            _ => {
                return Err(data(format!(
                    "row {row}: vertex {vertex} of filament {id} out of order"
                )))
            }
        }
    }
    if let Some((t, fils)) = current {
        files.push(write_sample(out, files.len(), &fils)?);
        times.push(t);
    }
    let collection = out.join("positions.pvd");
    write_atomic(&collection, |w| {
        writeln!(w, "<?xml version=\"1.0\"?>")?;
        writeln!(
            w,
            "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">"
        )?;
        writeln!(w, "  <Collection>")?;
        for (f, t) in files.iter().zip(&times) {
            let file = f.file_name().expect("a file").to_string_lossy();
            writeln!(
                w,
                "    <DataSet timestep=\"{t}\" part=\"0\" file=\"{file}\"/>"
            )?;
        }
        writeln!(w, "  </Collection>")?;
        writeln!(w, "</VTKFile>")
    })?;
    Ok(VtkExport { collection, files })
}

/// Writes one sample as `out/positions_{index:06}.vtp`.
fn write_sample(out: &Path, index: usize, fils: &[Polyline]) -> Result<PathBuf, ExportError> {
    let path = out.join(format!("positions_{index:06}.vtp"));
    let points: usize = fils.iter().map(|f| f.points.len()).sum();
    write_atomic(&path, |w| {
        writeln!(w, "<?xml version=\"1.0\"?>")?;
        writeln!(
            w,
            "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
        )?;
        writeln!(w, "  <PolyData>")?;
        writeln!(
            w,
            "    <Piece NumberOfPoints=\"{points}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">",
            fils.len()
        )?;
        writeln!(w, "      <Points>")?;
        writeln!(
            w,
            "        <DataArray type=\"Float64\" Name=\"position\" NumberOfComponents=\"3\" format=\"ascii\">"
        )?;
        for p in fils.iter().flat_map(|f| &f.points) {
            writeln!(w, "{} {} {}", p[0], p[1], p[2])?;
        }
        writeln!(w, "        </DataArray>")?;
        writeln!(w, "      </Points>")?;
        writeln!(w, "      <Lines>")?;
        writeln!(
            w,
            "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
        )?;
        let mut next = 0usize;
        for f in fils {
            let ids: Vec<String> = (next..next + f.points.len())
                .map(|i| i.to_string())
                .collect();
            writeln!(w, "{}", ids.join(" "))?;
            next += f.points.len();
        }
        writeln!(w, "        </DataArray>")?;
        writeln!(
            w,
            "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
        )?;
        let mut end = 0usize;
        for f in fils {
            end += f.points.len();
            writeln!(w, "{end}")?;
        }
        writeln!(w, "        </DataArray>")?;
        writeln!(w, "      </Lines>")?;
        writeln!(w, "      <CellData Scalars=\"filament_id\">")?;
        writeln!(
            w,
            "        <DataArray type=\"Int64\" Name=\"filament_id\" format=\"ascii\">"
        )?;
        for f in fils {
            writeln!(w, "{}", f.id)?;
        }
        writeln!(w, "        </DataArray>")?;
        writeln!(
            w,
            "        <DataArray type=\"Float64\" Name=\"birth_time\" format=\"ascii\">"
        )?;
        for f in fils {
            writeln!(w, "{}", f.birth_time)?;
        }
        writeln!(w, "        </DataArray>")?;
        writeln!(w, "      </CellData>")?;
        writeln!(w, "    </Piece>")?;
        writeln!(w, "  </PolyData>")?;
        writeln!(w, "</VTKFile>")
    })?;
    Ok(path)
}

/// Writes `path` atomically (see [`crate::output::atomic`]), reporting any write error.
fn write_atomic(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<(), ExportError> {
    crate::output::atomic::write_atomic_with(path, body).map_err(|e| io(&e.path, e.source))
}

fn io(path: &Path, e: impl std::fmt::Display) -> ExportError {
    ExportError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}
