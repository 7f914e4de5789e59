//! Validation of a scene: unknown keys and wrong types (against the schema of the typed
//! scene), then ranges and contradictions. Every error names the key, the value, the allowed
//! range and the file.

use super::*;
use crate::text::{closest, shown_value};

/// A non-fatal remark about a scene (printed by `actinet check`, kept in `summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Warning {
    /// Dotted key the warning is about.
    pub key: String,
    /// What is wrong and what to do.
    pub message: String,
}

/// The schema: a scene with every section present, serialised, gives every known key and a
/// value of its type. Keys serialised only when set are added by hand.
fn schema() -> toml::Table {
    let full = Scene {
        actinet_version: Some(String::new()),
        piston: Some(Piston::default()),
        lid: Some(Lid::default()),
        steric: Some(Steric::default()),
        nucleators: Some(Nucleators::default()),
        filaments: vec![InitialFilament {
            minus_end: [0.0; 3],
            direction: [0.0, 0.0, 1.0],
            length: 0.1,
            anchored: false,
        }],
        ..scene_defaults()
    };
    let mut t = toml::Table::try_from(&full).expect("schema serialises");
    if let Some(toml::Value::Table(f)) = t.get_mut("filament") {
        f.insert("growth_force".into(), toml::Value::Float(1.0));
        f.insert("stall_force".into(), toml::Value::Float(1.0));
    }
    if let Some(toml::Value::Table(sv)) = t.get_mut("solver") {
        sv.insert("brownian_tolerance".into(), toml::Value::Float(0.05));
    }
    t
}

fn scene_defaults() -> Scene {
    Scene {
        actinet_version: None,
        run: RunParams::default(),
        medium: Medium::default(),
        solver: SolverParams::default(),
        piston: None,
        lid: None,
        filament: FilamentParams::default(),
        filaments: Vec::new(),
        steric: None,
        nucleators: None,
        output: OutputParams::default(),
    }
}

