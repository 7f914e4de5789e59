//! The scene file: every key of `docs/scene.md`, with units,
//! defaults, parsing and validation.
//!
//! Units are fixed: µm, s, pN (so stress in Pa = pN/µm², stiffness in pN/µm, rigidity in
//! pN·µm², viscosity in pN·s/µm²). A section that is absent switches its physics off.

pub mod limits;
mod overrides;
pub mod stability;
mod validate;

pub use overrides::apply_override;
pub use validate::Warning;

use crate::error::SceneError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A complete scene. Parse it with [`Scene::from_toml_str`] or [`Scene::load`]; both validate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Version of actinet that resolved this scene (informational; written into `scene.toml`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actinet_version: Option<String>,
    #[serde(default)]
    pub run: RunParams,
    #[serde(default)]
    pub medium: Medium,
    #[serde(default)]
    pub solver: SolverParams,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub piston: Option<Piston>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lid: Option<Lid>,
    #[serde(default)]
    pub filament: FilamentParams,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub filaments: Vec<InitialFilament>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steric: Option<Steric>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nucleators: Option<Nucleators>,
    #[serde(default)]
    pub output: OutputParams,
}

/// Most worker threads a run may ask for (`run.threads`, `actinet resume --threads`).
pub const MAX_THREADS: u32 = 1024;

/// `[run]`: time stepping, seed and threads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunParams {
    /// Master seed; the run is a pure function of the scene and this seed.
    pub seed: Seed,
    /// Time step (s).
    pub dt: f64,
    /// Simulated time (s).
    pub duration: f64,
    /// Time between rows of `timeseries.csv` (s); an integer multiple of `dt`.
    pub sample_interval: f64,
    /// Worker threads, 0 = all cores. Results do not depend on it.
    pub threads: u32,
}

impl Default for RunParams {
    fn default() -> Self {
        RunParams {
            seed: Seed(1),
            dt: 0.0005,
            duration: 15.0,
            sample_interval: 0.01,
            threads: 1,
        }
    }
}

/// A u64 seed, written as a TOML integer (or a string of digits above 2^63 − 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Seed(pub u64);

impl Serialize for Seed {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.0 <= i64::MAX as u64 {
            s.serialize_i64(self.0 as i64)
        } else {
            s.serialize_str(&self.0.to_string())
        }
    }
}

impl<'de> Deserialize<'de> for Seed {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Int(i64),
            Text(String),
        }
        match Raw::deserialize(d)? {
            Raw::Int(i) if i >= 0 => Ok(Seed(i as u64)),
            Raw::Int(i) => Err(serde::de::Error::custom(format!(
                "run.seed = {i}: must be a non-negative integer (0 ..= 18446744073709551615)"
            ))),
            Raw::Text(t) => t.trim().parse::<u64>().map(Seed).map_err(|_| {
                serde::de::Error::custom(format!(
                    "run.seed = \"{t}\": must be an integer 0 ..= 18446744073709551615"
                ))
            }),
        }
    }
}

/// `[medium]`: the solvent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Medium {
    /// Dynamic viscosity η (pN·s/µm² = Pa·s).
    pub viscosity: f64,
    /// Thermal energy kT (pN·µm); 0 switches thermal noise off.
    #[serde(rename = "kT")]
    pub kt: f64,
}

impl Default for Medium {
    fn default() -> Self {
        Medium {
            viscosity: 0.1,
            kt: 0.0042,
        }
    }
}

/// `[solver]`: settings of the implicit step (project additions; docs/scene.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverParams {
    /// Relative residual ‖A·Δx − b‖₂ / ‖b‖₂ at which the preconditioned conjugate gradient stops.
    pub tolerance: f64,
    /// Most conjugate-gradient iterations per solve before the run stops with an error.
    pub max_iterations: u32,
    /// Most solves per step while the contact set (vertices touching a wall, touching steric
    /// pairs) changes within the step (1 = contacts fixed from start-of-step positions, as the
    /// C++ engine does). A dense network needs about 8 on average: with 4, the set was still
    /// changing after the last solve in 87% of the steps of validation/network.rs, and the
    /// contacts it missed let filaments pass through each other; 16 leaves < 0.5% unsettled.
    pub contact_iterations: u32,
    /// The C++ engine's criterion, as an alternative stop: a solve also ends once every
    /// coordinate's residual, as a displacement (r_i·dt/γ_i, µm), is below this fraction of
    /// the smallest Brownian displacement √(2kT·dt/γ) of any filament vertex. Absent = only
    /// `tolerance` (no effect at kT = 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub brownian_tolerance: Option<f64>,
    /// Relaxation ω of the symmetric block Gauss–Seidel preconditioner (block SSOR): the
    /// sweeps scale the other blocks' terms by ω. It changes only how fast a solve reaches its
    /// tolerance, not the tolerance. 1 = Gauss–Seidel; the default 0.7 takes 13–16 % fewer
    /// iterations on the reference network (BENCHMARKS.md).
    pub relaxation: f64,
    /// Start each step's solve from the couplings' forces at the end of the last step (a
    /// coupling new in the step starts from 0). It changes only where the conjugate gradient
    /// starts, not the tolerance it meets; false = every step starts from 0, as all did
    /// before this key existed (BENCHMARKS.md measures the difference).
    pub warm_start: bool,
}

