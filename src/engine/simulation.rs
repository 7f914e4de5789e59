//! [`Simulation`]: owns the world (the state) and the scratch of the stepper, and advances it.

use super::coupling::{
    branch_couplings, BranchConstants, Candidate, ContactSearch, Coupling, StericConstants,
};
use super::crossings::Crossings;
use super::growth::{averaged_load, load_memory, next_vertex_count, resample, MIN_LENGTH};
use super::lid::LidControl;
use super::mechanics::{
    Candidates, FilamentInput, Mechanics, MechanicsOutcome, StepConstants, LENGTH_TOLERANCE,
};
use super::nucleation::{self, BottomSegments};
use super::warm_start;
use crate::error::NumericsError;
use crate::model::{Filament, World};
use crate::physics::confinement::Walls;
use crate::physics::constraints::{restore_lengths, ConstraintWorkspace};
use crate::physics::{drag, ratchet};
use crate::scene::{LidMode, Scene};
use crate::solver::cg::CgParams;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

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
    /// σ_top of the last step (Pa).
    pub lid_stress: f64,
    /// σ_bottom of the last step (Pa).
    pub bottom_stress: f64,
    /// Γ(t) = Σ Γ(ℓ_i) (pN·s/µm), Eq. (4).
    pub drag: f64,
    /// Free nucleators (FF).
    pub nucleators_free: u64,
    /// Bound nucleators without a daughter (AF).
    pub nucleators_bound: u64,
    /// Bound nucleators with a daughter (AA).
    pub nucleators_branched: u64,
    /// Mean σ_top over the steps since the last sample (Pa): the load the network felt.
    pub lid_stress_mean: f64,
    /// Mean σ_bottom over the steps since the last sample (Pa).
    pub bottom_stress_mean: f64,
    /// Steric pairs that passed through each other since the last sample
    /// ([`super::crossings`]); `None` without `output.crossings`.
    pub crossings: Option<u64>,
}

/// Sums over the steps since the last sample, for the interval columns of `timeseries.csv`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct SampleWindow {
    /// Steps summed.
    pub steps: u64,
    /// Σ σ_top (Pa).
    pub lid_stress: f64,
    /// Σ σ_bottom (Pa).
    pub bottom_stress: f64,
    /// Crossings.
    pub crossings: u64,
    /// Its row is written: the next step starts a new interval (until then the observables
    /// still show this one's means).
    #[serde(default)]
    pub closed: bool,
}

/// Health and cost counters over the whole run (reported in `summary.json`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Counters {
    /// Steps taken.
    pub steps: u64,
    /// Linear solves of the whole system (1 per step + contact re-solves).
    pub solves: u64,
    /// Conjugate-gradient iterations, all solves.
    pub cg_iterations: u64,
    /// Most CG iterations in one step.
    pub max_cg_iterations_per_step: u32,
    /// Largest final relative CG residual.
    pub max_cg_residual: f64,
    /// Active couplings (steric contacts and branch springs) summed over steps.
    pub active_couplings: u64,
    /// Filament-steps (one filament advanced by one step).
    pub filament_steps: u64,
    /// Steps whose contact set had not settled after the last allowed solve.
    pub unsettled_contacts: u64,
    /// Vertex-steps (one vertex advanced by one step).
    pub vertex_steps: u64,
    /// Most solves one step needed (contact re-solves).
    pub max_solves_per_step: u32,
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
    /// Steric segment grids built (0 without `[steric]`).
    pub grid_builds: u64,
    /// Steps that ran the nucleator stage (0 without `[nucleators]`).
    pub nucleator_updates: u64,
    /// Steps at which the AFM moved the lid (0 without `[lid]`).
    pub lid_updates: u64,
    /// Steric pairs that passed through each other within a step ([`super::crossings`]); 0
    /// without `output.crossings`.
    #[serde(default)]
    pub crossings: u64,
}

