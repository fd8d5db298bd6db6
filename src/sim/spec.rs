//! Scenarios as users write them: each part is a preset's name or an object with an optional
//! `preset` and the fields it overrides, e.g.
//! `{"robot": "RWD2", "soil": "clayey-loam", "implement": {"set_depth_m": 0.074}}`.
//! [`resolve`] turns that into a complete, validated [`Scenario`].

use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use super::presets;
use super::scenario::{FieldError, Scenario, ScenarioError};

const PARTS: [&str; 7] = [
    "robot",
    "soil",
    "implement",
    "cycle",
    "controller",
    "numerics",
    "options",
];

/// Parses and resolves a JSON scenario text.
pub fn resolve_str(text: &str) -> Result<Scenario, ScenarioError> {
    let value: Value = serde_json::from_str(text)
        .map_err(|e| FieldError::new("$", format!("not valid JSON: {e}")))?;
    resolve(&value)
}

/// Resolves presets and overrides into a complete scenario and validates it.
pub fn resolve(spec: &Value) -> Result<Scenario, ScenarioError> {
    let Value::Object(user) = spec else {
        return Err(FieldError::new("$", "a scenario must be a JSON object").into());
    };
    // A whole-scenario preset is the base the user's parts are merged over.
    let mut spec = Map::new();
    if let Some(name) = user.get("preset") {
        let name = name
            .as_str()
            .ok_or_else(|| FieldError::new("preset", "must be a string"))?;
        let Some(Value::Object(base)) = presets::scenario(name) else {
            return Err(FieldError::new(
                "preset",
                format!(
                    "unknown scenario preset \"{name}\"; known: {}",
                    presets::SCENARIOS.join(", ")
                ),
            )
            .into());
        };
        spec = base;
    }
    let mut errors = Vec::new();
    for (key, value) in user {
        if key == "preset" {
            continue;
        }
        if !PARTS.contains(&key.as_str()) {
            errors.push(FieldError::new(
                key.clone(),
                format!(
                    "unknown field; expected one of preset, {}",
                    PARTS.join(", ")
                ),
            ));
            continue;
        }
        match (spec.get_mut(key), value) {
            (Some(base @ Value::Object(_)), Value::Object(_)) => merge(base, value),
            // Overrides of a part the scenario preset names by preset: keep that preset.
            (Some(Value::String(name)), Value::Object(o)) if !o.contains_key("preset") => {
                let mut part = o.clone();
                part.insert("preset".into(), Value::String(name.clone()));
                spec.insert(key.clone(), Value::Object(part));
            }
            _ => {
                spec.insert(key.clone(), value.clone());
            }
        }
    }
    if !errors.is_empty() {
        return Err(ScenarioError { errors });
    }

    let robot = part(&spec, "robot", None, presets::robot, &presets::ROBOTS);
    let soil = part(&spec, "soil", None, presets::soil, &presets::SOILS);
    let implement = part(
        &spec,
        "implement",
        Some("paper-harrow"),
        presets::implement,
        &presets::IMPLEMENTS,
    );
    let cycle = part(
        &spec,
        "cycle",
        Some("paper"),
        presets::cycle,
        &presets::CYCLES,
    );
    let limits = match (&robot, &soil) {
        (Ok((_, Some(r))), Ok((_, Some(s)))) => presets::slip_limits(r, s),
        _ => None,
    };
    let controller = part_with_base(&spec, "controller", presets::controller(limits));
    let numerics = part_with_base(&spec, "numerics", to_value(presets::numerics()));
    let options = part_with_base(&spec, "options", to_value(presets::options()));

    fn take<T>(r: Result<T, FieldError>, errors: &mut Vec<FieldError>) -> Option<T> {
        r.map_err(|e| errors.push(e)).ok()
    }
    let robot = take(robot.map(|(r, _)| r), &mut errors);
    let soil = take(soil.map(|(s, _)| s), &mut errors);
    let implement = take(implement.map(|(i, _)| i), &mut errors);
    let cycle = take(cycle.map(|(c, _)| c), &mut errors);
    // Without a robot and a soil the controller's missing limits would only repeat that error.
    let controller = if robot.is_some() && soil.is_some() {
        take(controller, &mut errors)
    } else {
        None
    };
    let numerics = take(numerics, &mut errors);
    let options = take(options, &mut errors);
    let (
        Some(robot),
        Some(soil),
        Some(implement),
        Some(cycle),
        Some(controller),
        Some(numerics),
        Some(options),
    ) = (robot, soil, implement, cycle, controller, numerics, options)
    else {
        return Err(ScenarioError { errors });
    };
    let scenario = Scenario {
        robot,
        soil,
        implement,
        cycle,
        controller,
        numerics,
        options,
    };
    scenario.validate()?;
    Ok(scenario)
}

