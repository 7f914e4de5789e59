//! [`Simulation`]: owns the world (the state) and the scratch of the stepper, and advances it.

use super::growth::{next_vertex_count, resample, MIN_LENGTH};
use super::lid::LidControl;
use super::mechanics::{
    step_filament, FilamentScratch, FilamentStep, StepConstants, LENGTH_TOLERANCE,
};
use crate::error::NumericsError;
use crate::model::{Filament, World};
use crate::physics::confinement::Walls;
use crate::physics::constraints::{restore_lengths, ConstraintWorkspace};
use crate::physics::{drag, ratchet};
use crate::scene::Scene;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;

/// A vertex moving further than this in one step (µm) means the run went unstable.
pub const RUNAWAY_DISPLACEMENT: f64 = 1.0;

/// One row of `timeseries.csv`: the observables of the seed paper at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Observables {
    /// Simulated time (s).
    pub time: f64,
    /// Lid position h(t), or the network top without a lid (µm).
    pub height: f64,
    /// Number of filaments N(t).
    pub filaments: u64,
    /// Total filament length (µm).
    pub polymer_length: f64,
    /// Mean filament length (µm), 0 without filaments.
    pub mean_length: f64,
    /// polymer_length/(S·h) (µm⁻²), 0 without a piston.
    pub density: f64,
    /// σ_top (Pa).
    pub lid_stress: f64,
    /// σ_bottom (Pa).
    pub bottom_stress: f64,
    /// Γ(t) = Σ Γ(ℓ_i) (pN·s/µm), Eq. (4).
    pub drag: f64,
    /// Free nucleators (FF).
    pub nucleators_free: u64,
    /// Bound nucleators without a daughter (AF).
    pub nucleators_bound: u64,
    /// Bound nucleators with a daughter (AA).
    pub nucleators_branched: u64,
}

/// Health and cost counters over the whole run (reported in `summary.json`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Counters {
    /// Filament block solves, all steps.
    pub block_solves: u64,
    /// Filament-steps (one filament advanced by one step).
    pub filament_steps: u64,
    /// Vertex-steps (one vertex advanced by one step).
    pub vertex_steps: u64,
    /// Most solves one filament needed in one step (contact re-solves).
    pub max_solves_per_step: u32,
    /// Filament-steps whose wall-contact set had not settled after the last allowed solve.
    pub unsettled_contacts: u64,
    /// Largest relative segment-length error after restoration.
    pub max_length_error: f64,
    /// Largest single-step vertex displacement (µm).
    pub max_displacement: f64,
    /// Filaments removed because they shrank to nothing.
    pub filaments_removed: u64,
    /// Steps at which the lid move was clipped at lid.max_step.
    pub lid_clipped_steps: u64,
    /// Steps at which the lid sat at its floor l_eq.
    pub lid_floor_steps: u64,
}

/// What one step measured.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepReport {
    /// σ_top at the end-of-step positions (Pa).
    pub lid_stress: f64,
    /// σ_bottom at the end-of-step positions (Pa).
    pub bottom_stress: f64,
}

/// A running simulation: scene, state, scratch.
pub struct Simulation {
    scene: Scene,
    /// The state; everything else can be rebuilt from the scene and this.
    pub world: World,
    constants: StepConstants,
    lid: Option<LidControl>,
    scratch: Vec<FilamentScratch>,
    spare: Vec<Vector3<f64>>,
    constraints: ConstraintWorkspace,
    pool: Option<rayon::ThreadPool>,
    last: StepReport,
    counters: Counters,
}

impl Simulation {
    /// Sets up the initial state of a validated scene.
    pub fn new(scene: Scene) -> Simulation {
        let world = super::setup::initial_world(&scene);
        Self::from_world(scene, world)
    }

