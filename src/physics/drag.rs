//! Drag of a filament (the seed paper's Eq. 4, Tirado & García de la Torre with the 0.312 end
//! correction), split equally over its vertices.

use std::f64::consts::PI;

/// Translational drag Γ(L) = 3πηL / (ln(L/2r) + 0.312) of a rod of length `length` (µm) and
/// radius `radius` (µm) in viscosity `viscosity` (pN·s/µm²), in pN·s/µm. Below about 20 nm the
/// rod formula diverges; the drag never falls below that of a sphere of radius r, 6πηr, as in
/// Cytosim.
pub fn filament_drag(length: f64, radius: f64, viscosity: f64) -> f64 {
    let sphere = 6.0 * PI * viscosity * radius;
    let log_term = libm::log(length / (2.0 * radius)) + 0.312;
    if log_term <= 0.0 {
        return sphere;
    }
    (3.0 * PI * viscosity * length / log_term).max(sphere)
}

/// Drag of one vertex, Γ(L)/n, so that the vertices of a filament sum to Γ (pN·s/µm).
pub fn vertex_drag(length: f64, vertices: u32, radius: f64, viscosity: f64) -> f64 {
    filament_drag(length, radius, viscosity) / vertices as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// docs/model.md §4b table (η = 0.1, r = 0.005).
    #[test]
    fn matches_the_reference_table() {
        for (l, g) in [
            (0.1, 0.03605),
            (0.2, 0.05699),
            (0.3, 0.07615),
            (0.5, 0.11156),
            (1.0, 0.19167),
        ] {
            assert_relative_eq!(filament_drag(l, 0.005, 0.1), g, max_relative = 2e-4);
        }
    }

    #[test]
    fn short_rods_fall_back_to_a_sphere() {
        let sphere = 6.0 * PI * 0.1 * 0.005;
        assert_eq!(filament_drag(0.005, 0.005, 0.1), sphere);
        assert!(filament_drag(0.0001, 0.005, 0.1) >= sphere);
    }
}
