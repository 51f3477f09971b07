//! The presets, compiled into the binary from `scenarios/scenarios.json` (so nothing is read
//! from disk at run time): the thesis's sixteen Chapter 6 scenarios (their `source` names
//! the thesis table), the obstacle presets (docs/api.md, "Presets with obstacles") and the
//! passive-safety presets (docs/error-bounds.md, "Passive safety").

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

fn parsed() -> &'static Result<Vec<Scenario>, String> {
    static ALL: OnceLock<Result<Vec<Scenario>, String>> = OnceLock::new();
    ALL.get_or_init(|| match parse(EMBEDDED) {
        Ok(all) if all.is_empty() => Err("it holds no scenario".into()),
        Ok(all) => Ok(all),
        Err(e) => Err(e.to_string()),
    })
}

/// Checks the embedded presets, for start-up: a server or CLI whose presets do not parse
/// refuses to start with this message rather than serve zero scenarios.
///
/// # Errors
/// What is wrong with the embedded `scenarios/scenarios.json`.
pub fn check() -> Result<usize, String> {
    parsed()
        .as_ref()
        .map(Vec::len)
        .map_err(|e| format!("the embedded scenarios/scenarios.json is broken: {e}"))
}

/// All presets in file order.
///
/// # Panics
/// If the embedded file is broken, which the build script and [`check`] at start-up
/// already refuse: a broken build, never a user error.
pub fn all() -> &'static [Scenario] {
    match parsed() {
        Ok(all) => all,
        Err(e) => panic!("the embedded scenarios/scenarios.json is broken: {e}"),
    }
}

impl Scenario {
    /// One of the thesis's Chapter 6 scenarios (its source is a thesis table).
    pub fn is_thesis(&self) -> bool {
        self.spec.source.starts_with("Table")
    }

    /// Whether `core::generic` plans it (`omni`, `unicycle_dynamic`; docs/motion-models.md)
    /// rather than the unicycle's planner.
    pub fn is_generic_model(&self) -> bool {
        super::models::kind_of(Some(&self.spec.config)).is_some()
    }
}

/// The names of the thesis's Chapter 6 scenarios, in file order.
pub fn thesis_names() -> impl Iterator<Item = &'static str> {
    all()
        .iter()
        .filter(|s| s.is_thesis())
        .map(|s| s.name.as_str())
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
    use crate::api::json::ObstacleJson;

    #[test]
    fn a_broken_file_is_an_error_not_an_empty_list() {
        assert!(parse(r#"{"scenarios": {"x": {"duration": "long"}}}"#).is_err());
        assert!(parse("{").is_err());
        assert_eq!(check(), Ok(32));
    }

    #[test]
    fn embedded_file_has_the_sixteen_thesis_presets_nine_with_obstacles_and_two_passive() {
        let all = parse(EMBEDDED).expect("embedded scenarios parse");
        assert_eq!(all.len(), 32);
        // One preset per motion model of core::generic.
        for (name, kind, dim) in [
            ("omni-doorway", "omni", 3),
            ("dynamic-discs", "unicycle_dynamic", 5),
        ] {
            let s = &get(name).expect("a motion-model preset").spec;
            assert_eq!(s.config.model.as_ref().map(|m| m.kind.as_str()), Some(kind));
            assert_eq!(s.initial_state.center.len(), dim, "{name}");
        }
        assert_eq!(thesis_names().count(), 16);
        for name in [
            "diagonal-wall",
            "slalom",
            "doorway",
            "disc-field",
            "crossing",
            "thin-wall",
            "thin-wall-waypoints",
            "thin-post",
            "sweeping-bar",
        ] {
            let s = get(name).expect("an obstacle preset");
            assert!(!s.is_thesis() && !s.spec.obstacles.is_empty(), "{name}");
        }
        // Passive safety on: one walls-only, one with a moving obstacle.
        for (name, moving) in [("passive-wall", false), ("passive-crossing", true)] {
            let s = get(name).expect("a passive-safety preset");
            let passive = s.spec.config.passive_safety.as_ref().expect("on");
            assert_eq!(passive.failures.as_ref().map(Vec::len), Some(3), "{name}");
            let moves = |o: &ObstacleJson| match o {
                ObstacleJson::Polygon { velocity, .. } | ObstacleJson::Disc { velocity, .. } => {
                    velocity
                        .as_ref()
                        .is_some_and(|v| v.iter().any(|&x| x != 0.0))
                }
                ObstacleJson::HalfPlane { .. } => false,
            };
            assert_eq!(s.spec.obstacles.iter().any(moves), moving, "{name}");
        }
        // A path at a speed.
        let speed = get("path-speed").and_then(|s| s.spec.path.as_ref()?.speed);
        assert_eq!(speed, Some(0.4));
        // acados' diff_drive world: its limits, a body, three discs, N = 20.
        let dd = &get("diff-drive-discs").expect("the diff-drive preset").spec;
        assert!(dd.config.acceleration_limits.is_some() && dd.config.footprint.is_some());
        assert_eq!((dd.obstacles.len(), dd.config.horizon), (3, Some(20)));
        // An Ackermann car among boxes.
        let car = &get("ackermann-turn").expect("the ackermann preset").spec;
        let model = car.config.model.as_ref().expect("a model");
        assert_eq!(model.kind, "ackermann");
        assert_eq!(car.obstacles.len(), 2);
        assert_eq!(all[0].name, DEFAULT);
        assert!(get("wall-0.15").is_some());
        assert!(get("actuation-no-wall").is_some());
        assert!(get("nope").is_none());
    }
}
