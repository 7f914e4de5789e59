//! The scenes of the "model only what a scene requires" check (tests/sections.rs,
//! benches/sections.rs): one thermal, growing 0.3 µm filament in a piston, and the sections
//! that, declared but inert, would cost work every step.

/// One thermal filament growing freely in a 1 µm high piston; no `[steric]`, `[nucleators]`
/// or `[lid]`.
pub const SINGLE_FILAMENT: &str = "[run]\ndt = 5e-4\n[medium]\nkT = 0.0042\n\
    [piston]\nradius = 0.5\ninitial_height = 1.0\n\
    [filament]\nmax_length = inf\ngrowth_speed = 1\n\
    [[filaments]]\nminus_end = [0, 0, 0.1]\ndirection = [0.3, 0, 1]\nlength = 0.3\n";

/// Inert sections to append: steric repulsion (one filament: no pair can form), nucleators at
/// surface rate 0, an AFM lid at stress 0.
pub const INERT_SECTIONS: &str = "[steric]\nstiffness = 5000\n[nucleators]\nsurface_rate = 0\n\
    [lid]\nstress = 0\n";
