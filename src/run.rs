//! `actinet run`: a scene from t = 0 to `run.duration`, writing the files of docs/scene.md, with
//! optional checkpoints that `actinet resume` continues from ([`crate::checkpoint`]).

use crate::checkpoint::{self, RunState};
use crate::engine::simulation::Observables;
use crate::engine::Simulation;
use crate::error::{NumericsError, RunError};
use crate::output::atomic::write_atomic;
use crate::output::{LayersWriter, PositionsWriter, Summary, TimeseriesWriter};
use crate::scene::{Scene, Warning};
use std::path::Path;
use std::time::Instant;

/// How to run (not part of the physics).
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Report progress on stderr: a bar when it is a terminal, else a line a minute.
    pub progress: bool,
    /// Write a checkpoint every this many seconds of simulated time (`--checkpoint-every`).
    pub checkpoint_every: Option<f64>,
    /// Also keep every checkpoint as `checkpoints/step-NNNNNNNNN.actinet` (`--keep-checkpoints`).
    pub keep_checkpoints: bool,
    /// Report the process's peak memory in `summary.json` (only meaningful when the process
    /// runs this simulation alone: `actinet run`, not the runs of a sweep, which share one).
    pub report_peak_memory: bool,
}

/// How to resume (not part of the physics).
#[derive(Debug, Clone, Default)]
pub struct ResumeOptions {
    /// Worker threads from here on instead of the scene's `run.threads` (outputs do not
    /// depend on it).
    pub threads: Option<u32>,
    /// As [`RunOptions::progress`].
    pub progress: bool,
    /// As [`RunOptions::keep_checkpoints`].
    pub keep_checkpoints: bool,
    /// As [`RunOptions::report_peak_memory`].
    pub report_peak_memory: bool,
}

/// The files a run appends to.
pub(crate) struct Outputs {
    pub series: TimeseriesWriter,
    pub positions: Option<PositionsWriter>,
    pub layers: Option<LayersWriter>,
}

impl Outputs {
    /// Writes the rows of one sample; an observable that is not finite is not written but
    /// returned as the error that stops the run (never a silent `inf` or `NaN` in the file).
    fn sample(&mut self, sim: &mut Simulation) -> Result<Result<(), NumericsError>, RunError> {
        let o = sim.observables();
        if let Some(e) = non_finite(&o, sim.world.step) {
            return Ok(Err(e));
        }
        self.series.write(&o)?;
        sim.close_sample_window();
        if let Some(p) = self.positions.as_mut() {
            p.write(sim.time(), &sim.world)?;
        }
        if let Some(l) = self.layers.as_mut() {
            l.write(sim.time(), &sim.world)?;
        }
        Ok(Ok(()))
    }
}

/// The first observable of `o` that is infinite or NaN, as the error naming it and its cause.
fn non_finite(o: &Observables, step: u64) -> Option<NumericsError> {
    let columns = [
        ("time", o.time, "run.duration/run.dt beyond floating point"),
        ("height", o.height, "a vertex or the lid left every bound"),
        (
            "polymer_length",
            o.polymer_length,
            "filament lengths overflow",
        ),
        ("mean_length", o.mean_length, "filament lengths overflow"),
        (
            "density",
            o.density,
            "piston area × lid height underflows (piston.radius, piston.initial_height)",
        ),
        (
            "lid_stress",
            o.lid_stress,
            "the piston area underflows (piston.radius) or wall forces overflow",
        ),
        (
            "bottom_stress",
            o.bottom_stress,
            "the piston area underflows (piston.radius) or wall forces overflow",
        ),
        (
            "lid_stress_mean",
            o.lid_stress_mean,
            "the piston area underflows (piston.radius) or wall forces overflow",
        ),
        (
            "bottom_stress_mean",
            o.bottom_stress_mean,
            "the piston area underflows (piston.radius) or wall forces overflow",
        ),
        (
            "drag",
            o.drag,
            "medium.viscosity or filament lengths overflow",
        ),
    ];
    columns
        .into_iter()
        .find(|(_, v, _)| !v.is_finite())
        .map(|(column, value, cause)| NumericsError::NonFinite {
            time: o.time,
            step,
            column: column.into(),
            value,
            cause: cause.into(),
        })
}

