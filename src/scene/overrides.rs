//! `--set KEY=VALUE` overrides, applied to the parsed TOML tree before typed decoding so that
//! they go through exactly the same validation as the file.

use crate::error::SceneError;

/// Applies one `KEY=VALUE` override (`lid.stress=1273`, `run.seed=7`, `output.positions=true`).
/// The value is read as a TOML value; a bare word that is not one is taken as a string. An
/// unknown key or a value of the wrong type is refused naming the argument.
pub fn apply_override(table: &mut toml::Table, arg: &str) -> Result<(), SceneError> {
    let err = |reason: &str| SceneError::Override {
        arg: arg.to_string(),
        reason: reason.to_string(),
    };
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| err("expected KEY=VALUE, e.g. --set lid.stress=1273"))?;
    let key = key.trim();
    let raw = raw.trim();
    if key.is_empty() {
        return Err(err("empty key"));
    }
    let value = parse_value(raw).ok_or_else(|| err("the value is empty"))?;
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(err("malformed dotted key"));
    }
    let mut node = table;
    for part in &parts[..parts.len() - 1] {
        let entry = node
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(err(&format!("`{part}` is not a section"))),
        };
    }
    let last = parts[parts.len() - 1];
    node.insert(last.to_string(), value.clone());
    // the key and the value's type are checked against the schema on their own, so that an
    // unknown key or a wrong type is blamed on this argument, not on the scene file
    let mut alone = toml::Table::from_iter([(last.to_string(), value)]);
    for part in parts[..parts.len() - 1].iter().rev() {
        alone = toml::Table::from_iter([(part.to_string(), toml::Value::Table(alone))]);
    }
    super::validate::check_keys_and_types(&alone, "").map_err(|e| match e {
        SceneError::Invalid {
            key,
            value,
            allowed,
            ..
        } => err(&format!("{key} = {value}: {allowed}")),
        other => other,
    })
}

fn parse_value(raw: &str) -> Option<toml::Value> {
    if raw.is_empty() {
        return None;
    }
    let doc = format!("v = {raw}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v"),
        Err(_) => Some(toml::Value::String(raw.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_nested_and_typed_values() {
        let mut t: toml::Table = "[lid]\nstress = 1.0\n".parse().unwrap();
        apply_override(&mut t, "lid.stress=1273").unwrap();
        apply_override(&mut t, "run.seed=7").unwrap();
        apply_override(&mut t, "filament.growth_force=inf").unwrap();
        assert_eq!(t["lid"]["stress"].as_integer(), Some(1273));
        assert_eq!(t["run"]["seed"].as_integer(), Some(7));
        assert!(t["filament"]["growth_force"]
            .as_float()
            .unwrap()
            .is_infinite());
    }

    #[test]
    fn rejects_malformed() {
        let mut t = toml::Table::new();
        assert!(apply_override(&mut t, "lid.stress").is_err());
        assert!(apply_override(&mut t, "=3").is_err());
        assert!(apply_override(&mut t, "a..b=3").is_err());
        assert!(apply_override(&mut t, "lid.stress=").is_err());
    }

    #[test]
    fn blames_unknown_keys_and_wrong_types_on_the_argument() {
        let mut t = toml::Table::new();
        let e = apply_override(&mut t, "lid.stres=100")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "--set lid.stres=100: lid.stres = 100: unknown key; did you mean lid.stress?"
            ),
            "{e}"
        );
        let e = apply_override(&mut t, "run.dt=fast")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--set run.dt=fast: run.dt = \"fast\": must be a number"),
            "{e}"
        );
    }
}