fn kind(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

fn compatible(expected: &toml::Value, got: &toml::Value, key: &str) -> bool {
    use toml::Value::*;
    match (expected, got) {
        (Float(_), Float(_) | Integer(_)) => true,
        (Integer(_), Integer(_)) => true,
        // the seed may be a string of digits above 2^63 − 1
        (Integer(_), String(_)) => key == "run.seed",
        (String(_), String(_)) | (Boolean(_), Boolean(_)) => true,
        (Array(e), Array(g)) => {
            // fixed-size vectors of numbers
            g.len() == e.len() && g.iter().all(|x| matches!(x, Float(_) | Integer(_)))
        }
        (Table(_), Table(_)) => true,
        _ => false,
    }
}

/// Rejects unknown keys and values of the wrong type, naming the dotted key.
pub(super) fn check_keys_and_types(table: &toml::Table, file: &str) -> Result<(), SceneError> {
    check_table(table, &schema(), "", file)
}

fn check_table(
    got: &toml::Table,
    schema: &toml::Table,
    prefix: &str,
    file: &str,
) -> Result<(), SceneError> {
    for (k, v) in got {
        // a key that is not bare TOML (empty, dotted, spaces, ...) is shown quoted, so the
        // error still names it visibly: `"" = 0` gives key `""`
        let bare = !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        let shown = if bare { k.clone() } else { format!("{k:?}") };
        let key = if prefix.is_empty() {
            shown
        } else {
            format!("{prefix}.{shown}")
        };
        let Some(expected) = schema.get(k) else {
            let known: Vec<&str> = schema.keys().map(String::as_str).collect();
            let place = if prefix.is_empty() {
                "top-level sections".to_string()
            } else {
                format!("keys of [{prefix}]")
            };
            let hint = match closest(k, &known) {
                Some(c) if prefix.is_empty() => format!("did you mean {c}? "),
                Some(c) => format!("did you mean {prefix}.{c}? "),
                None => String::new(),
            };
            return Err(SceneError::Invalid {
                file: file.into(),
                key,
                value: shown_value(v),
                allowed: format!("unknown key; {hint}the {place} are: {}", known.join(", ")),
            });
        };
        match (expected, v) {
            (toml::Value::Table(es), toml::Value::Table(gs)) => check_table(gs, es, &key, file)?,
            (toml::Value::Array(ea), toml::Value::Array(ga))
                if matches!(ea.first(), Some(toml::Value::Table(_))) =>
            {
                let toml::Value::Table(es) = &ea[0] else {
                    unreachable!()
                };
                for (i, item) in ga.iter().enumerate() {
                    let ikey = format!("{key}[{i}]");
                    match item {
                        toml::Value::Table(gs) => check_table(gs, es, &ikey, file)?,
                        other => {
                            return Err(SceneError::Invalid {
                                file: file.into(),
                                key: ikey,
                                value: shown_value(other),
                                allowed: "must be a table ([[filaments]] entry)".into(),
                            })
                        }
                    }
                }
            }
            (_, toml::Value::String(got))
                if choices(&key).is_some_and(|c| !c.contains(&got.as_str())) =>
            {
                return Err(SceneError::Invalid {
                    file: file.into(),
                    key: key.clone(),
                    value: shown_value(v),
                    allowed: format!(
                        "must be one of {}",
                        choices(&key)
                            .unwrap_or_default()
                            .iter()
                            .map(|c| format!("\"{c}\""))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                });
            }
            _ if !compatible(expected, v, &key) => {
                let want = match expected {
                    toml::Value::Array(a) if matches!(a.first(), Some(toml::Value::Table(_))) => {
                        format!("an array of tables ([[{key}]] entries)")
                    }
                    toml::Value::Array(a) => format!("an array of {} numbers", a.len()),
                    e => kind(e).to_string(),
                };
                return Err(SceneError::Invalid {
                    file: file.into(),
                    key,
                    value: shown_value(v),
                    allowed: format!("must be {want}, not {}", kind(v)),
                });
            }
            _ => {}
        }
    }
    Ok(())
}

/// The values a key with a fixed set of names accepts.
fn choices(key: &str) -> Option<&'static [&'static str]> {
    match key {
        "lid.control" => Some(&["afm", "force"]),
        _ => None,
    }
}

struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn fail(&self, key: &str, value: impl std::fmt::Display, allowed: &str) -> SceneError {
        SceneError::Invalid {
            file: self.file.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }

    /// `lo < v <= hi` (or `lo <= v` when `inclusive_lo`), finite unless `allow_inf`.
    fn range(
        &self,
        key: &str,
        v: f64,
        lo: f64,
        inclusive_lo: bool,
        hi: f64,
        allow_inf: bool,
        unit: &str,
    ) -> Result<(), SceneError> {
        let ok_lo = if inclusive_lo { v >= lo } else { v > lo };
        let ok = !v.is_nan() && ok_lo && (v <= hi || (allow_inf && v == f64::INFINITY));
        if ok && (allow_inf || v.is_finite()) {
            return Ok(());
        }
        let open = if inclusive_lo { "[" } else { "(" };
        let top = if allow_inf {
            format!("{hi}] or inf")
        } else {
            format!("{hi}]")
        };
        Err(self.fail(
            key,
            v,
            &format!("must lie in {open}{lo}, {top}{}", unit_suffix(unit)),
        ))
    }
}

fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// Range and consistency checks; resolves `stall_force` into `growth_force`.
pub(super) fn validate(mut s: Scene, file: &str) -> Result<(Scene, Vec<Warning>), SceneError> {
    let c = Checker { file };
    let mut warnings = Vec::new();
    let r = &s.run;
    c.range("run.dt", r.dt, 0.0, false, 1.0, false, "s")?;
    c.range("run.duration", r.duration, 0.0, true, 1e7, false, "s")?;
    c.range(
        "run.sample_interval",
        r.sample_interval,
        0.0,
        false,
        1e7,
        false,
        "s",
    )?;
    if r.threads > MAX_THREADS {
        return Err(c.fail(
            "run.threads",
            r.threads,
            &format!("must lie in [0, {MAX_THREADS}] (0 = all cores)"),
        ));
    }
    if r.sample_interval < r.dt {
        return Err(c.fail(
            "run.sample_interval",
            r.sample_interval,
            &format!("must be at least run.dt = {}", r.dt),
        ));
    }
    let ratio = r.sample_interval / r.dt;
    if (ratio - ratio.round()).abs() > 1e-6 * ratio {
        return Err(c.fail(
            "run.sample_interval",
            r.sample_interval,
            &format!("must be an integer multiple of run.dt = {}", r.dt),
        ));
    }
    let nsteps = r.duration / r.dt;
    if nsteps > 1e12 {
        return Err(c.fail(
            "run.duration",
            r.duration,
            "is more than 1e12 steps of run.dt",
        ));
    }
    if (nsteps - nsteps.round()).abs() > 1e-6 * nsteps.max(1.0) {
        warnings.push(Warning {
            key: "run.duration".into(),
            message: format!(
                "{} s is not a whole number of steps of {} s; the run stops after {} steps",
                r.duration,
                r.dt,
                nsteps.round()
            ),
        });
    }

    c.range(
        "medium.viscosity",
        s.medium.viscosity,
        0.0,
        false,
        1e6,
        false,
        "pN·s/µm²",
    )?;
    c.range("medium.kT", s.medium.kt, 0.0, true, 1.0, false, "pN·µm")?;

    let sv = &s.solver;
    c.range("solver.tolerance", sv.tolerance, 0.0, false, 0.1, false, "")?;
    if let Some(b) = sv.brownian_tolerance {
        c.range("solver.brownian_tolerance", b, 0.0, false, 1.0, false, "")?;
    }
    // block SSOR is a positive-definite preconditioner only for 0 < ω < 2
    if !(sv.relaxation > 0.0 && sv.relaxation < 2.0) {
        return Err(c.fail("solver.relaxation", sv.relaxation, "must lie in (0, 2)"));
    }
    if sv.max_iterations == 0 || sv.max_iterations > 1_000_000 {
        return Err(c.fail(
            "solver.max_iterations",
            sv.max_iterations,
            "must lie in [1, 1000000]",
        ));
    }
    if sv.contact_iterations == 0 || sv.contact_iterations > 100 {
        return Err(c.fail(
            "solver.contact_iterations",
            sv.contact_iterations,
            "must lie in [1, 100]",
        ));
    }

    if let Some(p) = &s.piston {
        c.range("piston.radius", p.radius, 0.0, false, 1e3, false, "µm")?;
        c.range(
            "piston.initial_height",
            p.initial_height,
            0.0,
            false,
            1e4,
            false,
            "µm",
        )?;
        c.range(
            "piston.confine_stiffness",
            p.confine_stiffness,
            0.0,
            false,
            1e9,
            false,
            "pN/µm",
        )?;
    }
    if let Some(l) = &s.lid {
        if s.piston.is_none() {
            return Err(c.fail(
                "lid",
                "[lid]",
                "needs a [piston] section (the lid closes it)",
            ));
        }
        c.range("lid.stress", l.stress, 0.0, true, 1e7, false, "Pa")?;
        c.range("lid.attenuation", l.attenuation, 0.0, false, 1e6, false, "")?;
        c.range("lid.max_step", l.max_step, 0.0, false, 1e3, false, "µm")?;
        c.range("lid.drag", l.drag, 0.0, false, 1e6, false, "pN·s/µm")?;
    }

    let f = &mut s.filament;
    c.range(
        "filament.rigidity",
        f.rigidity,
        0.0,
        true,
        1e3,
        false,
        "pN·µm²",
    )?;
    c.range("filament.radius", f.radius, 0.0, false, 1.0, false, "µm")?;
    c.range(
        "filament.segmentation",
        f.segmentation,
        0.0,
        false,
        100.0,
        false,
        "µm",
    )?;
    c.range(
        "filament.max_length",
        f.max_length,
        0.0,
        false,
        1e4,
        true,
        "µm",
    )?;
    c.range(
        "filament.growth_speed",
        f.growth_speed,
        0.0,
        true,
        1e4,
        false,
        "µm/s",
    )?;
    c.range(
        "filament.depolymerization_speed",
        f.depolymerization_speed,
        0.0,
        true,
        1e4,
        false,
        "µm/s",
    )?;
    if f.max_length.is_finite() && f.max_length / f.segmentation > 1e5 {
        return Err(c.fail(
            "filament.segmentation",
            f.segmentation,
            &format!(
                "gives more than 1e5 vertices per filament of filament.max_length = {}",
                f.max_length
            ),
        ));
    }
    match (f.growth_force, f.stall_force) {
        (Some(_), Some(_)) => {
            return Err(c.fail(
                "filament.stall_force",
                f.stall_force.unwrap(),
                "contradicts filament.growth_force: give one of the two",
            ))
        }
        (Some(g), None) => c.range("filament.growth_force", g, 0.0, false, 1e6, true, "pN")?,
        (None, Some(fs)) => {
            c.range("filament.stall_force", fs, 0.0, false, 1e6, true, "pN")?;
            let ratio = f.growth_speed / f.depolymerization_speed;
            if fs.is_finite() {
                if !(ratio > 1.0 && ratio.is_finite()) {
                    return Err(c.fail(
                        "filament.stall_force",
                        fs,
                        "needs filament.growth_speed > filament.depolymerization_speed > 0 \
                         (f0 = f_s / ln(v0/v_dep))",
                    ));
                }
                // the resolved f0 must itself be a valid growth_force, or scene.toml (and a
                // checkpoint) would not parse back: f_s = 5e-324 underflows to f0 = 0
                let g = fs / libm::log(ratio);
                if !(g > 0.0 && g <= 1e6) {
                    return Err(c.fail(
                        "filament.stall_force",
                        fs,
                        &format!(
                            "resolves to filament.growth_force = f_s/ln(v0/v_dep) = {g:e} pN, \
                             outside (0, 1000000] pN"
                        ),
                    ));
                }
                f.growth_force = Some(g);
            } else {
                f.growth_force = Some(f64::INFINITY);
            }
            f.stall_force = None;
        }
        (None, None) => f.growth_force = Some(f64::INFINITY),
    }
    if f.initial_count > 1_000_000 {
        return Err(c.fail(
            "filament.initial_count",
            f.initial_count,
            "must lie in [0, 1000000]",
        ));
    }
    if f.initial_count > 0 && s.piston.is_none() {
        return Err(c.fail(
            "filament.initial_count",
            f.initial_count,
            "needs a [piston] section to place filaments in",
        ));
    }
    if f.initial_count > 0 && !f.max_length.is_finite() {
        return Err(c.fail(
            "filament.initial_count",
            f.initial_count,
            "places filaments of length filament.max_length, which is inf",
        ));
    }
    if let (Some(p), true) = (&s.piston, f.initial_count > 0) {
        let chord =
            crate::physics::confinement::longest_chord(p.radius, p.initial_height, f.radius);
        if f.max_length > chord {
            warnings.push(Warning {
                key: "filament.max_length".into(),
                message: format!(
                    "the filament.initial_count = {} initial filaments of {} µm are longer than \
                     the piston's longest chord, {chord:.4} µm (piston.radius = {}, \
                     piston.initial_height = {}): they start horizontal, spread over its \
                     height and cross-section, sticking out, and the walls push them in at \
                     the first steps (far out, the first step \
                     is numerically unstable); enlarge the piston or set \
                     filament.initial_count = 0",
                    f.initial_count, f.max_length, p.radius, p.initial_height
                ),
            });
        }
    }

    for (i, fil) in s.filaments.iter().enumerate() {
        let key = |k: &str| format!("filaments[{i}].{k}");
        if fil.minus_end.iter().any(|x| !x.is_finite()) {
            return Err(c.fail(
                &key("minus_end"),
                format!("{:?}", fil.minus_end),
                "must be finite",
            ));
        }
        let n2: f64 = fil.direction.iter().map(|x| x * x).sum();
        if !(n2 > 1e-24 && n2.is_finite()) {
            return Err(c.fail(
                &key("direction"),
                format!("{:?}", fil.direction),
                "must be a finite non-zero vector",
            ));
        }
        c.range(&key("length"), fil.length, 0.0, false, 1e4, false, "µm")?;
        if fil.length > s.filament.max_length {
            warnings.push(Warning {
                key: key("length"),
                message: format!(
                    "{} µm exceeds filament.max_length = {} µm; the filament starts capped",
                    fil.length, s.filament.max_length
                ),
            });
        }
        if let Some(p) = &s.piston {
            let dir: Vec<f64> = fil.direction.iter().map(|x| x / n2.sqrt()).collect();
            let ends = [0.0, fil.length].map(|l| [0, 1, 2].map(|k| fil.minus_end[k] + dir[k] * l));
            let outside = ends.iter().any(|e| {
                e[2] < 0.0
                    || e[2] > p.initial_height
                    || e[0] * e[0] + e[1] * e[1] > p.radius * p.radius
            });
            if outside {
                warnings.push(Warning {
                    key: key("minus_end"),
                    message: format!(
                        "the filament reaches outside the piston (radius {} µm, height {} µm); \
                         the walls push it in at the first steps",
                        p.radius, p.initial_height
                    ),
                });
            }
        }
        if fil.length / s.filament.segmentation > 1e5 {
            return Err(c.fail(&key("length"), fil.length, "needs more than 1e5 vertices"));
        }
    }

    if let Some(st) = &s.steric {
        c.range(
            "steric.stiffness",
            st.stiffness,
            0.0,
            false,
            1e9,
            false,
            "pN/µm",
        )?;
    }
    if let Some(n) = &s.nucleators {
        if s.piston.is_none() {
            return Err(c.fail(
                "nucleators",
                "[nucleators]",
                "needs a [piston] section (nucleators live on its bottom disk)",
            ));
        }
        c.range(
            "nucleators.surface_rate",
            n.surface_rate,
            0.0,
            true,
            1e7,
            false,
            "µm⁻²·s⁻¹",
        )?;
        c.range(
            "nucleators.diffusion",
            n.diffusion,
            0.0,
            true,
            1e3,
            false,
            "µm²/s",
        )?;
        c.range(
            "nucleators.binding_rate",
            n.binding_rate,
            0.0,
            true,
            1e9,
            false,
            "s⁻¹",
        )?;
        c.range(
            "nucleators.binding_range",
            n.binding_range,
            0.0,
            false,
            1.0,
            false,
            "µm",
        )?;
        c.range(
            "nucleators.nucleation_rate",
            n.nucleation_rate,
            0.0,
            true,
            1e9,
            false,
            "s⁻¹",
        )?;
        // open at both ends: 180° would make the daughter grow back along its mother
        if !(n.branch_angle > 0.0 && n.branch_angle < 180.0) {
            return Err(c.fail(
                "nucleators.branch_angle",
                n.branch_angle,
                "must lie in (0, 180) degree",
            ));
        }
        c.range(
            "nucleators.angular_stiffness",
            n.angular_stiffness,
            0.0,
            true,
            1e6,
            false,
            "pN·µm/rad",
        )?;
    }
    if let Some(n) = &s.nucleators {
        c.range(
            "nucleators.link_stiffness",
            n.link_stiffness,
            0.0,
            false,
            1e9,
            false,
            "pN/µm",
        )?;
        c.range(
            "nucleators.initial_length",
            n.initial_length,
            0.0,
            false,
            10.0,
            false,
            "µm",
        )?;
        if n.initial_length < 2.0 * super::super::engine::growth::MIN_LENGTH {
            return Err(c.fail(
                "nucleators.initial_length",
                n.initial_length,
                &format!(
                    "must be at least {} µm",
                    2.0 * super::super::engine::growth::MIN_LENGTH
                ),
            ));
        }
    }
    c.range(
        "output.slice_height",
        s.output.slice_height,
        0.0,
        false,
        1e3,
        false,
        "µm",
    )?;
    if s.output.layers && s.piston.is_none() {
        return Err(c.fail(
            "output.layers",
            true,
            "needs a [piston] section (slice densities are per piston area)",
        ));
    }
    warnings.extend(super::stability::warnings(&s));
    Ok((s, warnings))
}