fn to_value<T: serde::Serialize>(v: T) -> Value {
    serde_json::to_value(v).expect("preset types serialize to JSON")
}

/// Overlays `over` onto `base`: objects merge key by key, anything else replaces.
pub fn merge(base: &mut Value, over: &Value) {
    match (base, over) {
        (Value::Object(b), Value::Object(o)) => {
            for (k, v) in o {
                match b.get_mut(k) {
                    Some(slot @ Value::Object(_)) if v.is_object() => merge(slot, v),
                    _ => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (b, o) => *b = o.clone(),
    }
}

/// A part that has named presets: returns the part and the preset's name, if one was used.
fn part<T: DeserializeOwned + serde::Serialize>(
    spec: &Map<String, Value>,
    name: &str,
    default_preset: Option<&str>,
    lookup: fn(&str) -> Option<T>,
    known: &[&str],
) -> Result<(T, Option<String>), FieldError> {
    let (preset, overrides) = match spec.get(name) {
        None => (None, Map::new()),
        Some(Value::String(s)) => (Some(s.clone()), Map::new()),
        Some(Value::Object(o)) => {
            let mut o = o.clone();
            let preset = match o.remove("preset") {
                None => None,
                Some(Value::String(s)) => Some(s),
                Some(_) => {
                    return Err(FieldError::new(
                        format!("{name}.preset"),
                        "must be a string",
                    ));
                }
            };
            (preset, o)
        }
        Some(_) => {
            return Err(FieldError::new(
                name,
                format!("must be a preset name ({}) or an object", known.join(", ")),
            ));
        }
    };
    let preset = preset.or(default_preset.map(str::to_owned));
    let mut base = match &preset {
        Some(p) => match lookup(p) {
            Some(t) => to_value(t),
            None => {
                let field = if spec.get(name).is_some_and(Value::is_object) {
                    format!("{name}.preset")
                } else {
                    name.to_owned()
                };
                return Err(FieldError::new(
                    field,
                    format!("unknown preset \"{p}\"; known: {}", known.join(", ")),
                ));
            }
        },
        None if overrides.is_empty() => {
            return Err(FieldError::new(
                name,
                format!(
                    "is required: a preset name ({}) or an object",
                    known.join(", ")
                ),
            ));
        }
        None => Value::Object(Map::new()),
    };
    merge(&mut base, &Value::Object(overrides));
    Ok((parse(name, base)?, preset))
}

/// A part without named presets: the defaults in `base`, overridden by the user's object.
fn part_with_base<T: DeserializeOwned>(
    spec: &Map<String, Value>,
    name: &str,
    mut base: Value,
) -> Result<T, FieldError> {
    match spec.get(name) {
        None => {}
        Some(o @ Value::Object(_)) => merge(&mut base, o),
        Some(_) => return Err(FieldError::new(name, "must be an object")),
    }
    parse(name, base)
}

/// Deserializes a part, naming the offending field on failure.
fn parse<T: DeserializeOwned>(name: &str, value: Value) -> Result<T, FieldError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let mut field = if path == "." || path.is_empty() { name.to_owned() } else { format!("{name}.{path}") };
        let mut reason = e.into_inner().to_string();
        // serde says "missing field `x`" at the parent; name the field itself.
        if let Some(missing) = reason.strip_prefix("missing field `").and_then(|r| r.strip_suffix('`')) {
            field = format!("{field}.{missing}");
            reason = if name == "controller" && missing.starts_with("slip_limit") {
                "is required: the traction-control limits are known only for a preset robot on a preset soil".into()
            } else {
                "is required".into()
            };
        }
        // serde_path_to_error already ends the path with the unknown key.
        if let Some(rest) = reason.strip_prefix("unknown field `")
            && let Some((_, expected)) = rest.split_once('`') {
                reason = format!("unknown field{}", expected.replacen(", expected", "; expected", 1));
            }
        FieldError::new(field, reason)
    })
}
