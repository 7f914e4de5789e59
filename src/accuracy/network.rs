//! A small branched network (docs/model.md §3 parameters, infinite stall force) at two
//! stresses, against a converged reference run (smallest dt, finest segmentation, tight
//! solver): lid velocity and density over the second half of the run.

use super::stats::mean_se;
use super::study::{Cost, Family, Knobs, Sample, Scale, Setting, TimedSim, Value};

/// Free growth speed v0 (µm/s): the scale of the velocity errors.
const V0: f64 = 1.0;
/// σ0 = 50 pN/S_ref (Pa), the seed paper's lowest stress.
pub const LOW_STRESS: f64 = 63.66;
/// σ0 = 1000 pN/S_ref (Pa), the seed paper's highest growing stress.
pub const HIGH_STRESS: f64 = 1273.2;

/// Piston radius, duration (s) and seeds per stress of each scale.
fn plan(scale: Scale) -> (f64, f64, u64) {
    match scale {
        Scale::Quick => (0.1, 0.3, 2),
        Scale::Full => (0.1, 0.6, 3),
    }
}

fn network_toml(stress: f64, radius: f64, duration: f64) -> String {
    format!(
        "[run]\ndt = 5e-4\nduration = {duration}\nthreads = 1\n\
         [medium]\nviscosity = 0.1\nkT = 0.0042\n\
         [piston]\nradius = {radius}\ninitial_height = 0.1\nconfine_stiffness = 1000.0\n\
         [lid]\nstress = {stress}\nattenuation = 1.0\nmax_step = 0.002\n\
         [filament]\nrigidity = 0.04\nradius = 0.005\nmax_length = 0.3\ngrowth_speed = 1.0\n\
         depolymerization_speed = 0.1\ngrowth_force = inf\ninitial_count = 5\n\
         [steric]\nstiffness = 5000.0\n\
         [nucleators]\nsurface_rate = 636.6\ndiffusion = 0.1\nbinding_rate = 1000.0\n\
         binding_range = 0.01\nnucleation_rate = 1000.0\nbranch_angle = 70.0\n\
         angular_stiffness = 0.5\n"
    )
}

const NAMES: [[&str; 2]; 2] = [
    ["network_velocity_64Pa", "network_density_64Pa"],
    ["network_velocity_1273Pa", "network_density_1273Pa"],
];

fn measure(k: &Knobs, scale: Scale) -> Result<Sample, String> {
    let (radius, duration, seeds) = plan(scale);
    let mut values = Vec::new();
    let mut cost = Cost::default();
    for (stress, names) in [LOW_STRESS, HIGH_STRESS].into_iter().zip(NAMES) {
        let (mut v, mut rho) = (Vec::new(), Vec::new());
        for seed in 1..=seeds {
            let mut t = TimedSim::new(&network_toml(stress, radius, duration), k, seed)?;
            let half = t.steps_for(duration / 2.0);
            t.advance(half, |_, _| {})?;
            let h0 = t.sim.observables().height;
            let mut density = 0.0;
            t.advance(half, |sim, _| density += sim.observables().density)?;
            v.push((t.sim.observables().height - h0) / (half as f64 * k.dt));
            rho.push(density / half as f64);
            cost += t.cost();
        }
        // velocities relative to the free growth speed v0 (a stalled network's velocity
        // vanishes), densities relative to the reference density
        for ((name, x), scale) in names.into_iter().zip([v, rho]).zip([Some(V0), None]) {
            let (mean, stderr) = mean_se(&x);
            values.push(Value {
                observable: name,
                mean,
                stderr,
                expected: None,
                scale,
            });
        }
    }
    Ok(Sample { values, cost })
}

fn reference(scale: Scale) -> Knobs {
    match scale {
        Scale::Quick => Knobs {
            dt: 5e-4,
            segmentation: 0.03,
            tolerance: 1e-8,
            contact_iterations: 16,
        },
        Scale::Full => Knobs {
            dt: 2.5e-4,
            segmentation: 0.02,
            tolerance: 1e-8,
            contact_iterations: 16,
        },
    }
}

/// The network family.
pub const NETWORK: Family = Family {
    name: "network",
    describe: |scale| {
        let (r, d, seeds) = plan(scale);
        let k = reference(scale);
        format!(
            "branched network in a piston of R = {r} µm at {LOW_STRESS} and {HIGH_STRESS} Pa, \
             {d} s, {seeds} seeds per stress: lid velocity (error relative to v0 = 1 µm/s) and \
             density (relative) over the second half vs the converged reference (dt = {:e} s, ds = {} µm, tolerance {:e}, {} contact \
             iterations); one knob varied at a time from the reference",
            k.dt, k.segmentation, k.tolerance, k.contact_iterations
        )
    },
    observables: &[
        "network_velocity_64Pa",
        "network_density_64Pa",
        "network_velocity_1273Pa",
        "network_density_1273Pa",
    ],
    grid: |s, scale| match (s, scale) {
        (Setting::Dt, Scale::Quick) => vec![1e-3, 2e-3],
        (Setting::Dt, Scale::Full) => vec![5e-4, 1e-3, 2e-3, 5e-3],
        (Setting::Segmentation, Scale::Quick) => vec![0.1],
        (Setting::Segmentation, Scale::Full) => vec![0.03, 0.1],
        (Setting::Tolerance, Scale::Quick) => vec![1e-2],
        (Setting::Tolerance, Scale::Full) => vec![1e-4, 1e-2],
        (Setting::ContactIterations, Scale::Quick) => vec![1.0],
        (Setting::ContactIterations, Scale::Full) => vec![1.0, 4.0],
    },
    base: reference,
    reference: Some(reference),
    measure,
};