impl Default for SolverParams {
    fn default() -> Self {
        SolverParams {
            tolerance: 1e-6,
            max_iterations: 500,
            contact_iterations: 16,
            brownian_tolerance: None,
            relaxation: 0.7,
            warm_start: true,
        }
    }
}

/// `[piston]`: the cylinder, axis z, bottom disk at z = 0. Absent = no confinement at all.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Piston {
    /// Radius R (µm); the lid and bottom area is S = πR².
    pub radius: f64,
    /// Lid height at t = 0 and the lowest the lid may go, l_eq (µm).
    pub initial_height: f64,
    /// K_confine of the quadratic wall, bottom and lid potential (pN/µm).
    pub confine_stiffness: f64,
}

impl Default for Piston {
    fn default() -> Self {
        Piston {
            radius: 0.5,
            initial_height: 0.1,
            confine_stiffness: 1000.0,
        }
    }
}

impl Piston {
    /// Lid and bottom area S = πR² (µm²).
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.radius * self.radius
    }
}

/// `[lid]`: the lid holding a constant stress σ0 on the network. Absent = the lid stays at
/// `piston.initial_height`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Lid {
    /// Target stress σ0 (Pa); 0 = free growth.
    pub stress: f64,
    /// How the lid moves: the supplement's AFM law or a force-loaded rigid body.
    pub control: LidMode,
    /// `afm`: α in δz = (σ_top − σ0)·S/(α·K_confine).
    pub attenuation: f64,
    /// `afm`: cap on the lid move per step, δz_max (µm).
    pub max_step: f64,
    /// `force`: the lid's drag coefficient ζ (pN·s/µm) in ζ·dz/dt = F_network − σ0·S.
    pub drag: f64,
}

/// `lid.control`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LidMode {
    /// The numerical AFM of the supplement: an integral controller on the measured σ_top,
    /// clipped at `lid.max_step` (engine::lid).
    Afm,
    /// A rigid lid loaded by σ0·S with drag `lid.drag`, its position solved implicitly
    /// against the network's wall forces each step, without a clip (engine::lid).
    Force,
}

impl Default for Lid {
    fn default() -> Self {
        Lid {
            stress: 636.6,
            control: LidMode::Afm,
            attenuation: 1.0,
            max_step: 0.002,
            drag: 0.01,
        }
    }
}

/// `[filament]`: properties shared by all filaments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilamentParams {
    /// Bending rigidity κ (pN·µm²).
    pub rigidity: f64,
    /// Filament radius r (µm): steric contact at 2r, and the drag formula.
    pub radius: f64,
    /// Target distance between vertices (µm).
    pub segmentation: f64,
    /// ℓ_m (µm): a filament reaching it is capped (neither grows nor shrinks). `inf` allowed.
    pub max_length: f64,
    /// v0, unloaded assembly speed (µm/s).
    pub growth_speed: f64,
    /// v_dep, force-independent disassembly speed (µm/s).
    pub depolymerization_speed: f64,
    /// f0 in v = v0·exp(−f/f0) − v_dep (pN); `inf` = no force dependence.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub growth_force: Option<f64>,
    /// Alternative to `growth_force`: f_s = f0·ln(v0/v_dep) (pN). Resolved into `growth_force`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stall_force: Option<f64>,
    /// Filaments of length ℓ_m placed at random in the piston at t = 0.
    pub initial_count: u32,
}

impl Default for FilamentParams {
    fn default() -> Self {
        FilamentParams {
            rigidity: 0.04,
            radius: 0.005,
            segmentation: 0.03,
            max_length: 0.3,
            growth_speed: 1.0,
            depolymerization_speed: 0.1,
            growth_force: None,
            stall_force: None,
            initial_count: 0,
        }
    }
}

impl FilamentParams {
    /// The growing force f0 (pN) after resolution (`inf` when neither key is given).
    pub fn f0(&self) -> f64 {
        self.growth_force.unwrap_or(f64::INFINITY)
    }
}

/// `[[filaments]]`: one explicit initial filament.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialFilament {
    /// Position of the minus end (µm).
    pub minus_end: [f64; 3],
    /// Direction from minus to plus end (normalised on use).
    pub direction: [f64; 3],
    /// Contour length (µm).
    pub length: f64,
    /// Minus end clamped in position and direction.
    #[serde(default)]
    pub anchored: bool,
}

/// `[steric]`: Hookean repulsion between filaments closer than 2r.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Steric {
    /// K_steric (pN/µm).
    pub stiffness: f64,
}

