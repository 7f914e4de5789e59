//! Limits of the time step for the declared stiffnesses (docs/method.md §8.2), used by
//! `actinet check` and recorded in `summary.json`. Terms inside the implicit solve (bending,
//! walls, steric, axial) are stable at any dt but lose accuracy when λ·dt ≫ 1; the growth–force
//! feedback is explicit and has a hard bound.

use super::limits::{
    GROWTH_FEEDBACK_LIMIT, GROWTH_FEEDBACK_WARN_FRACTION, MAX_NETWORK_TOLERANCE, MAX_STERIC_DT,
    MIN_STERIC_CONTACT_ITERATIONS,
};
use crate::physics::drag;
use crate::scene::{Scene, Warning};

/// Warnings about `run.dt` for this scene.
pub fn warnings(s: &Scene) -> Vec<Warning> {
    let mut w = Vec::new();
    let dt = s.run.dt;
    let f = &s.filament;
    let f0 = f.growth_force.unwrap_or(f64::INFINITY);
    let k_wall = s.piston.as_ref().map_or(0.0, |p| p.confine_stiffness);
    let k_steric = s.steric.as_ref().map_or(0.0, |st| st.stiffness);
    let k_eff = k_wall.max(k_steric);
    if f0.is_finite() && k_eff > 0.0 && f.growth_speed > 0.0 {
        let bound = GROWTH_FEEDBACK_LIMIT * f0 / (k_eff * f.growth_speed);
        if dt >= bound {
            w.push(Warning {
                key: "run.dt".into(),
                message: format!(
                    "dt = {dt} s exceeds the stability bound {GROWTH_FEEDBACK_LIMIT}·f0/(K·v0) = \
                     {bound:.3e} s of the explicit growth–force feedback (f0 = {f0} pN, K = \
                     {k_eff} pN/µm; ACCURACY.md): plus ends pressed on a stiff obstacle will \
                     oscillate; use dt < {:.3e} s",
                    bound * GROWTH_FEEDBACK_WARN_FRACTION
                ),
            });
        } else if dt > GROWTH_FEEDBACK_WARN_FRACTION * bound {
            w.push(Warning {
                key: "run.dt".into(),
                message: format!(
                    "dt = {dt} s is above half the stability bound {bound:.3e} s of the explicit \
                     growth–force feedback: the stall approach oscillates"
                ),
            });
        }
    }
    if s.steric.is_some() {
        steric_limits(s, &mut w);
    }
    // accuracy of the implicit step for the stiffest physical term on a typical filament
    let len = if f.max_length.is_finite() {
        f.max_length
    } else {
        s.filaments
            .iter()
            .map(|x| x.length)
            .fold(f.segmentation * 10.0, f64::max)
    };
    let n = crate::model::filament::vertices_for(len, f.segmentation);
    let b = len / (n - 1) as f64;
    let gamma_v = drag::vertex_drag(len, n, f.radius, s.medium.viscosity);
    let lambda_contact = k_eff / gamma_v;
    if lambda_contact * dt > 1000.0 {
        w.push(Warning {
            key: "run.dt".into(),
            message: format!(
                "K·dt/γ_v = {:.0} for the stiffest contact (K = {k_eff} pN/µm): contacts relax \
                 within one step and the implicit step damps their fluctuations; dt below \
                 {:.2e} s keeps K·dt/γ_v under 1000",
                lambda_contact * dt,
                1000.0 * gamma_v / k_eff
            ),
        });
    }
    let lambda_bend = 16.0 * f.rigidity / (gamma_v * b * b * b);
    if lambda_bend * dt > 1e5 {
        w.push(Warning {
            key: "run.dt".into(),
            message: format!(
                "κ·dt/(γ_v·ds³)·16 = {:.0}: the shortest bending modes are frozen by the implicit \
                 step (stable, but their thermal variance is lost)",
                lambda_bend * dt
            ),
        });
    }
    if let (Some(l), Some(p)) = (&s.lid, &s.piston) {
        if l.max_step > 0.01 * p.initial_height.max(0.1) * 100.0 {
            w.push(Warning {
                key: "lid.max_step".into(),
                message: format!(
                    "{} µm per step is large compared with the piston",
                    l.max_step
                ),
            });
        }
    }
    w
}

