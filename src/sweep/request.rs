//! One run's session request: the spec's base with the preset's fields written out, the
//! run's overrides set by JSON pointer, the perturbation added to the initial centre, then
//! parsed and validated by the service layer exactly as `zonoplan simulate --request` does.

use serde_json::Value;

use super::expand::Run;
use super::spec::{Axis, Spec, SpecError};
use crate::api::json::{MeasurementJson, SessionRequestJson};
use crate::api::parse::from_json_value;
use crate::service::scenarios;
use crate::service::AnySessionRequest;

/// The validated request of `run`.
///
/// # Errors
/// A [`SpecError`] naming the grid axis (or `/base`) whose value the service refused, the
/// run and the request field.
pub fn build(spec: &Spec, run: &Run) -> Result<AnySessionRequest, SpecError> {
    let fail = |field: &str, message: String| {
        let (at, needle) = blame(spec, field);
        SpecError {
            field: at,
            line: None,
            message: format!("run {}: {message}", run.id),
        }
        .at_text(&spec.text, &needle)
    };
    let mut base = spec.base.clone();
    // The preset is chosen first, so that it is the one written out.
    for (axis, &c) in spec.axes.iter().zip(&run.choice) {
        if let Axis::Set {
            pointer, values, ..
        } = axis
        {
            if pointer == "/scenario" {
                set(&mut base, pointer, values[c].clone()).map_err(|m| fail(pointer, m))?;
            }
        }
    }
    let wire: SessionRequestJson = from_json_value(&base)
        .map_err(|v| fail(&v.field, format!("{}: {}", v.field, v.message)))?;
    let mut value = serde_json::to_value(materialize(wire))
        .map_err(|e| fail("", format!("writing the request: {e}")))?;
    for (axis, &c) in spec.axes.iter().zip(&run.choice) {
        if let Axis::Set {
            pointer, values, ..
        } = axis
        {
            set(&mut value, pointer, values[c].clone())
                .map_err(|m| fail(pointer, format!("{pointer}: {m}")))?;
        }
    }
    if let Some(offset) = run.offset {
        perturb(&mut value, offset).map_err(|m| fail("perturb", m))?;
    }
    let wire: SessionRequestJson = from_json_value(&value)
        .map_err(|v| fail(&v.field, format!("{}: {}", v.field, v.message)))?;
    AnySessionRequest::from_json(wire).map_err(|e| {
        let field = e.0.first().map_or("", |v| v.field.as_str());
        fail(field, e.to_string())
    })
}

/// The spec field to blame for a bad request field: the grid axis whose pointer is a prefix
/// of it (the longest), else `/base`; with the text to look for to find its line.
fn blame(spec: &Spec, field: &str) -> (String, String) {
    if field == "perturb" || field.starts_with("/initial_state/center") {
        if let Some(i) = spec.axes.iter().position(|a| matches!(a, Axis::Perturb(_))) {
            return (format!("/grid/{i}/perturb"), "perturb".into());
        }
    }
    let hit = spec
        .axes
        .iter()
        .enumerate()
        .filter_map(|(i, a)| match a {
            Axis::Set { pointer, .. }
                if field == pointer || field.starts_with(&format!("{pointer}/")) =>
            {
                Some((i, pointer))
            }
            // An unknown key below an axis's pointer is reported at the key's parent.
            Axis::Set { pointer, .. } if pointer.starts_with(&format!("{field}/")) => {
                Some((i, pointer))
            }
            _ => None,
        })
        .max_by_key(|(_, p)| p.len());
    match hit {
        Some((i, pointer)) => (format!("/grid/{i} ({pointer})"), pointer.clone()),
        None => ("/base".into(), "base".into()),
    }
}

/// The request with every field the preset supplies written out, so that a pointer such as
/// `/walls/x_max` names a value present in the JSON. Validating it gives the same request
/// as validating `r` (the service overlays the same fields the same way).
pub fn materialize(r: SessionRequestJson) -> SessionRequestJson {
    let name = r.scenario.as_deref().unwrap_or(scenarios::DEFAULT);
    let Some(preset) = scenarios::get(name) else {
        // Validation names the unknown preset.
        return r;
    };
    let b = &preset.spec;
    let (reference, path) = match (r.reference, r.path) {
        (None, None) => match &b.path {
            Some(p) => (None, Some(p.clone())),
            None => (Some(b.reference.clone()), None),
        },
        given => given,
    };
    let measurement = match r.measurement {
        Some(m) => MeasurementJson {
            generators: m.generators.or_else(|| b.measurement.generators.clone()),
            update: m.update.or_else(|| b.measurement.update.clone()),
            seed: m.seed.or(b.measurement.seed),
        },
        None => b.measurement.clone(),
    };
    SessionRequestJson {
        scenario: Some(name.to_string()),
        initial_state: r.initial_state.or_else(|| Some(b.initial_state.clone())),
        reference,
        path,
        walls: r.walls.or_else(|| Some(b.walls.clone())),
        obstacles: r.obstacles.or_else(|| Some(b.obstacles.clone())),
        config: Some(r.config.unwrap_or_default().overlay(&b.config)),
        duration: r.duration.or(Some(b.duration)),
        measurement: Some(measurement),
        include_plans: Some(false),
        failure: r.failure,
    }
}

