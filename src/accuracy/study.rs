//! The study's machinery: the approximation knobs, the settings grid of each scale, timed
//! stepping with the run's own cost accounting, and the rows of `accuracy.csv`.

use crate::engine::{Simulation, StepReport};
use crate::scene::Scene;

/// The approximation knobs a user sets in a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knobs {
    /// `run.dt` (s).
    pub dt: f64,
    /// `filament.segmentation` (µm).
    pub segmentation: f64,
    /// `solver.tolerance` (relative CG residual).
    pub tolerance: f64,
    /// `solver.contact_iterations` (most solves per step while the contact set changes).
    pub contact_iterations: u32,
}

impl Knobs {
    /// The project defaults (reference scene): dt = 5e-4 s, ds = 0.03 µm, tolerance 1e-6,
    /// 16 contact iterations.
    pub const DEFAULT: Knobs = Knobs {
        dt: 5e-4,
        segmentation: 0.03,
        tolerance: 1e-6,
        contact_iterations: 16,
    };

    /// These knobs with `setting` set to `value`.
    pub fn with(self, setting: Setting, value: f64) -> Knobs {
        let mut k = self;
        match setting {
            Setting::Dt => k.dt = value,
            Setting::Segmentation => k.segmentation = value,
            Setting::Tolerance => k.tolerance = value,
            Setting::ContactIterations => k.contact_iterations = value as u32,
        }
        k
    }

    /// The value of `setting`.
    pub fn get(&self, setting: Setting) -> f64 {
        match setting {
            Setting::Dt => self.dt,
            Setting::Segmentation => self.segmentation,
            Setting::Tolerance => self.tolerance,
            Setting::ContactIterations => self.contact_iterations as f64,
        }
    }

    /// `--set` overrides applying these knobs (and `seed`) to a scene; samples every step, on
    /// one thread (the cost is the stepping thread's CPU time).
    fn overrides(&self, seed: u64) -> Vec<String> {
        vec![
            "run.threads=1".to_string(),
            format!("run.dt={:e}", self.dt),
            format!("run.sample_interval={:e}", self.dt),
            format!("filament.segmentation={:e}", self.segmentation),
            format!("solver.tolerance={:e}", self.tolerance),
            format!("solver.contact_iterations={}", self.contact_iterations),
            format!("run.seed={seed}"),
        ]
    }
}

/// One approximation knob varied by the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Setting {
    /// `run.dt`.
    Dt,
    /// `filament.segmentation`.
    Segmentation,
    /// `solver.tolerance`.
    Tolerance,
    /// `solver.contact_iterations`.
    ContactIterations,
}

impl Setting {
    /// Every setting, in table order.
    pub const ALL: [Setting; 4] = [
        Setting::Dt,
        Setting::Segmentation,
        Setting::Tolerance,
        Setting::ContactIterations,
    ];

    /// The scene key of this setting.
    pub fn key(self) -> &'static str {
        match self {
            Setting::Dt => "run.dt",
            Setting::Segmentation => "filament.segmentation",
            Setting::Tolerance => "solver.tolerance",
            Setting::ContactIterations => "solver.contact_iterations",
        }
    }

    /// Axis label with the unit.
    pub fn label(self) -> &'static str {
        match self {
            Setting::Dt => "dt (s)",
            Setting::Segmentation => "segmentation (µm)",
            Setting::Tolerance => "solver tolerance (relative residual)",
            Setting::ContactIterations => "contact iterations (solves per step)",
        }
    }
}

/// Quick (smoke test, ~a minute) or full (the documented study).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Few settings, short runs, few replicates.
    Quick,
    /// The whole grid.
    Full,
}

/// Cost of the runs behind one measurement, from their own timing: the CPU time of the thread
/// that stepped them (the runs are single-threaded, so on an unloaded core this is their wall
/// time; unlike wall time, other load on the machine does not inflate it).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Cost {
    /// CPU time spent stepping (s).
    pub cpu_s: f64,
    /// Simulated time (s), summed over runs.
    pub sim_s: f64,
    /// Vertex-steps, summed over runs.
    pub vertex_steps: u64,
}

impl Cost {
    /// CPU seconds per simulated second.
    pub fn cpu_per_sim_s(&self) -> f64 {
        self.cpu_s / self.sim_s
    }

    /// Microseconds of CPU time per vertex-step.
    pub fn us_per_vertex_step(&self) -> f64 {
        self.cpu_s * 1e6 / self.vertex_steps.max(1) as f64
    }
}

/// How long the whole study took.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StudyTime {
    /// Wall time (s).
    pub wall_s: f64,
    /// CPU time of the thread that ran it (s): the study is single-threaded, so this is its
    /// wall time on an unloaded core.
    pub cpu_s: f64,
}