/// The limits ACCURACY.md measured for scenes with steric contacts.
fn steric_limits(s: &Scene, w: &mut Vec<Warning>) {
    if s.run.dt > MAX_STERIC_DT {
        w.push(Warning {
            key: "run.dt".into(),
            message: format!(
                "dt = {} s is above {MAX_STERIC_DT:e} s, beyond which a steric network's velocity \
                 and density leave the converged reference (ACCURACY.md)",
                s.run.dt
            ),
        });
    }
    if s.solver.contact_iterations < MIN_STERIC_CONTACT_ITERATIONS {
        w.push(Warning {
            key: "solver.contact_iterations".into(),
            message: format!(
                "{} solves per step leave steric contact sets unsettled in dense networks and \
                 let filaments pass through each other; use at least \
                 {MIN_STERIC_CONTACT_ITERATIONS} (ACCURACY.md)",
                s.solver.contact_iterations
            ),
        });
    }
    if s.solver.tolerance > MAX_NETWORK_TOLERANCE {
        w.push(Warning {
            key: "solver.tolerance".into(),
            message: format!(
                "{:e} is looser than {MAX_NETWORK_TOLERANCE:e}, the loosest the accuracy study \
                 tested on a network (ACCURACY.md)",
                s.solver.tolerance
            ),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(text: &str, set: &[&str]) -> Vec<String> {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let (scene, _) = Scene::from_toml_with_overrides(text, "t", &set).unwrap();
        warnings(&scene).into_iter().map(|w| w.key).collect()
    }

    /// The reference scene is inside every measured limit; each steric limit, crossed, warns
    /// under its own key; a scene without [steric] is not held to them.
    #[test]
    fn steric_limits_warn_beyond_the_measured_values() {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/piston.toml"))
                .unwrap();
        assert!(keys(&text, &[]).is_empty(), "{:?}", keys(&text, &[]));
        let (scene, _) =
            Scene::from_toml_with_overrides(&text, "t", &["run.dt=2e-3".to_string()]).unwrap();
        assert!(warnings(&scene)
            .iter()
            .any(|w| w.key == "run.dt" && w.message.contains("steric network")));
        assert_eq!(
            keys(&text, &["solver.contact_iterations=4"]),
            ["solver.contact_iterations"]
        );
        assert_eq!(
            keys(&text, &["solver.tolerance=0.05"]),
            ["solver.tolerance"]
        );
        let free = "[piston]\n[filament]\ngrowth_force = inf\n[solver]\ncontact_iterations = 1\n";
        assert!(keys(free, &[]).is_empty());
    }

    /// The growth-feedback warning fires from the warn fraction of the limit, with the limit
    /// K·dt·v0/f0 = GROWTH_FEEDBACK_LIMIT (here K = 1000, f0 = 1.68, v0 = 1: 3.36e-3 s).
    #[test]
    fn growth_feedback_warning_uses_the_measured_limit() {
        let text = "[piston]\n[filament]\ngrowth_force = 1.68\n";
        let bound = GROWTH_FEEDBACK_LIMIT * 1.68 / 1000.0;
        let at = |dt: f64| {
            keys(
                text,
                &[
                    &format!("run.dt={dt:e}"),
                    &format!("run.sample_interval={dt:e}"),
                ],
            )
            .contains(&"run.dt".into())
        };
        assert!(!at(0.99 * GROWTH_FEEDBACK_WARN_FRACTION * bound));
        assert!(at(1.01 * GROWTH_FEEDBACK_WARN_FRACTION * bound));
        assert!(at(1.01 * bound));
    }
}