/// What one step measured.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// σ_top at the end-of-step positions (Pa): with `lid.control = "afm"` the controller's
    /// input, measured before the lid moves; with `"force"` the load where the lid settled.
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
    steric: Option<StericConstants>,
    branches: Option<BranchConstants>,
    lid: Option<LidControl>,
    mechanics: Mechanics,
    contacts: ContactSearch,
    couplings: Vec<Coupling>,
    /// The steric contacts of the step's search lead `couplings`: this many.
    steric_contacts: usize,
    /// Per coupling of the step, where its solve starts (`solver.warm_start`).
    warm: Vec<[f64; 3]>,
    /// Scratch of the warm start's lookup.
    warm_index: Vec<u32>,
    candidates: Vec<Candidate>,
    bottom: BottomSegments,
    /// Per vertex, the steric contact force at the end of the step (pN), filled at the plus
    /// ends only (the growth law's load), and which vertices are plus ends.
    tip_contact: Vec<Vector3<f64>>,
    plus_end: Vec<bool>,
    spare: Vec<Vector3<f64>>,
    /// Scratch of `grow`, kept to reuse its storage: plus-end loads and the next filament list.
    loads: Vec<f64>,
    spare_filaments: Vec<Filament>,
    constraints: ConstraintWorkspace,
    pool: Option<rayon::ThreadPool>,
    last: StepReport,
    window: SampleWindow,
    /// Scratch of the crossing count.
    crossings: Crossings,
    /// Scratch of the force-controlled lid.
    lid_scratch: Vec<f64>,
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
                + scene.steric.as_ref().map_or(0.0, |s| s.stiffness)
                + scene.nucleators.as_ref().map_or(0.0, |n| n.link_stiffness),
            cg: CgParams {
                tolerance: scene.solver.tolerance,
                max_iterations: scene.solver.max_iterations,
            },
            brownian_tolerance: scene.solver.brownian_tolerance,
            relaxation: scene.solver.relaxation,
        };
        let steric = scene.steric.as_ref().map(|st| StericConstants {
            stiffness: st.stiffness,
            contact: 2.0 * scene.filament.radius,
            // contacts that form within a step join through re-solves, and every pair within
            // reach is checked for crossings
            margin: if scene.solver.contact_iterations > 1 || scene.output.crossings {
                steric_margin(&scene)
            } else {
                0.0
            },
        });
        let branches = scene.nucleators.as_ref().map(|n| BranchConstants {
            link_stiffness: n.link_stiffness,
            angular_stiffness: n.angular_stiffness,
            angle: n.branch_angle.to_radians(),
        });
        let lid = match (&scene.lid, &scene.piston) {
            (Some(l), Some(p)) => Some(LidControl {
                target_stress: l.stress,
                mode: l.control,
                attenuation: l.attenuation,
                max_step: l.max_step,
                drag: l.drag,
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
            steric,
            branches,
            lid,
            mechanics: Mechanics::default(),
            contacts: ContactSearch::default(),
            couplings: Vec::new(),
            steric_contacts: 0,
            warm: Vec::new(),
            warm_index: Vec::new(),
            candidates: Vec::new(),
            bottom: BottomSegments::default(),
            tip_contact: Vec::new(),
            plus_end: Vec::new(),
            spare: Vec::new(),
            loads: Vec::new(),
            spare_filaments: Vec::new(),
            constraints: ConstraintWorkspace::default(),
            pool,
            last: StepReport::default(),
            window: SampleWindow::default(),
            crossings: Crossings::default(),
            lid_scratch: Vec::new(),
            counters: Counters::default(),
        };
        sim.last = sim.measure_walls();
        sim
    }

    /// Continues from a checkpoint: the world plus the state outside it that decides future
    /// outputs (the counters of `summary.json`, the wall stresses of the last step, which
    /// were measured before the lid moved and so cannot be recomputed, and the sums of the
    /// sample interval under way).
    pub fn from_state(
        scene: Scene,
        world: World,
        counters: Counters,
        last: StepReport,
        window: SampleWindow,
    ) -> Simulation {
        let mut sim = Self::from_world(scene, world);
        sim.counters = counters;
        sim.last = last;
        sim.window = window;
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

    /// The sums of the sample interval under way.
    pub fn sample_window(&self) -> SampleWindow {
        self.window
    }

    /// Closes the sample interval under way (its row of `timeseries.csv` is written): the next
    /// step starts a new one.
    pub fn close_sample_window(&mut self) {
        self.window.closed = true;
    }

    /// The constants the next step's mechanics will use (the walls at the current lid height),
    /// for benches and tools that drive [`Mechanics`] themselves.
    pub fn step_constants(&self) -> StepConstants {
        StepConstants {
            walls: self.walls(),
            ..self.constants
        }
    }

    /// The steric settings the next step's contact search will use (`None` without
    /// `[steric]`), for benches and tools that call [`ContactSearch::steric_couplings`]
    /// themselves.
    pub fn steric_constants(&self) -> Option<StericConstants> {
        self.steric
    }

    fn walls(&self) -> Option<Walls> {
        self.constants.walls.map(|w| Walls {
            lid: self.world.lid_height.unwrap_or(w.lid),
            ..w
        })
    }

    /// Advances the state by one time step.
    pub fn step(&mut self) -> Result<StepReport, NumericsError> {
        if self.window.closed {
            self.window = SampleWindow::default();
        }
        self.constants.walls = self.walls();
        let time = self.time();
        if nucleation::step(&mut self.world, &self.scene, time, &mut self.bottom) {
            self.counters.nucleator_updates += 1;
        }
        let outcome = self.mechanics();
        self.check_health(&outcome)?;
        self.count_crossings();
        self.grow();
        // the lid measures after growth, so it follows what the plus ends just added and a
        // tip pushing it feels σ0·S, not σ0·S + α·K·v·dt (see engine::lid)
        let mut report = self.measure_walls();
        if let (Some(lid), Some(h)) = (self.lid, self.world.lid_height) {
            let m = match lid.mode {
                LidMode::Afm => lid.afm_move(h, report.lid_stress),
                LidMode::Force => lid.force_move(
                    h,
                    self.scene.run.dt,
                    self.world.positions.iter().map(|x| x.z),
                    &mut self.lid_scratch,
                ),
            };
            self.counters.lid_clipped_steps += m.clipped as u64;
            self.counters.lid_floor_steps += m.floored as u64;
            self.world.lid_height = Some(m.height);
            self.counters.lid_updates += 1;
            // the force lid's load on the network is the wall force where it settled (the AFM
            // reports what it measured before moving)
            if lid.mode == LidMode::Force {
                report = self.measure_walls();
            }
        }
        self.last = report;
        self.window.steps += 1;
        self.window.lid_stress += report.lid_stress;
        self.window.bottom_stress += report.bottom_stress;
        self.world.step += 1;
        Ok(report)
    }

    /// Counts the steric pairs of the step that passed through each other in its mechanics.
    fn count_crossings(&mut self) {
        let Some(st) = &self.steric else { return };
        if !self.scene.output.crossings {
            return;
        }
        let n = self.crossings.count(
            self.mechanics.start_positions(),
            &self.world,
            &self.couplings[..self.steric_contacts],
            &self.candidates,
            st.contact + st.margin,
        );
        self.counters.crossings += n;
        self.window.crossings += n;
    }

    fn mechanics(&mut self) -> MechanicsOutcome {
        let c = self.constants;
        let pool = self.pool.as_ref();
        let inputs = self.world.filaments.iter_mut().map(FilamentInput::of);
        self.mechanics
            .prepare(&self.world.positions, inputs, &c, pool);
        self.couplings.clear();
        self.candidates.clear();
        if let Some(st) = &self.steric {
            self.counters.grid_builds += 1;
            self.contacts.steric_couplings(
                &self.world,
                st,
                self.mechanics.pinned(),
                &mut self.couplings,
                &mut self.candidates,
                pool,
            );
        }
        self.steric_contacts = self.couplings.len();
        if let Some(b) = &self.branches {
            branch_couplings(&self.world, b, &mut self.couplings);
        }
        let candidates = Candidates {
            list: &self.candidates,
            stiffness: self.steric.map_or(0.0, |s| s.stiffness),
            contact: self.steric.map_or(0.0, |s| s.contact),
        };
        let warm_start = self.scene.solver.warm_start;
        if warm_start {
            warm_start::recall(
                &self.world.contact_forces,
                &self.couplings,
                &self.world.filaments,
                &mut self.warm,
                &mut self.warm_index,
                pool,
            );
        }
        let out = self.mechanics.solve(
            &mut self.world.positions,
            &mut self.couplings,
            candidates,
            if warm_start { &self.warm } else { &[] },
            &c,
            pool,
        );
        if warm_start {
            warm_start::remember(
                &mut self.world.contact_forces,
                &self.couplings,
                self.mechanics.coupling_forces(),
                &self.world.filaments,
                pool,
            );
        } else {
            self.world.contact_forces.clear();
        }
        // contact forces on the plus ends at the end of the step, for the growth law (only
        // the contacts that touch a plus end are evaluated; the other vertices keep 0)
        let nv = self.world.positions.len();
        self.tip_contact.clear();
        self.tip_contact.resize(nv, Vector3::zeros());
        self.plus_end.clear();
        self.plus_end.resize(nv, false);
        for f in &self.world.filaments {
            self.plus_end[f.range().end - 1] = true;
        }
        let dx = self.mechanics.displacements();
        let touches_tip = |cp: &Coupling| {
            cp.vertex[..cp.len as usize]
                .iter()
                .any(|&v| self.plus_end[v as usize])
        };
        for cp in self
            .couplings
            .iter()
            .filter(|c| c.active && c.unilateral && touches_tip(c))
        {
            let r = cp.residual_after(dx);
            for a in 0..cp.len as usize {
                self.tip_contact[cp.vertex[a] as usize] -= cp.grad[a] * (cp.k * r);
            }
        }
        out
    }

    fn check_health(&mut self, o: &MechanicsOutcome) -> Result<(), NumericsError> {
        let dt = self.scene.run.dt;
        let (time, step) = (self.time(), self.world.step);
        let id_of = |fi: u32| self.world.filaments.get(fi as usize).map_or(0, |f| f.id);
        let fail = |fi: u32, what: String, cause: &str| NumericsError::Unstable {
            time,
            step,
            filament: id_of(fi),
            what,
            cause: cause.to_string(),
            suggested_dt: dt / 10.0,
        };
        let c = &mut self.counters;
        c.steps += 1;
        c.solves += o.solves as u64;
        c.cg_iterations += o.cg_iterations as u64;
        c.max_cg_iterations_per_step = c.max_cg_iterations_per_step.max(o.cg_iterations);
        c.max_cg_residual = c.max_cg_residual.max(o.cg_residual);
        c.active_couplings += o.active_couplings as u64;
        c.filament_steps += self.world.filaments.len() as u64;
        c.vertex_steps += self.world.positions.len() as u64;
        c.max_solves_per_step = c.max_solves_per_step.max(o.solves);
        c.unsettled_contacts += o.contacts_unsettled as u64;
        if let Some(fi) = o.not_positive_definite {
            return Err(fail(
                fi,
                "the implicit matrix is not positive definite".into(),
                "a stiffness is negative or not finite",
            ));
        }
        if o.cg_failed {
            return Err(NumericsError::NoConvergence {
                time,
                step,
                iterations: o.cg_iterations,
                residual: o.cg_residual,
                tolerance: self.scene.solver.tolerance,
            });
        }
        let finite = self
            .world
            .positions
            .iter()
            .all(|p| p.iter().all(|x| x.is_finite()));
        if !finite || !o.max_displacement.is_finite() {
            return Err(fail(
                o.max_displacement_filament,
                "a vertex position is not finite".into(),
                "forces too large for the time step",
            ));
        }
        if o.max_displacement > RUNAWAY_DISPLACEMENT {
            return Err(fail(
                o.max_displacement_filament,
                format!("a vertex moved {:.3} µm in one step", o.max_displacement),
                "forces too large for the time step (stiff contacts or walls)",
            ));
        }
        if o.length_error > 1e-6 {
            return Err(fail(
                o.max_displacement_filament,
                format!(
                    "segment lengths off by {:.2e} after restoration",
                    o.length_error
                ),
                "a filament bent by more than its segment within one step",
            ));
        }
        let c = &mut self.counters;
        c.max_length_error = c.max_length_error.max(o.length_error);
        c.max_displacement = c.max_displacement.max(o.max_displacement);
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
        let w = self.walls().unwrap_or(Walls {
            radius: f64::INFINITY,
            lid: f64::INFINITY,
            stiffness: 0.0,
        });
        let r = f.range();
        let tip = self.world.positions[r.end - 1];
        let prev = self.world.positions[r.end - 2];
        let d = tip - prev;
        let len = d.norm();
        if len == 0.0 {
            return 0.0;
        }
        let contact = self.tip_contact.get(r.end - 1).copied().unwrap_or_default();
        (-(w.force(&tip) + contact).dot(&(d / len))).max(0.0)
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
        let memory = load_memory(self.scene.medium.kt, f0, v0);
        let mut loads = std::mem::take(&mut self.loads);
        loads.clear();
        loads.extend(self.world.filaments.iter().map(|f| {
            if f.capped {
                0.0
            } else {
                self.plus_end_load(f)
            }
        }));
        let mut spare = std::mem::take(&mut self.spare);
        spare.clear();
        let mut removed = 0;
        let mut kept = std::mem::take(&mut self.spare_filaments);
        kept.clear();
        let mut old = std::mem::take(&mut self.world.filaments);
        for (mut f, &load) in old.drain(..).zip(&loads) {
            let pos = &self.world.positions[f.range()];
            if f.capped {
                spare.extend_from_slice(pos);
                kept.push(f);
                continue;
            }
            f.growth_load = averaged_load(f.growth_load, load, dt, memory);
            let v = ratchet::growth_speed(f.growth_load, v0, vdep, f0);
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
        self.spare_filaments = old;
        self.loads = loads;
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
        let nuc = nucleation::counts(w);
        let drag_total = w
            .filaments
            .iter()
            .map(|f| drag::filament_drag(f.length, fp.radius, self.scene.medium.viscosity))
            .fold(0.0, |a, g| a + g); // +0 without filaments (a sum of none is −0)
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
            nucleators_free: nuc.0,
            nucleators_bound: nuc.1,
            nucleators_branched: nuc.2,
            // the row of t = 0 (no step yet) shows the instant
            lid_stress_mean: match self.window.steps {
                0 => self.last.lid_stress,
                n => self.window.lid_stress / n as f64,
            },
            bottom_stress_mean: match self.window.steps {
                0 => self.last.bottom_stress,
                n => self.window.bottom_stress / n as f64,
            },
            crossings: self.scene.output.crossings.then_some(self.window.crossings),
        }
    }
}

/// Steric search margin beyond 2r (µm): three standard deviations of the one-step relative
/// displacement, along their contact normal, of the ends of two ℓ_m filaments, so that contacts
/// forming within a step are seen (docs/method.md §8.3).
///
/// An end of a free filament moves by its rigid-body translation (variance 2kT·dt/Γ(ℓ_m) per
/// coordinate, (7.4 nm)² at the reference values) plus its rotation about the centre (variance
/// (ℓ_m/2)²·2D_r·dt per transverse coordinate, with the bead-model D_r = kT/(γ_v·Σ s_i²) =
/// 6.13 rad²/s: (11.7 nm)²); two independent ends approach by √2 times that:
/// margin = 3·√2·13.9 nm = 59 nm. The translation alone (7.4 nm, 22 nm margin) misses the
/// rotation: pairs starting 32–42 nm apart were seen overlapping by up to 7.4 nm one step
/// later, and filaments passed through each other (validation/network.rs).
pub fn steric_margin(scene: &Scene) -> f64 {
    let f = &scene.filament;
    let len = if f.max_length.is_finite() {
        f.max_length
    } else {
        0.3
    };
    let (kt, dt) = (scene.medium.kt, scene.run.dt);
    let n = crate::model::filament::vertices_for(len, f.segmentation);
    let gamma = drag::filament_drag(len, f.radius, scene.medium.viscosity);
    let gamma_v = gamma / n as f64;
    let b = len / (n - 1) as f64;
    let nf = n as f64;
    let second_moment = b * b * nf * (nf * nf - 1.0) / 12.0; // Σ s_i² about the centre
    let rotation = kt / (gamma_v * second_moment);
    let end = 2.0 * kt * dt / gamma + (len / 2.0).powi(2) * 2.0 * rotation * dt;
    (3.0 * std::f64::consts::SQRT_2 * end.sqrt()).max(f.radius)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference scene: 3·√2·√((7.43 nm)² + (11.74 nm)²) = 58.9 nm.
    #[test]
    fn steric_margin_of_the_reference_scene() {
        let (scene, _) = Scene::from_toml_str("[piston]\n[steric]\n", "t").unwrap();
        let m = steric_margin(&scene);
        assert!((m - 0.0589).abs() < 2e-4, "{m}");
    }

    /// The contact-space solve meets the solver tolerance with the full operator (blocks plus
    /// every coupling) at the last solve of every step. Checked on a small branched network
    /// with steric contacts (seeded), on steps with branch junctions alone and on steps with
    /// junctions and steric contacts together.
    #[test]
    fn every_solve_meets_the_tolerance_with_the_full_operator() {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/piston.toml"))
                .unwrap();
        let set = [
            "piston.radius=0.2".to_string(),
            "run.seed=11".to_string(),
            "solver.tolerance=1e-8".to_string(),
        ];
        let (scene, _) = Scene::from_toml_with_overrides(&text, "piston.toml", &set).unwrap();
        let mut sim = Simulation::new(scene);
        let (mut with_steric, mut branches_only) = (0, 0);
        for _ in 0..400 {
            sim.step().unwrap();
            let r = sim.mechanics.true_relative_residual(&sim.couplings);
            assert!(r < 1e-7, "step {}: true residual {r:e}", sim.world.step);
            let active = |unilateral: bool| {
                sim.couplings
                    .iter()
                    .any(|c| c.active && c.unilateral == unilateral)
            };
            if active(true) {
                with_steric += 1;
            } else if active(false) {
                branches_only += 1;
            }
        }
        assert!(
            with_steric > 0 && branches_only > 0,
            "{with_steric} {branches_only}"
        );
    }
}