/// Sets the value at `pointer` (RFC 6901): every step but the last must exist; the last may
/// add a key to an object (the parse then refuses a key the request does not have) or
/// replace an array element.
pub fn set(root: &mut Value, pointer: &str, value: Value) -> Result<(), String> {
    let tokens: Vec<String> = pointer
        .split('/')
        .skip(1)
        .map(|t| t.replace("~1", "/").replace("~0", "~"))
        .collect();
    let Some((last, parents)) = tokens.split_last() else {
        return Err("the pointer names the whole request; name a field".into());
    };
    let mut at = root;
    let mut walked = String::new();
    for t in parents {
        let here = walked.clone();
        walked.push('/');
        walked.push_str(t);
        at = match at {
            Value::Object(m) => m
                .get_mut(t)
                .ok_or_else(|| format!("the request has no {walked}"))?,
            Value::Array(a) => {
                let n = a.len();
                t.parse::<usize>()
                    .ok()
                    .and_then(|i| a.get_mut(i))
                    .ok_or_else(|| format!("{here} has {n} elements; there is no {walked}"))?
            }
            other => return Err(format!("{here} is {}, not an object or array", kind(other))),
        };
    }
    match at {
        Value::Object(m) => {
            m.insert(last.clone(), value);
            Ok(())
        }
        Value::Array(a) => {
            let n = a.len();
            let slot = last
                .parse::<usize>()
                .ok()
                .and_then(|i| a.get_mut(i))
                .ok_or_else(|| format!("{walked} has {n} elements; there is no {pointer}"))?;
            *slot = value;
            Ok(())
        }
        other => Err(format!(
            "{} is {}, not an object or array",
            if walked.is_empty() { "/" } else { &walked },
            kind(other)
        )),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn perturb(value: &mut Value, offset: [f64; 3]) -> Result<(), String> {
    let center = value
        .pointer_mut("/initial_state/center")
        .and_then(Value::as_array_mut)
        .filter(|c| c.len() == 3)
        .ok_or("perturb: /initial_state/center is not 3 numbers")?;
    for (c, d) in center.iter_mut().zip(offset) {
        let x = c
            .as_f64()
            .ok_or("perturb: /initial_state/center is not 3 numbers")?;
        *c = Value::from(x + d);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writing a preset out changes nothing: every preset validates to the same request.
    #[test]
    fn materialized_presets_validate_alike() {
        for name in scenarios::names() {
            let r = SessionRequestJson {
                scenario: Some(name.into()),
                include_plans: Some(false),
                ..Default::default()
            };
            let direct = AnySessionRequest::from_json(r.clone()).unwrap();
            let written = serde_json::to_value(materialize(r)).unwrap();
            let wire: SessionRequestJson = from_json_value(&written).unwrap();
            assert_eq!(
                AnySessionRequest::from_json(wire).unwrap(),
                direct,
                "{name}"
            );
        }
    }

    #[test]
    fn set_adds_keys_and_replaces_elements_but_walks_only_what_exists() {
        let mut v = serde_json::json!({"walls": {"x_max": null}, "obstacles": [{"a": 1}]});
        set(&mut v, "/walls/x_max", 0.2.into()).unwrap();
        set(&mut v, "/obstacles/0/b", 2.into()).unwrap();
        assert_eq!(
            v,
            serde_json::json!({"walls": {"x_max": 0.2}, "obstacles": [{"a": 1, "b": 2}]})
        );
        let e = set(&mut v, "/obstacles/3/velocity", 1.into()).unwrap_err();
        assert!(e.contains("has 1 elements"), "{e}");
        let e = set(&mut v, "/nope/x", 1.into()).unwrap_err();
        assert!(e.contains("no /nope"), "{e}");
        let e = set(&mut v, "/walls/x_max/y", 1.into()).unwrap_err();
        assert!(e.contains("is a number"), "{e}");
    }
}