/// Runs `scene` into `dir` (created if needed). On a numerical failure the files written so
/// far are kept, `summary.json` says `"failed"` with the reason, and the error is returned.
pub fn run(
    scene: Scene,
    warnings: Vec<Warning>,
    dir: &Path,
    opts: &RunOptions,
) -> Result<Summary, RunError> {
    let checkpoint_steps = opts
        .checkpoint_every
        .map(|s| checkpoint::interval_steps(s, scene.run.dt))
        .transpose()?;
    std::fs::create_dir_all(dir).map_err(|e| RunError::output(dir, e))?;
    // a checkpoint of an earlier run in this folder (--force) must never be resumed into this
    // one, nor its kept checkpoints mixed with this one's
    checkpoint::remove(dir)?;
    checkpoint::remove_kept(dir)?;
    let scene_toml = scene.to_resolved_toml();
    write_atomic(&dir.join("scene.toml"), scene_toml.as_bytes())?;
    let want_positions = scene.output.positions;
    let layers = layer_geometry(&scene);
    let sim = Simulation::new(scene);
    let out = Outputs {
        series: TimeseriesWriter::create(dir)?,
        positions: if want_positions {
            Some(PositionsWriter::create(dir)?)
        } else {
            None
        },
        layers: match layers {
            Some((area, dz)) => Some(LayersWriter::create(dir, area, dz)?),
            None => None,
        },
    };
    let state = Progress {
        scene_toml,
        warnings,
        checkpoint_steps,
        keep: opts.keep_checkpoints,
        report_memory: opts.report_peak_memory,
        wall_before: 0.0,
    };
    drive(sim, out, state, dir, opts.progress, true)
}

/// Continues the run in `dir` from its last checkpoint (`actinet resume`): the outputs end up
/// byte-identical to those of a run that was never interrupted (wall time and memory aside).
/// `opts.threads` replaces the scene's `run.threads` from here on (the outputs do not depend on
/// it; `scene.toml` keeps the value the run started with).
pub fn resume(dir: &Path, opts: &ResumeOptions) -> Result<Summary, RunError> {
    let threads = opts.threads;
    if let Some(t) = threads.filter(|&t| t > crate::scene::MAX_THREADS) {
        return Err(RunError::Argument {
            arg: "--threads".into(),
            value: t.to_string(),
            allowed: format!(
                "must lie in [0, {}] (0 = all cores)",
                crate::scene::MAX_THREADS
            ),
        });
    }
    let (mut scene, state) = checkpoint::load_for_resume(dir)?;
    if let Some(t) = threads {
        scene.run.threads = t;
    }
    let RunState {
        world,
        counters,
        last,
        window,
        timeseries_bytes,
        positions_bytes,
        layers_bytes,
        wall_time_s,
        warnings,
        checkpoint_steps,
        scene_toml,
    } = state;
    let want_positions = scene.output.positions;
    if want_positions != positions_bytes.is_some() {
        return Err(checkpoint::refused(
            dir,
            "the checkpoint and the scene disagree about output.positions",
        ));
    }
    let layers = layer_geometry(&scene);
    if layers.is_some() != layers_bytes.is_some() {
        return Err(checkpoint::refused(
            dir,
            "the checkpoint and the scene disagree about output.layers",
        ));
    }
    let sim = Simulation::from_state(scene, world, counters, last, window);
    let out = Outputs {
        series: TimeseriesWriter::reopen(dir, timeseries_bytes)?,
        positions: match positions_bytes {
            Some(len) => Some(PositionsWriter::reopen(dir, len)?),
            None => None,
        },
        layers: match (layers, layers_bytes) {
            (Some((area, dz)), Some(len)) => Some(LayersWriter::reopen(dir, len, area, dz)?),
            _ => None,
        },
    };
    let state = Progress {
        scene_toml,
        warnings,
        checkpoint_steps: Some(checkpoint_steps),
        keep: opts.keep_checkpoints,
        report_memory: opts.report_peak_memory,
        wall_before: wall_time_s,
    };
    drive(sim, out, state, dir, opts.progress, false)
}

/// Piston area S (µm²) and slice height δz (µm) of `layers.csv`, when the scene writes it.
fn layer_geometry(scene: &Scene) -> Option<(f64, f64)> {
    scene.output.layers.then(|| {
        let r = scene.piston.as_ref().map_or(0.0, |p| p.radius);
        (std::f64::consts::PI * r * r, scene.output.slice_height)
    })
}

