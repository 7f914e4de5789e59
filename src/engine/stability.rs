//! Limits of the time step for the declared stiffnesses (REFERENCE.md §3.2), used by
//! `actinet check` and recorded in `summary.json`. Terms inside the implicit solve (bending,
//! walls, steric, axial) are stable at any dt but lose accuracy when λ·dt ≫ 1; the growth–force
//! feedback is explicit and has a hard bound.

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
        let bound = 2.0 * f0 / (k_eff * f.growth_speed);
        if dt >= bound {
            w.push(Warning {
                key: "run.dt".into(),
                message: format!(
                    "dt = {dt} s exceeds the stability bound 2·f0/(K·v0) = {bound:.3e} s of the \
                     explicit growth–force feedback (f0 = {f0} pN, K = {k_eff} pN/µm): plus ends \
                     pressed on a stiff obstacle will oscillate; use dt < {:.3e} s",
                    bound / 2.0
                ),
            });
        } else if dt > 0.5 * bound {
            w.push(Warning {
                key: "run.dt".into(),
                message: format!(
                    "dt = {dt} s is above half the stability bound {bound:.3e} s of the explicit \
                     growth–force feedback: the stall approach oscillates"
                ),
            });
        }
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