/// CPU time consumed by the calling thread so far (s).
#[cfg(unix)]
pub fn thread_cpu_s() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the valid, exclusively borrowed `t`.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "CLOCK_THREAD_CPUTIME_ID is not available");
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// Elsewhere: wall time since the first call (s), a stand-in for the thread's CPU time.
#[cfg(not(unix))]
pub fn thread_cpu_s() -> f64 {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    START
        .get_or_init(std::time::Instant::now)
        .elapsed()
        .as_secs_f64()
}

/// A simulation of `text` with `knobs` applied, and the cost of stepping it.
pub struct TimedSim {
    /// The simulation.
    pub sim: Simulation,
    started_steps: u64,
    cpu_s: f64,
}

impl TimedSim {
    /// Builds the scene `text` with `knobs` and `seed`; an invalid combination is an error
    /// naming the key.
    pub fn new(text: &str, knobs: &Knobs, seed: u64) -> Result<TimedSim, String> {
        let (scene, _) =
            Scene::from_toml_with_overrides(text, "accuracy scene", &knobs.overrides(seed))
                .map_err(|e| e.to_string())?;
        let sim = Simulation::new(scene);
        let started_steps = sim.world.step;
        Ok(TimedSim {
            sim,
            started_steps,
            cpu_s: 0.0,
        })
    }

    /// Advances `steps` steps, calling `each` after every step; a numerical failure is an error.
    /// The CPU time of the whole call counts as cost (`each` only reads a few observables).
    pub fn advance(
        &mut self,
        steps: usize,
        mut each: impl FnMut(&Simulation, &StepReport),
    ) -> Result<(), String> {
        let t = thread_cpu_s();
        let mut result = Ok(());
        for _ in 0..steps {
            match self.sim.step() {
                Ok(r) => each(&self.sim, &r),
                Err(e) => {
                    result = Err(e.to_string());
                    break;
                }
            }
        }
        self.cpu_s += thread_cpu_s() - t;
        result
    }

    /// Steps for a simulated time `t` (at least one).
    pub fn steps_for(&self, t: f64) -> usize {
        ((t / self.sim.scene().run.dt).round() as usize).max(1)
    }

    /// The cost so far.
    pub fn cost(&self) -> Cost {
        let steps = self.sim.world.step - self.started_steps;
        Cost {
            cpu_s: self.cpu_s,
            sim_s: steps as f64 * self.sim.scene().run.dt,
            vertex_steps: self.sim.counters().vertex_steps,
        }
    }
}

impl std::ops::AddAssign for Cost {
    fn add_assign(&mut self, o: Cost) {
        self.cpu_s += o.cpu_s;
        self.sim_s += o.sim_s;
        self.vertex_steps += o.vertex_steps;
    }
}

/// One measured observable: its estimate, standard error and (for closed forms) the exact
/// value it should equal.
#[derive(Debug, Clone, PartialEq)]
pub struct Value {
    /// Observable name (a column value of `accuracy.csv`).
    pub observable: &'static str,
    /// Estimate.
    pub mean: f64,
    /// Standard error of the estimate (0 for deterministic runs).
    pub stderr: f64,
    /// Closed form; `None` when the reference is the converged run.
    pub expected: Option<f64>,
    /// What the error is relative to; `None`: |expected| (an observable that can vanish, such
    /// as a stalled network's velocity, names its natural scale instead).
    pub scale: Option<f64>,
}

/// What one family measured at one setting.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// The observables.
    pub values: Vec<Value>,
    /// Cost of the runs.
    pub cost: Cost,
}

/// A family of observables measured by the same runs.
pub struct Family {
    /// Family name.
    pub name: &'static str,
    /// One line describing the runs and the reference, with the scale.
    pub describe: fn(Scale) -> String,
    /// Names of the observables it reports (rows even when a run fails).
    pub observables: &'static [&'static str],
    /// Values of each setting to scan (empty: the family does not respond to it).
    pub grid: fn(Setting, Scale) -> Vec<f64>,
    /// Knobs held while another is scanned.
    pub base: fn(Scale) -> Knobs,
    /// Converged-reference knobs, for families without closed forms.
    pub reference: Option<fn(Scale) -> Knobs>,
    /// Runs the family at `knobs`.
    pub measure: fn(&Knobs, Scale) -> Result<Sample, String>,
}