/// What the run loop carries besides the simulation and the files.
struct Progress {
    scene_toml: String,
    warnings: Vec<Warning>,
    checkpoint_steps: Option<u64>,
    /// Keep a copy of every checkpoint (`--keep-checkpoints`).
    keep: bool,
    /// Put the process's peak memory into `summary.json`.
    report_memory: bool,
    /// Wall time spent before this process took over (s).
    wall_before: f64,
}

impl Progress {
    fn checkpoint(
        &self,
        dir: &Path,
        sim: &Simulation,
        out: &mut Outputs,
        wall: f64,
    ) -> Result<(), RunError> {
        let positions_bytes = match out.positions.as_mut() {
            Some(p) => Some(p.durable_len()?),
            None => None,
        };
        let layers_bytes = match out.layers.as_mut() {
            Some(l) => Some(l.durable_len()?),
            None => None,
        };
        let state = RunState {
            world: sim.world.clone(),
            counters: sim.counters(),
            last: sim.last_report(),
            window: sim.sample_window(),
            timeseries_bytes: out.series.durable_len()?,
            positions_bytes,
            layers_bytes,
            wall_time_s: self.wall_before + wall,
            warnings: self.warnings.clone(),
            checkpoint_steps: self.checkpoint_steps.unwrap_or(0),
            scene_toml: self.scene_toml.clone(),
        };
        checkpoint::write(dir, &state, self.keep)
    }
}

/// The step loop from the simulation's current step to the end, then `summary.json`; a fresh
/// run (`initial`) first writes the rows of t = 0 (and checkpoint 0).
fn drive(
    mut sim: Simulation,
    mut out: Outputs,
    state: Progress,
    dir: &Path,
    progress: bool,
    initial: bool,
) -> Result<Summary, RunError> {
    let steps = sim.scene().steps();
    let every = sim.scene().sample_every();
    let first = sim.world.step + 1;
    let mut reporter = progress.then(|| Reporter::new(steps, first - 1));
    let started = Instant::now();
    let mut failure = None;
    if initial {
        if let Err(e) = out.sample(&mut sim)? {
            failure = Some(e);
        } else if state.checkpoint_steps.is_some() {
            state.checkpoint(dir, &sim, &mut out, 0.0)?;
        }
    }
    for k in first..=steps {
        if failure.is_some() {
            break;
        }
        if let Err(e) = sim.step() {
            failure = Some(e);
            break;
        }
        if k % every == 0 || k == steps {
            if let Err(e) = out.sample(&mut sim)? {
                failure = Some(e);
                break;
            }
        }
        if let Some(c) = state.checkpoint_steps {
            if k % c == 0 && k < steps {
                state.checkpoint(dir, &sim, &mut out, started.elapsed().as_secs_f64())?;
            }
        }
        if let Some(r) = &mut reporter {
            r.update(k, &sim);
        }
    }
    if let Some(r) = reporter {
        r.finish();
    }
    let wall = state.wall_before + started.elapsed().as_secs_f64();
    out.series.finish()?;
    if let Some(p) = out.positions {
        p.finish()?;
    }
    if let Some(l) = out.layers {
        l.finish()?;
    }
    let mut warnings = state.warnings;
    warnings.extend(crate::plot::overview::after_run(dir));
    if let Some(w) = lid_never_lifted(&sim) {
        if progress {
            eprintln!("actinet: warning: {}: {}", w.key, w.message);
        }
        warnings.push(w);
    }
    let memory = state.report_memory.then(peak_memory_mib).flatten();
    let summary = summarise(&sim, failure.as_ref(), wall, memory, warnings);
    summary.write(dir)?;
    match failure {
        Some(e) => Err(e.into()),
        None => Ok(summary),
    }
}

