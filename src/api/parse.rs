//! JSON text to wire types, with the offending field of a malformed body named by its JSON
//! pointer (RFC 6901), for problem+json errors and CLI messages alike.

use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::Value;

use crate::api::violation::{pointer_escape, FieldViolation};

/// Deserialises `text`, or names the first offending field.
///
/// # Errors
/// A [`FieldViolation`] whose `field` is the JSON pointer of the bad value (for an unknown
/// field, the pointer of that field, as serde_path_to_error records it) and whose message is serde's.
pub fn from_json_str<T: DeserializeOwned + Serialize>(text: &str) -> Result<T, FieldViolation> {
    from_json_slice(text.as_bytes())
}

/// [`from_json_str`] for raw bytes (a request body); invalid UTF-8 is reported at the root.
///
/// # Errors
/// As [`from_json_str`].
pub fn from_json_slice<T: DeserializeOwned + Serialize>(bytes: &[u8]) -> Result<T, FieldViolation> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let value: T = serde_path_to_error::deserialize(de).map_err(path_violation)?;
    let original: serde_json::Value =
        serde_json::from_slice(bytes).map_err(|e| FieldViolation {
            field: String::new(),
            message: e.to_string(),
        })?;
    check_shape(&value, &original)?;
    Ok(value)
}

/// [`from_json_str`] for a JSON value already parsed (or built, e.g. a sweep's request with
/// its overrides applied): no text round trip, so every number stays the bits it was.
///
/// # Errors
/// As [`from_json_str`].
pub fn from_json_value<T: DeserializeOwned + Serialize>(
    original: &Value,
) -> Result<T, FieldViolation> {
    let value: T = serde_path_to_error::deserialize(original).map_err(path_violation)?;
    check_shape(&value, original)?;
    Ok(value)
}

fn path_violation<E: std::fmt::Display>(e: serde_path_to_error::Error<E>) -> FieldViolation {
    let message = e.inner().to_string();
    let mut field = to_pointer(e.path());
    // serde's path ends at the object that lacks the field: name the field itself.
    if let Some(missing) = missing_field(&message) {
        field.push('/');
        field.push_str(&pointer_escape(missing));
    }
    FieldViolation { field, message }
}

/// serde's derived structs also accept a JSON array of their fields by position; the
/// contract says objects. The typed value re-serialised shows where objects belong.
fn check_shape<T: Serialize>(value: &T, original: &Value) -> Result<(), FieldViolation> {
    let shape = serde_json::to_value(value).map_err(|e| FieldViolation {
        field: String::new(),
        message: e.to_string(),
    })?;
    objects_where_expected(&shape, original, &mut String::new())
}

fn objects_where_expected(
    shape: &Value,
    original: &Value,
    pointer: &mut String,
) -> Result<(), FieldViolation> {
    match (shape, original) {
        (Value::Object(_), Value::Array(_)) => Err(FieldViolation {
            field: pointer.clone(),
            message: "invalid type: array, expected an object".into(),
        }),
        (Value::Object(s), Value::Object(o)) => {
            for (key, sv) in s {
                if let Some(ov) = o.get(key) {
                    let len = pointer.len();
                    pointer.push('/');
                    pointer.push_str(&pointer_escape(key));
                    objects_where_expected(sv, ov, pointer)?;
                    pointer.truncate(len);
                }
            }
            Ok(())
        }
        (Value::Array(s), Value::Array(o)) => {
            for (i, (sv, ov)) in s.iter().zip(o).enumerate() {
                let len = pointer.len();
                pointer.push_str(&format!("/{i}"));
                objects_where_expected(sv, ov, pointer)?;
                pointer.truncate(len);
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// The key of serde's "missing field `key`" message (a derive's wording, stable across serde 1).
fn missing_field(message: &str) -> Option<&str> {
    let rest = message.strip_prefix("missing field `")?;
    rest.split_once('`').map(|(key, _)| key)
}

fn to_pointer(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    path.iter()
        .filter_map(|s| match s {
            Segment::Seq { index } => Some(format!("/{index}")),
            Segment::Map { key } => Some(format!("/{}", pointer_escape(key))),
            Segment::Enum { variant } => Some(format!("/{}", pointer_escape(variant))),
            Segment::Unknown => None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::json::PlanRequestJson;

    #[test]
    fn pointers_name_the_field() {
        let e = from_json_str::<PlanRequestJson>(
            r#"{"state": {"center": [0, "x"]}, "reference": [0, 0]}"#,
        )
        .unwrap_err();
        assert_eq!(e.field, "/state/center/1");
        let e = from_json_str::<PlanRequestJson>(
            r#"{"state": {"center": []}, "reference": [], "bogus": 1}"#,
        )
        .unwrap_err();
        assert_eq!(e.field, "/bogus");
        let e = from_json_str::<PlanRequestJson>(r#"{"state": {"center": [0,0,0]}}"#).unwrap_err();
        assert_eq!(e.field, "/reference");
        assert!(e.message.contains("reference"), "{}", e.message);
        let e =
            from_json_str::<PlanRequestJson>(r#"{"state": {}, "reference": [0, 0]}"#).unwrap_err();
        assert_eq!(e.field, "/state/center");
    }

    #[test]
    fn arrays_are_not_objects() {
        let e =
            from_json_str::<PlanRequestJson>(r#"{"state": [[0, 0, 1]], "reference": [0.15, 2]}"#)
                .unwrap_err();
        assert_eq!(e.field, "/state");
        let e = from_json_str::<PlanRequestJson>(
            r#"{"state": {"center": [0, 0, 1]}, "reference": [0, 2], "config": {"weights": [null, null]}}"#,
        )
        .unwrap_err();
        assert_eq!(e.field, "/config/weights");
        let e = from_json_str::<crate::api::json::SessionRequestJson>("[null, null]").unwrap_err();
        assert_eq!(e.field, "");
        let ok = from_json_str::<PlanRequestJson>(
            r#"{"state": {"center": [0, 0, 1]}, "reference": [0, 2], "config": {"horizon": 4.0}}"#,
        )
        .unwrap();
        assert_eq!(ok.config.unwrap().horizon, Some(4));
        assert!(from_json_str::<PlanRequestJson>(
            r#"{"state": {"center": [0, 0, 1]}, "reference": [0, 2], "config": {"horizon": 4.5}}"#
        )
        .is_err());
    }
}
