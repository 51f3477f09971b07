//! The thesis's Chapter 6 presets, compiled into the binary from `scenarios/scenarios.json`
//! (so nothing is read from disk at run time).

use std::sync::OnceLock;

use serde::Deserialize;

use crate::api::json::ScenarioJson;

/// The scenario a session uses when none is named.
pub const DEFAULT: &str = "default";

const EMBEDDED: &str = include_str!("../../scenarios/scenarios.json");

/// A named preset.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub name: String,
    pub spec: ScenarioJson,
}

#[derive(Deserialize)]
struct File {
    scenarios: serde_json::Map<String, serde_json::Value>,
}

fn parse(text: &str) -> Result<Vec<Scenario>, serde_json::Error> {
    let file: File = serde_json::from_str(text)?;
    file.scenarios
        .into_iter()
        .map(|(name, value)| {
            Ok(Scenario {
                name,
                spec: serde_json::from_value(value)?,
            })
        })
        .collect()
}

/// All presets in file order. The embedded file is checked by a unit test, so an empty
/// list here means a broken build, never a user error.
pub fn all() -> &'static [Scenario] {
    static ALL: OnceLock<Vec<Scenario>> = OnceLock::new();
    ALL.get_or_init(|| parse(EMBEDDED).unwrap_or_default())
}

pub fn get(name: &str) -> Option<&'static Scenario> {
    all().iter().find(|s| s.name == name)
}

pub fn names() -> impl Iterator<Item = &'static str> {
    all().iter().map(|s| s.name.as_str())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_file_has_the_sixteen_presets() {
        let all = parse(EMBEDDED).expect("embedded scenarios parse");
        assert_eq!(all.len(), 16);
        assert_eq!(all[0].name, DEFAULT);
        assert!(get("wall-0.15").is_some());
        assert!(get("actuation-no-wall").is_some());
        assert!(get("nope").is_none());
    }
}
