//! JSON text to wire types, with the offending field of a malformed body named by its JSON
//! pointer (RFC 6901), for problem+json errors and CLI messages alike.

use serde::de::DeserializeOwned;

use crate::service::validate::{pointer_escape, FieldViolation};

/// Deserialises `text`, or names the first offending field.
///
/// # Errors
/// A [`FieldViolation`] whose `field` is the JSON pointer of the bad value (for an unknown
/// field, the pointer of that field, as serde_path_to_error records it) and whose message is serde's.
pub fn from_json_str<T: DeserializeOwned>(text: &str) -> Result<T, FieldViolation> {
    from_json_slice(text.as_bytes())
}

/// [`from_json_str`] for raw bytes (a request body); invalid UTF-8 is reported at the root.
///
/// # Errors
/// As [`from_json_str`].
pub fn from_json_slice<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, FieldViolation> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    serde_path_to_error::deserialize(de).map_err(|e| FieldViolation {
        field: to_pointer(e.path()),
        message: e.inner().to_string(),
    })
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
        assert_eq!(e.field, "");
        assert!(e.message.contains("reference"), "{}", e.message);
    }
}