/// One row of `accuracy.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Family of the observable.
    pub family: &'static str,
    /// The setting varied.
    pub setting: Setting,
    /// Its value.
    pub value: f64,
    /// Observable name.
    pub observable: &'static str,
    /// Measured estimate.
    pub measured: f64,
    /// Closed form or converged reference.
    pub expected: f64,
    /// Relative error (measured − expected)/|expected| (or over the observable's scale).
    pub error: f64,
    /// Standard error of `error`.
    pub stderr: f64,
    /// Cost of the runs at this setting.
    pub cost: Cost,
    /// `ok`, or why the run stopped (the method's instability).
    pub status: String,
}

impl Row {
    /// |error| is within two standard errors of zero: noise dominates.
    pub fn noise_dominated(&self) -> bool {
        self.error.abs() < 2.0 * self.stderr
    }

    /// The run finished.
    pub fn ok(&self) -> bool {
        self.status == "ok"
    }
}

/// Runs `family` over its grid, returning its rows.
pub fn run_family(family: &Family, scale: Scale, log: &mut dyn FnMut(&str)) -> Vec<Row> {
    let reference = family.reference.map(|r| {
        let k = r(scale);
        log(&format!("{}: converged reference {k:?}", family.name));
        (k, (family.measure)(&k, scale))
    });
    let mut rows = Vec::new();
    for setting in Setting::ALL {
        for value in (family.grid)(setting, scale) {
            let knobs = match &reference {
                Some((k, _)) => k.with(setting, value),
                None => (family.base)(scale).with(setting, value),
            };
            let result = match &reference {
                Some((k, r)) if *k == knobs => r.clone(),
                _ => (family.measure)(&knobs, scale),
            };
            let reference_sample = reference.as_ref().map(|(_, r)| r);
            let new = rows_of(family, setting, value, result, reference_sample);
            for r in &new {
                log(&format!(
                    "{:>8} {:<26} = {:<9} {:<22} error {:+.3e} ± {:.1e}  {:.3e} CPU-s/sim-s  {}",
                    family.name,
                    setting.key(),
                    value,
                    r.observable,
                    r.error,
                    r.stderr,
                    r.cost.cpu_per_sim_s(),
                    r.status
                ));
            }
            rows.extend(new);
        }
    }
    rows
}

fn rows_of(
    family: &Family,
    setting: Setting,
    value: f64,
    result: Result<Sample, String>,
    reference: Option<&Result<Sample, String>>,
) -> Vec<Row> {
    let failed = |why: &str| {
        family
            .observables
            .iter()
            .map(|&o| Row {
                family: family.name,
                setting,
                value,
                observable: o,
                measured: f64::NAN,
                expected: f64::NAN,
                error: f64::NAN,
                stderr: f64::NAN,
                cost: Cost::default(),
                status: why.to_string(),
            })
            .collect::<Vec<_>>()
    };
    let sample = match result {
        Ok(s) => s,
        Err(e) => return failed(&format!("unstable: {e}")),
    };
    let reference = match reference {
        Some(Ok(r)) => Some(r),
        Some(Err(e)) => return failed(&format!("reference failed: {e}")),
        None => None,
    };
    sample
        .values
        .iter()
        .map(|v| {
            let (expected, ref_se) = match (v.expected, reference) {
                (Some(x), _) => (x, 0.0),
                (None, Some(r)) => {
                    let rv = r
                        .values
                        .iter()
                        .find(|x| x.observable == v.observable)
                        .expect("reference has every observable");
                    (rv.mean, rv.stderr)
                }
                (None, None) => (f64::NAN, 0.0),
            };
            let scale = v.scale.unwrap_or(expected.abs());
            let same_run = reference.is_some_and(|r| r.values.contains(v));
            let stderr = if same_run {
                0.0
            } else {
                (v.stderr * v.stderr + ref_se * ref_se).sqrt() / scale
            };
            Row {
                family: family.name,
                setting,
                value,
                observable: v.observable,
                measured: v.mean,
                expected,
                error: (v.mean - expected) / scale,
                stderr,
                cost: sample.cost,
                status: "ok".into(),
            }
        })
        .collect()
}

/// `accuracy.csv`: one row per (setting, value, observable).
pub fn csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "family,setting,value,observable,measured,expected,error,stderr,noise_dominated,\
         cpu_s_per_sim_s,us_per_vertex_step,status\n",
    );
    for r in rows {
        s += &format!(
            "{},{},{:e},{},{:e},{:e},{:e},{:e},{},{:e},{:e},\"{}\"\n",
            r.family,
            r.setting.key(),
            r.value,
            r.observable,
            r.measured,
            r.expected,
            r.error,
            r.stderr,
            r.noise_dominated(),
            r.cost.cpu_per_sim_s(),
            r.cost.us_per_vertex_step(),
            r.status.replace('"', "'")
        );
    }
    s
}
