//! `actinet accuracy`: the speed–accuracy study. For each approximation knob (dt, segmentation,
//! solver tolerance, contact iterations) it measures the error of the validation observables
//! against their closed forms (ratchet, lid, thermal stall, drag, bending) and of a small
//! network's observables against a converged reference, with standard errors from seeded
//! replicates and the cost from the runs' own timing; it writes `accuracy.csv`, log–log plots,
//! the fitted convergence orders in dt and `ACCURACY.md`.
//!
//! The limits that `actinet check` enforces live in [`limits`], next to the study that measured
//! them.

pub mod limits;
pub mod network;
pub mod network_study;
pub mod report;
pub mod sections;
pub mod shape_study;
pub mod single;
pub mod stats;
pub mod study;
pub mod svg;
pub mod thermal;

use std::path::Path;
use std::time::Instant;
pub use study::{Family, Row, Scale, Setting, StudyTime};

/// Every family of the study, in table order.
pub const FAMILIES: [&Family; 6] = [
    &single::LID,
    &single::RATCHET,
    &single::STALL,
    &thermal::DRAG,
    &thermal::BENDING,
    &network::NETWORK,
];

/// Runs the study at `scale` over the families named in `only` (all when empty), progress lines
/// to `log`; returns its rows and its wall and CPU time. An unknown family name is an error.
pub fn run_study(
    scale: Scale,
    only: &[String],
    log: &mut dyn FnMut(&str),
) -> Result<(Vec<Row>, StudyTime), String> {
    let names: Vec<&str> = FAMILIES.iter().map(|f| f.name).collect();
    if let Some(bad) = only.iter().find(|o| !names.contains(&o.as_str())) {
        return Err(format!(
            "--only {bad}: no such family (allowed: {})",
            names.join(", ")
        ));
    }
    let started = Instant::now();
    let cpu = study::thread_cpu_s();
    let mut rows = Vec::new();
    for f in FAMILIES {
        if !only.is_empty() && !only.iter().any(|o| o == f.name) {
            continue;
        }
        let t = Instant::now();
        rows.extend(study::run_family(f, scale, log));
        log(&format!("{}: {:.1} s", f.name, t.elapsed().as_secs_f64()));
    }
    let time = StudyTime {
        wall_s: started.elapsed().as_secs_f64(),
        cpu_s: study::thread_cpu_s() - cpu,
    };
    Ok((rows, time))
}

/// Where the full study is shipped (and written by default), relative to the repository root.
pub const SHIPPED_DIR: &str = "accuracy";

/// Where `--network` writes by default (its runs under `runs/`, kept in git as they land).
pub const NETWORK_DIR: &str = "accuracy/network";

/// `actinet accuracy --network [--seeds N] [--jobs N] [--collect] [--out DIR]`: the network
/// study of [`network_study`], resumed where it stopped (or, with `collect`, only its report
/// from the runs completed so far); `DIR` is [`NETWORK_DIR`] by default.
pub fn network_command(
    seeds: u64,
    jobs: usize,
    collect: bool,
    out: Option<&Path>,
) -> Result<(), String> {
    let out = out.unwrap_or(Path::new(NETWORK_DIR));
    let started = Instant::now();
    network_study::run_network_study(out, seeds, jobs, collect, &|line| {
        eprintln!("actinet: {line}")
    })?;
    eprintln!(
        "actinet: network study in {:.0} s -> {}",
        started.elapsed().as_secs_f64(),
        out.join("network.md").display()
    );
    Ok(())
}

/// Where `--shape` writes by default.
pub const SHAPE_DIR: &str = "accuracy/shape";

/// `actinet accuracy --shape [--out DIR]`: the free filament's ⟨R²⟩ against dt
/// ([`shape_study`]); `DIR` is [`SHAPE_DIR`] by default.
pub fn shape_command(out: Option<&Path>) -> Result<(), String> {
    let out = out.unwrap_or(Path::new(SHAPE_DIR));
    let started = Instant::now();
    shape_study::run_shape_study(out, &|line| eprintln!("actinet: {line}"))?;
    eprintln!(
        "actinet: shape study in {:.0} s -> {}",
        started.elapsed().as_secs_f64(),
        out.join("shape.md").display()
    );
    Ok(())
}

/// Where `--quick` writes by default: never over the shipped study.
pub const QUICK_DIR: &str = "target/accuracy-quick";

/// `actinet accuracy [--quick] [--only F,..] [--out DIR]`: runs the study and writes
/// `DIR/accuracy.csv`, the plots and `DIR/ACCURACY.md`; `DIR` is [`SHIPPED_DIR`] by default,
/// [`QUICK_DIR`] for a quick run.
pub fn command(quick: bool, only: &[String], out: Option<&Path>) -> Result<(), String> {
    let out = out.unwrap_or(Path::new(if quick { QUICK_DIR } else { SHIPPED_DIR }));
    let scale = if quick { Scale::Quick } else { Scale::Full };
    let (rows, time) = run_study(scale, only, &mut |line| eprintln!("actinet: {line}"))?;
    report::write(out, scale, &rows, &time)?;
    eprintln!(
        "actinet: accuracy study ({}) in {:.0} s ({:.0} s of CPU) -> {}",
        if quick { "quick" } else { "full" },
        time.wall_s,
        time.cpu_s,
        out.join("ACCURACY.md").display()
    );
    Ok(())
}
