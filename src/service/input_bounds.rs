//! `config.input_bounds` (docs/api.md, "Input bounds"), validated: absolute bounds on
//! u = (v, ω) that replace `input_limits` about u*.

use crate::api::json::InputBoundsJson;
use crate::core::config::InputBounds;
use crate::core::unicycle::Input;

use super::validate::{limits, Violations};

/// `lower` and `upper`, two finite entries each within [`limits::MAX_INPUT`], with
/// lower ≤ upper componentwise.
pub fn input_bounds(v: &mut Violations, field: &str, b: &InputBoundsJson) -> Option<InputBounds> {
    let lower = v.vector::<2>(&format!("{field}/lower"), &b.lower, limits::MAX_INPUT);
    let upper = v.vector::<2>(&format!("{field}/upper"), &b.upper, limits::MAX_INPUT);
    let (lower, upper) = (lower?, upper?);
    for (i, name) in ["v", "ω"].iter().enumerate() {
        if lower[i] > upper[i] {
            v.push(
                format!("{field}/lower"),
                format!(
                    "lower {name} ({}) must not exceed upper {name} ({})",
                    lower[i], upper[i]
                ),
            );
            return None;
        }
    }
    Some(InputBounds {
        lower: Input::new(lower[0], lower[1]),
        upper: Input::new(upper[0], upper[1]),
    })
}
