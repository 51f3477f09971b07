//! Algorithm 1's `sound` bound over one step, as the Monte-Carlo checks of the remainder over
//! a configured U use it: the delta set a box of half-widths `spread` about x*, U relative
//! to u*, the thesis's discretisation (5.47) at (x*, u*).

use nalgebra::DVector;
use zonoplan::core::config::{ErrorBoundMode, InputBox};
use zonoplan::core::error_bound::{estimate, ErrorBoundInput};
use zonoplan::core::unicycle::{discretize, Input, LinearModel, State};
use zonoplan::core::zonotope::Zonotope;

/// (the model at (x*, u*), L_k of `sound` over the box T_k = x* ± `spread` and U).
pub fn sound_one_step(
    x_op: &State,
    u_op: &Input,
    limits: InputBox,
    spread: &DVector<f64>,
    h: f64,
) -> (LinearModel, State) {
    let delta_set = Zonotope::axis_box(DVector::zeros(3), spread);
    let model = discretize(x_op, u_op, h);
    let bound = estimate(&ErrorBoundInput {
        delta_set: &delta_set,
        x_op,
        u_op,
        limits,
        model: &model,
        step: h,
        horizon: 0,
        mode: ErrorBoundMode::Sound,
    })[0];
    (model, bound)
}