fn summarise(
    sim: &Simulation,
    failure: Option<&crate::error::NumericsError>,
    wall: f64,
    peak_memory_mib: Option<f64>,
    warnings: Vec<Warning>,
) -> Summary {
    let counters = sim.counters();
    let per = |n: u64, d: u64| if d > 0 { n as f64 / d as f64 } else { 0.0 };
    Summary {
        status: if failure.is_some() {
            "failed"
        } else {
            "completed"
        }
        .into(),
        error: failure.map(|e| e.to_string()),
        actinet_version: crate::VERSION.into(),
        seed: sim.scene().run.seed.0,
        threads: sim.scene().run.threads,
        wall_time_s: wall,
        steps: sim.world.step,
        simulated_time_s: sim.time(),
        us_per_vertex_step: if counters.vertex_steps > 0 {
            wall * 1e6 / counters.vertex_steps as f64
        } else {
            0.0
        },
        final_state: sim.observables(),
        counters,
        mean_solves_per_step: per(counters.solves, counters.steps),
        mean_cg_iterations_per_step: per(counters.cg_iterations, counters.steps),
        mean_cg_iterations_per_solve: per(counters.cg_iterations, counters.solves),
        peak_memory_mib,
        warnings,
    }
}

/// A warning when the run had a moving lid that never left its floor: the network never
/// pushed it, so the run holds no growth under load (it needs more time, a wider piston's
/// nucleation to fill it, or a lower `lid.stress`).
fn lid_never_lifted(sim: &Simulation) -> Option<Warning> {
    let c = sim.counters();
    (c.lid_updates > 0 && c.lid_floor_steps == c.lid_updates).then(|| Warning {
        key: "lid".into(),
        message: format!(
            "the lid never left its floor (piston.initial_height) in {:.3} s: the network \
             never pushed it, so nothing here is growth under load; run longer \
             (run.duration) or at a lower lid.stress",
            sim.time()
        ),
    })
}

/// Peak resident memory of this process (MiB): `VmHWM` of /proc/self/status, on Linux.
fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// The line `actinet run` and `actinet resume` print at the end.
pub fn report_line(summary: &Summary, dir: &Path) -> String {
    format!(
        "actinet: {} steps in {:.1} s ({:.2} µs per vertex-step); N = {}, h = {:.4} µm -> {}",
        summary.steps,
        summary.wall_time_s,
        summary.us_per_vertex_step,
        summary.final_state.filaments,
        summary.final_state.height,
        dir.display()
    )
}

/// Progress on stderr: a bar when stderr is a terminal, else (a log file, a batch job) one
/// line per [`Reporter::LINE_INTERVAL`] of wall time with the simulated time, the filament
/// count, the recent cost per step and the time left at that cost.
enum Reporter {
    Bar(indicatif::ProgressBar),
    Lines {
        steps: u64,
        last: Instant,
        last_step: u64,
    },
}

impl Reporter {
    const LINE_INTERVAL: std::time::Duration = std::time::Duration::from_secs(60);

    fn new(steps: u64, at: u64) -> Reporter {
        use std::io::IsTerminal;
        if !std::io::stderr().is_terminal() {
            return Reporter::Lines {
                steps,
                last: Instant::now(),
                last_step: at,
            };
        }
        let bar = indicatif::ProgressBar::new(steps);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {percent}% eta {eta} {msg}",
            )
            .expect("template")
            .progress_chars("=> "),
        );
        bar.set_position(at);
        Reporter::Bar(bar)
    }

    /// After step `k` of the run (the bar is redrawn every 200 steps, a line is due once
    /// `LINE_INTERVAL` has passed).
    fn update(&mut self, k: u64, sim: &Simulation) {
        match self {
            Reporter::Bar(b) => {
                if k % 200 != 0 && k != b.length().unwrap_or(0) {
                    return;
                }
                b.set_position(k);
                b.set_message(format!(
                    "t = {:.3} s, N = {}",
                    sim.time(),
                    sim.world.filaments.len()
                ));
            }
            Reporter::Lines {
                steps,
                last,
                last_step,
            } => {
                let elapsed = last.elapsed();
                if elapsed < Self::LINE_INTERVAL || k == *last_step {
                    return;
                }
                let per_step = elapsed.as_secs_f64() / (k - *last_step) as f64;
                let left_h = per_step * (*steps - k) as f64 / 3600.0;
                eprintln!(
                    "actinet: t = {:.3} of {:.3} s ({:.1} %), N = {}, {:.3} s per step, \
                     {left_h:.2} h left at that cost",
                    sim.time(),
                    sim.scene().run.duration,
                    100.0 * k as f64 / *steps as f64,
                    sim.world.filaments.len(),
                    per_step,
                );
                *last = Instant::now();
                *last_step = k;
            }
        }
    }

    fn finish(self) {
        if let Reporter::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}