    /// Continues from a given state (used by checkpoints and tests).
    pub fn from_world(scene: Scene, world: World) -> Simulation {
        let walls = scene.piston.as_ref().map(|p| Walls {
            radius: p.radius,
            lid: world.lid_height.unwrap_or(p.initial_height),
            stiffness: p.confine_stiffness,
        });
        let constants = StepConstants {
            dt: scene.run.dt,
            kt: scene.medium.kt,
            viscosity: scene.medium.viscosity,
            radius: scene.filament.radius,
            rigidity: scene.filament.rigidity,
            walls,
            contact_iterations: scene.solver.contact_iterations,
            contact_stiffness: walls.map_or(0.0, |w| w.stiffness)
                + scene.steric.as_ref().map_or(0.0, |s| s.stiffness),
        };
        let lid = match (&scene.lid, &scene.piston) {
            (Some(l), Some(p)) => Some(LidControl {
                target_stress: l.stress,
                attenuation: l.attenuation,
                max_step: l.max_step,
                floor: p.initial_height,
                area: p.area(),
                stiffness: p.confine_stiffness,
            }),
            _ => None,
        };
        let threads = match scene.run.threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            t => t as usize,
        };
        let pool = (threads > 1).then(|| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("thread pool")
        });
        let mut sim = Simulation {
            scene,
            world,
            constants,
            lid,
            scratch: Vec::new(),
            spare: Vec::new(),
            constraints: ConstraintWorkspace::default(),
            pool,
            last: StepReport::default(),
            counters: Counters::default(),
        };
        sim.last = sim.measure_walls();
        sim
    }

    /// The scene being run.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.world.step as f64 * self.scene.run.dt
    }

    /// Counters so far.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// What the last step measured.
    pub fn last_report(&self) -> StepReport {
        self.last
    }

    fn walls(&self) -> Option<Walls> {
        self.constants.walls.map(|w| Walls {
            lid: self.world.lid_height.unwrap_or(w.lid),
            ..w
        })
    }

    /// Advances the state by one time step.
    pub fn step(&mut self) -> Result<StepReport, NumericsError> {
        self.constants.walls = self.walls();
        let outcomes = self.mechanics();
        self.check_health(&outcomes)?;
        let report = self.measure_walls();
        self.last = report;
        self.grow();
        if let (Some(lid), Some(h)) = (&self.lid, self.world.lid_height) {
            let next = lid.next_height(h, report.lid_stress);
            let raw = h + (report.lid_stress - lid.target_stress) * lid.area
                / (lid.attenuation * lid.stiffness);
            if (raw - h).abs() > lid.max_step {
                self.counters.lid_clipped_steps += 1;
            }
            if next == lid.floor {
                self.counters.lid_floor_steps += 1;
            }
            self.world.lid_height = Some(next);
        }
        self.world.step += 1;
        Ok(report)
    }

    fn mechanics(&mut self) -> Vec<FilamentStep> {
        let n = self.world.filaments.len();
        if self.scratch.len() < n {
            self.scratch.resize_with(n, FilamentScratch::default);
        }
        let c = self.constants;
        let mut slices: Vec<&mut [Vector3<f64>]> = Vec::with_capacity(n);
        let mut rest: &mut [Vector3<f64>] = &mut self.world.positions;
        for f in &self.world.filaments {
            let (head, tail) = std::mem::take(&mut rest).split_at_mut(f.vertex_count as usize);
            slices.push(head);
            rest = tail;
        }
        let work = |(f, (pos, s)): (&mut Filament, (&mut [Vector3<f64>], &mut FilamentScratch))| {
            let fixed = f.fixed_vertices();
            step_filament(pos, f.length, fixed, &mut f.noise, &c, s)
        };
        let jobs = self
            .world
            .filaments
            .iter_mut()
            .zip(slices.into_iter().zip(self.scratch.iter_mut()));
        match &self.pool {
            None => jobs.map(work).collect(),
            Some(pool) => {
                let jobs: Vec<_> = jobs.collect();
                pool.install(|| jobs.into_par_iter().map(work).collect())
            }
        }
    }

    fn check_health(&mut self, outcomes: &[FilamentStep]) -> Result<(), NumericsError> {
        let dt = self.scene.run.dt;
        let (time, step) = (self.time(), self.world.step);
        let fail = |f: &Filament, what: String, cause: &str| NumericsError::Unstable {
            time,
            step,
            filament: f.id,
            what,
            cause: cause.to_string(),
            suggested_dt: dt / 10.0,
        };
        for (f, o) in self.world.filaments.iter().zip(outcomes) {
            let c = &mut self.counters;
            c.block_solves += o.solves as u64;
            c.filament_steps += 1;
            c.vertex_steps += f.vertex_count as u64;
            c.max_solves_per_step = c.max_solves_per_step.max(o.solves);
            c.unsettled_contacts += o.contacts_unsettled as u64;
            if o.not_positive_definite {
                return Err(fail(f, "the implicit matrix is not positive definite".into(),
                    "a stiffness is negative or not finite"));
            }
            let finite = self.world.positions[f.range()]
                .iter()
                .all(|p| p.iter().all(|x| x.is_finite()));
            if !finite || !o.max_displacement.is_finite() {
                return Err(fail(f, "a vertex position is not finite".into(),
                    "forces too large for the time step"));
            }
            if o.max_displacement > RUNAWAY_DISPLACEMENT {
                return Err(fail(
                    f,
                    format!("a vertex moved {:.3} µm in one step", o.max_displacement),
                    "forces too large for the time step (stiff contacts or walls)",
                ));
            }
            if o.length_error > 1e-6 {
                return Err(fail(
                    f,
                    format!("segment lengths off by {:.2e} after restoration", o.length_error),
                    "the filament bent by more than its segment within one step",
                ));
            }
            c.max_length_error = c.max_length_error.max(o.length_error);
            c.max_displacement = c.max_displacement.max(o.max_displacement);
        }
        Ok(())
    }

    /// σ_top and σ_bottom from the wall forces at the current positions.
    fn measure_walls(&self) -> StepReport {
        let (Some(w), Some(p)) = (self.walls(), &self.scene.piston) else {
            return StepReport::default();
        };
        let (mut top, mut bottom) = (0.0, 0.0);
        for x in &self.world.positions {
            if x.z > w.lid {
                top += w.stiffness * (x.z - w.lid);
            }
            if x.z < 0.0 {
                bottom += w.stiffness * (-x.z);
            }
        }
        StepReport {
            lid_stress: top / p.area(),
            bottom_stress: bottom / p.area(),
        }
    }

    /// Opposing load on the plus end of `f` (pN): the wall force on the tip vertex projected on
    /// the end direction, counted when it pushes the tip back.
    pub fn plus_end_load(&self, f: &Filament) -> f64 {
        let Some(w) = self.walls() else { return 0.0 };
        let r = f.range();
        let tip = self.world.positions[r.end - 1];
        let prev = self.world.positions[r.end - 2];
        let d = tip - prev;
        let len = d.norm();
        if len == 0.0 {
            return 0.0;
        }
        (-w.force(&tip).dot(&(d / len))).max(0.0)
    }

    fn grow(&mut self) {
        let fp = &self.scene.filament;
        if fp.growth_speed == 0.0 && fp.depolymerization_speed == 0.0 {
            return;
        }
        let dt = self.scene.run.dt;
        let (v0, vdep, f0, lmax, ds) = (
            fp.growth_speed,
            fp.depolymerization_speed,
            fp.f0(),
            fp.max_length,
            fp.segmentation,
        );
        let loads: Vec<f64> = self
            .world
            .filaments
            .iter()
            .map(|f| if f.capped { 0.0 } else { self.plus_end_load(f) })
            .collect();
        let mut spare = std::mem::take(&mut self.spare);
        spare.clear();
        let mut removed = 0;
        let old = std::mem::take(&mut self.world.filaments);
        let mut kept = Vec::with_capacity(old.len());
        for (mut f, load) in old.into_iter().zip(loads) {
            let pos = &self.world.positions[f.range()];
            if f.capped {
                spare.extend_from_slice(pos);
                kept.push(f);
                continue;
            }
            let v = ratchet::growth_speed(load, v0, vdep, f0);
            let mut new_len = f.length + v * dt;
            if new_len >= lmax {
                new_len = lmax;
                f.capped = true;
            }
            if new_len < MIN_LENGTH {
                removed += 1;
                continue;
            }
            let count = next_vertex_count(f.vertex_count, new_len, ds);
            let start = spare.len();
            resample(pos, f.length, new_len, count, f.anchor, &mut spare);
            // Interpolating along a bent chain puts the new vertices closer than their arc
            // spacing (chords cut corners); put every segment back at new_len/(count − 1) so
            // the state keeps the invariant of `Filament` (and the contour keeps its length).
            restore_lengths(
                &mut spare[start..],
                new_len / (count - 1) as f64,
                f.fixed_vertices(),
                LENGTH_TOLERANCE,
                20,
                &mut self.constraints,
            );
            f.length = new_len;
            f.vertex_count = count;
            kept.push(f);
        }
        self.world.filaments = kept;
        std::mem::swap(&mut self.world.positions, &mut spare);
        self.spare = spare;
        self.world.reindex();
        self.counters.filaments_removed += removed;
    }

    /// The observables of `timeseries.csv` now.
    pub fn observables(&self) -> Observables {
        let w = &self.world;
        let fp = &self.scene.filament;
        let polymer = w.polymer_length();
        let n = w.filaments.len() as u64;
        let height = match (&self.scene.lid, w.lid_height) {
            (Some(_), Some(h)) => h,
            _ => w.top(),
        };
        let density = match &self.scene.piston {
            Some(p) if height > 0.0 => polymer / (p.area() * height),
            _ => 0.0,
        };
        let drag_total = w
            .filaments
            .iter()
            .map(|f| drag::filament_drag(f.length, fp.radius, self.scene.medium.viscosity))
            .sum();
        Observables {
            time: self.time(),
            height,
            filaments: n,
            polymer_length: polymer,
            mean_length: if n > 0 { polymer / n as f64 } else { 0.0 },
            density,
            lid_stress: self.last.lid_stress,
            bottom_stress: self.last.bottom_stress,
            drag: drag_total,
            nucleators_free: 0,
            nucleators_bound: 0,
            nucleators_branched: 0,
        }
    }
}