impl Default for Steric {
    fn default() -> Self {
        Steric { stiffness: 5000.0 }
    }
}

/// `[nucleators]`: branching nucleators on the bottom disk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Nucleators {
    /// k, nucleators created per µm² of bottom disk per second (µm⁻²·s⁻¹).
    pub surface_rate: f64,
    /// Diffusion constant of free nucleators on the disk (µm²/s).
    pub diffusion: f64,
    /// k_on, binding rate to a filament within range (s⁻¹).
    pub binding_rate: f64,
    /// r_on (µm).
    pub binding_range: f64,
    /// k_nuc, rate at which a bound nucleator starts a daughter (s⁻¹).
    pub nucleation_rate: f64,
    /// Favoured mother–daughter angle (degree).
    pub branch_angle: f64,
    /// Stiffness of that angle (pN·µm/rad).
    pub angular_stiffness: f64,
    /// Stiffness of the zero-length spring tying a daughter's minus end to its mother (pN/µm);
    /// the paper is silent (project choice).
    pub link_stiffness: f64,
    /// Length of a newly nucleated daughter (µm); the paper is silent (project choice).
    pub initial_length: f64,
}

impl Default for Nucleators {
    fn default() -> Self {
        Nucleators {
            surface_rate: 636.6,
            diffusion: 0.1,
            binding_rate: 1000.0,
            binding_range: 0.01,
            nucleation_rate: 1000.0,
            branch_angle: 70.0,
            angular_stiffness: 0.5,
            link_stiffness: 1000.0,
            initial_length: 0.005,
        }
    }
}

/// `[output]`: optional outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputParams {
    /// Also write `positions.csv` (every vertex at every sample).
    pub positions: bool,
    /// Also write `layers.csv`: every segment at every sample with its height, its
    /// filament's birth time and the local density in a slice around it (Figs. S10, S11).
    pub layers: bool,
    /// δz, height of the slice centred on a segment for its local density (µm).
    pub slice_height: f64,
    /// Count the steric pairs that pass through each other (`crossings` in `timeseries.csv`
    /// and `summary.json`). It needs the steric search's margin, which at
    /// `solver.contact_iterations = 1` is there for the count alone: off, that path is about
    /// 3× cheaper and the column is left empty.
    pub crossings: bool,
}

impl Default for OutputParams {
    fn default() -> Self {
        OutputParams {
            positions: false,
            layers: false,
            slice_height: 0.2,
            crossings: true,
        }
    }
}

impl Scene {
    /// Parses and validates a scene from TOML text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<(Scene, Vec<Warning>), SceneError> {
        Self::from_toml_with_overrides(text, file, &[])
    }

    /// Parses TOML text, applies `--set KEY=VALUE` overrides in order, then validates.
    pub fn from_toml_with_overrides(
        text: &str,
        file: &str,
        overrides: &[String],
    ) -> Result<(Scene, Vec<Warning>), SceneError> {
        let mut table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| SceneError::Parse {
                    file: file.to_string(),
                    message: one_line(&e.to_string()),
                })?;
        for arg in overrides {
            apply_override(&mut table, arg)?;
        }
        validate::check_keys_and_types(&table, file)?;
        let scene: Scene =
            Scene::deserialize(toml::Value::Table(table)).map_err(|e| SceneError::Parse {
                file: file.to_string(),
                message: one_line(&e.to_string()),
            })?;
        validate::validate(scene, file)
    }

    /// Reads a scene file, applies overrides and validates.
    pub fn load(path: &Path, overrides: &[String]) -> Result<(Scene, Vec<Warning>), SceneError> {
        let file = path.display().to_string();
        let text = crate::text::read_text(path).map_err(|reason| SceneError::Io {
            file: file.clone(),
            reason,
        })?;
        Self::from_toml_with_overrides(&text, &file, overrides)
    }

    /// The fully resolved scene as TOML: every default filled in, `growth_force` resolved,
    /// stamped with this crate's version. Parsing it gives back an identical `Scene`.
    pub fn to_resolved_toml(&self) -> String {
        let mut s = self.clone();
        s.actinet_version = Some(crate::VERSION.to_string());
        let body = toml::to_string(&s).expect("a validated scene always serialises");
        format!(
            "# Fully resolved actinet scene: running it again reproduces the run bit for bit.\n\
             # Units: µm, s, pN (stress Pa, stiffness pN/µm, rigidity pN·µm²).\n{body}"
        )
    }

    /// Number of time steps of the run.
    pub fn steps(&self) -> u64 {
        (self.run.duration / self.run.dt).round() as u64
    }

    /// Steps between two samples.
    pub fn sample_every(&self) -> u64 {
        ((self.run.sample_interval / self.run.dt).round() as u64).max(1)
    }
}

/// A parser message on one line (drops the caret lines of `toml`'s diagnostics).
pub(crate) fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.chars().all(|c| c == '|' || c == '^' || c == ' '))
        .collect::<Vec<_>>()
        .join(" ")
}
