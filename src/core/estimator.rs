//! The next-state estimate of Algorithm 2, lines 6–8: the prediction X̂_{k+1} (5.72) and the
//! measurement update X_{k+1} ⊇ X̂_{k+1} ∩ M_{k+1} (5.16)/(5.17), computed through the
//! constrained-zonotope intersection (5.10)/(5.14) and an enclosing zonotope.
//!
//! The prediction is (5.72) linearised at (x*, u*) = (c_k, u_k) — the centre of X_k and the
//! input actually applied — so δu = 0 and the Lagrange remainder L_k only has to cover the
//! heading spread of X_k. That makes it sound for *every* applied input (the planned one, a
//! fallback, or a failed actuator's), whatever error-bound mode planned it: the estimate
//! must contain the true state even when the `thesis` planning bound does not.

use nalgebra::{DMatrix, DVector, SVector};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::ccg::{Ccg, CcgError};

use super::interval::Interval;
use super::model::unicycle::remainder_bound;
use super::unicycle::{flow_and_jacobians, Input, State};
use super::zonotope::Zonotope;

/// X̂_{k+1} = φ(c_k, u_k) + Φ_x (X_k − c_k) ⊕ L_k (5.72), with Φ_x = ∂φ/∂x the exact
/// one-step Jacobian and L_k = [ℓ_x, ℓ_y, 0] the remainder over θ ∈ Θ(X_k) for the fixed
/// input (φ is affine in x and y, and exactly θ + ωh in θ).
pub fn predict(set: &Zonotope, u: &Input, h: f64) -> Zonotope {
    let c = set.center();
    let centre = State::new(c[0], c[1], c[2]);
    let (next, a, _) = flow_and_jacobians(&centre, u, h);
    let theta = Interval::centered(c[2], set.radius()[2]);
    let l = remainder_bound(
        theta,
        Interval::point(u[0]),
        Interval::point(u[1]),
        (c[2], u[0], u[1]),
        h,
    );
    let a = DMatrix::from_column_slice(3, 3, a.as_slice());
    let generators = a * set.generators();
    let linear = Zonotope::new(DVector::from_column_slice(next.as_slice()), generators)
        .expect("a linear image keeps the dimensions");
    let error = Zonotope::axis_box(DVector::zeros(3), &DVector::from_vec(vec![l[0], l[1], 0.0]));
    linear.minkowski_sum(&error)
}

/// y = x + G_M ξ with ξ uniform in [−1, 1]^m: a measurement inside M = (G_M, x), of any
/// model's state.
pub fn measure<const NX: usize>(
    x: &SVector<f64, NX>,
    generators: &DMatrix<f64>,
    rng: &mut ChaCha8Rng,
) -> SVector<f64, NX> {
    let xi = DVector::from_fn(generators.ncols(), |_, _| rng.random_range(-1.0..=1.0));
    let noise = generators * xi;
    SVector::from_fn(|i, _| x[i] + noise[i])
}

/// M = (G_M, y), the set of states consistent with the measurement y (5.16, E_v V = G_M).
pub fn measurement_set<const NX: usize>(
    y: &SVector<f64, NX>,
    generators: &DMatrix<f64>,
) -> Zonotope {
    let c = DVector::from_column_slice(y.as_slice());
    Zonotope::new(c.clone(), generators.clone()).unwrap_or_else(|_| Zonotope::point(c))
}

/// Why an intersection update fell back to the measurement set alone.
#[derive(Debug, thiserror::Error)]
pub enum UpdateError {
    #[error("the prediction and the measurement set do not intersect")]
    Empty,
    #[error(transparent)]
    Set(#[from] CcgError),
}

/// X_{k+1} = the interval hull of X̂_{k+1} ∩_I M_{k+1} (5.10 with R = I): 2n certified
/// support LPs of the constrained zonotope ([`Ccg::bounding_box`]).
///
/// Why the interval hull and not [`Ccg::enclosing_zonotope`] (the smallest-volume
/// parallelotope of one step): in the closed loop the tilted parallelotopes stick out of the
/// next measurement box, and the sets grow. Over all 16 scenarios (`tight`, seed 1) the
/// interval hull gave mean widths 4.66 / 3.61 mm (x / y) against 4.84 / 4.25 mm at the
/// default, no wider in any scenario (narrower in y in all 16), and it is 5–8 times
/// faster per update.
pub fn intersect(prediction: &Zonotope, measurement: &Zonotope) -> Result<Zonotope, UpdateError> {
    let n = prediction.dim();
    let meet = Ccg::from_zonotope(prediction)
        .intersect(&Ccg::from_zonotope(measurement), &DMatrix::identity(n, n))?;
    match meet.bounding_box() {
        Ok((lo, hi)) => Ok(Zonotope::axis_box((&lo + &hi) * 0.5, &((&hi - &lo) * 0.5))),
        Err(CcgError::Empty) => Err(UpdateError::Empty),
        Err(e) => Err(e.into()),
    }
}
