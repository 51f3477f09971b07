//! The MPC QP in its uncondensed, banded form, stage by stage: states dx_j and inputs du_j
//! as variables, the dynamics as equalities, and each inequality one row of one stage —
//! a·p_j ≤ β on the position of step j, or a bound on one input component. Shared by the
//! Riccati interior-point method ([`super::interior_point`]) and the exact active-set
//! polish ([`super::polish`]). Inequality ids are those of [`ConstraintNumbering`]; the
//! rows of step 0 do not depend on u and are only checked ([`StageRows::fill`]).

use nalgebra::SVector;

use super::{Constraint, ConstraintNumbering, MpcQp};

/// Where inequality `id` acts and how: C_id z ≤ d_id with C_id a unit normal on p_j or ±1
/// on one component of du_j.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Row {
    /// n·p_step ≤ d (n of unit length).
    Position { step: usize, normal: [f64; 2] },
    /// sign·du_step[component] ≤ d (sign +1: upper bound, −1: lower bound).
    Input {
        step: usize,
        component: usize,
        sign: f64,
    },
}

/// The inequalities of one QP, normalised, sized once for (N, rows per step).
#[derive(Debug, Clone)]
pub struct StageRows<const NU: usize = 2> {
    pub numbering: ConstraintNumbering<NU>,
    rows: Vec<Row>,
    d: Vec<f64>,
}

impl<const NU: usize> StageRows<NU> {
    pub fn new(numbering: ConstraintNumbering<NU>) -> Self {
        let m = numbering.n_constraints();
        Self {
            numbering,
            rows: Vec::with_capacity(m),
            d: Vec::with_capacity(m),
        }
    }

    pub fn capacities(&self) -> [usize; 2] {
        [self.rows.capacity(), self.d.capacity()]
    }

    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    pub fn row(&self, id: usize) -> Row {
        self.rows[id]
    }

    pub fn d(&self, id: usize) -> f64 {
        self.d[id]
    }

    /// Loads the rows of `qp` (normalised to |a| = 1, as the condensed solver does). False
    /// if a row of step 0 is violated by more than `feas_tol`: then no u is feasible.
    pub fn fill<const NX: usize>(&mut self, qp: &MpcQp<'_, NX, NU>, feas_tol: f64) -> bool {
        let rps = qp.rows_per_step;
        let unit = |k: usize| {
            let a = qp.rows[k];
            let s = a[0].hypot(a[1]);
            let s = if s > 0.0 { s } else { 1.0 };
            ([a[0] / s, a[1] / s], qp.bounds[k] / s)
        };
        for r in 0..rps {
            let (n, beta) = unit(r);
            if n[0] * qp.dx0[0] + n[1] * qp.dx0[1] - beta > feas_tol {
                return false;
            }
        }
        self.rows.clear();
        self.d.clear();
        for id in 0..self.numbering.n_constraints() {
            let c = self.numbering.decode(id).expect("id below n_constraints");
            let (row, d) = match c {
                Constraint::State { step, row } => {
                    let (normal, beta) = unit(step * rps + row);
                    (Row::Position { step, normal }, beta)
                }
                Constraint::InputUpper { step, component } => (
                    Row::Input {
                        step,
                        component,
                        sign: 1.0,
                    },
                    qp.input_hi[step][component],
                ),
                Constraint::InputLower { step, component } => (
                    Row::Input {
                        step,
                        component,
                        sign: -1.0,
                    },
                    -qp.input_lo[step][component],
                ),
            };
            self.rows.push(row);
            self.d.push(d);
        }
        true
    }

    /// C_id z at states `x` (dx_0..dx_N) and inputs `u` (du_0..du_{N−1}).
    pub fn eval<const NX: usize>(
        &self,
        id: usize,
        x: &[SVector<f64, NX>],
        u: &[SVector<f64, NU>],
    ) -> f64 {
        match self.rows[id] {
            Row::Position { step, normal } => normal[0] * x[step][0] + normal[1] * x[step][1],
            Row::Input {
                step,
                component,
                sign,
            } => sign * u[step][component],
        }
    }

    /// Largest C_id z − d_id over every inequality (≤ 0 when feasible).
    pub fn max_violation<const NX: usize>(
        &self,
        x: &[SVector<f64, NX>],
        u: &[SVector<f64, NU>],
    ) -> f64 {
        (0..self.rows.len()).fold(f64::NEG_INFINITY, |m, id| {
            m.max(self.eval(id, x, u) - self.d[id])
        })
    }
}

/// dx_0..dx_N under `u` from the dynamics of `qp`, into `x` (no allocation once sized).
pub fn simulate_into<const NX: usize, const NU: usize>(
    qp: &MpcQp<'_, NX, NU>,
    u: &[SVector<f64, NU>],
    x: &mut Vec<SVector<f64, NX>>,
) {
    x.clear();
    x.push(qp.dx0);
    for j in 0..qp.horizon {
        let next = qp.a[j] * x[j] + qp.b[j] * u[j] + qp.c[j];
        x.push(next);
    }
}

/// The objective of the module docs of [`super`] at (x, u), constant included.
pub fn objective<const NX: usize, const NU: usize>(
    qp: &MpcQp<'_, NX, NU>,
    x: &[SVector<f64, NX>],
    u: &[SVector<f64, NU>],
) -> f64 {
    let mut f = 0.0;
    for (j, xj) in x.iter().enumerate() {
        let (w, q) = (qp.w[j], qp.q[j]);
        f += w[0] * xj[0] * xj[0] + w[1] * xj[1] * xj[1] + q[0] * xj[0] + q[1] * xj[1];
    }
    for uj in u {
        let mut input = qp.r[0] * uj[0] * uj[0];
        for i in 1..NU {
            input += qp.r[i] * uj[i] * uj[i];
        }
        f += input;
    }
    f
}

/// The objective's scale for the interior-point iterations and the polish: 2·min(r), the
/// smallest input curvature (at least 1e-300). Both work on the objective divided by it,
/// so that the input curvature is 1, like the rows (unit normals in metres, input bounds of
/// order 1), and the multipliers start (y = 1) within a few orders of their values.
/// Unscaled, the planner's weights (1e3 on inputs, 1e4 on positions, 1e6 terminal) need
/// multipliers of order 1e5: the iterates lose centrality on the way (a box row with
/// s = 1.5 holding y = 2e3) and stall at μ ≈ 1e2 until the iteration cap. Scaled by the
/// largest curvature instead, the steering input's curvature is 1e-3 against the barrier's
/// push μ/s, and the iterates swing it from one bound to the other with period 3. The
/// optimum, the active set and every multiplier's sign are unchanged; y is scaled by
/// 1 / scale. In the polish the KKT blocks are then of one order, the static
/// regularisation is small against all of them, and the refinement's residual test is
/// relative to a right-hand side of moderate size.
pub fn cost_scale<const NX: usize, const NU: usize>(qp: &MpcQp<'_, NX, NU>) -> f64 {
    (2.0 * qp.r.iter().copied().fold(f64::INFINITY, f64::min)).max(1e-300)
}
