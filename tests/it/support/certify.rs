//! Exact containment of sampled states in predicted sets, fast.
//!
//! A predicted set's generators are [known columns | L columns], an L column being a multiple
//! of e_x or e_y. For a trajectory built from known coefficients (those of its start in X_k
//! and, for box tubes, of its inputs), a certificate keeps those coefficients on the known
//! columns and spreads the residual r = x − c − Σ known evenly over the L columns of each
//! axis. ‖ξ‖_∞ ≤ 1 + `CONTAINS_TOL` with an explicitly recomputed residual ‖G ξ + c − x‖_∞ ≤
//! `CERT_SLACK` proves membership (a residual of 1e-12 m is far below the LP's feasibility
//! tolerance, Clarabel `tol_feas` = 1e-10, that `contains` would accept). Outside the interval
//! hull a point is certainly not in the set; otherwise the exact LP (`Zonotope::contains`)
//! decides, when it is asked for.

use nalgebra::DVector;
use zonoplan::core::unicycle::{flow, Input, State};
use zonoplan::core::zonotope::Zonotope;

use super::sample::{state_of, Sampler};

/// Relative tolerance on ‖ξ‖_∞ of a certificate or of the containment LP.
pub const CONTAINS_TOL: f64 = 1e-7;
/// Residual allowed in an explicit certificate x = G ξ + c (m, rad), and on the hull test.
pub const CERT_SLACK: f64 = 1e-12;

/// A zonotope prepared for fast membership tests.
pub struct PreparedSet {
    pub set: Zonotope,
    pub center: State,
    pub columns: Vec<State>,
    pub lower: State,
    pub upper: State,
    /// `Some(axis)` for an L column (a multiple of e_x or e_y), `None` for a known one.
    pub l_axis: Vec<Option<usize>>,
    /// Whether every L column is axis-aligned (else no certificate is tried).
    pub certifiable: bool,
}

impl PreparedSet {
    /// `is_l(i)` says whether column i is an L column.
    pub fn new(set: Zonotope, is_l: impl Fn(usize) -> bool) -> Self {
        let s = Sampler::new(&set);
        let (lo, hi) = set.interval_hull();
        let mut certifiable = true;
        let l_axis = s
            .columns
            .iter()
            .enumerate()
            .map(|(i, g)| {
                if !is_l(i) {
                    return None;
                }
                match (g[0] != 0.0, g[1] != 0.0, g[2] != 0.0) {
                    (true, false, false) => Some(0),
                    (false, true, false) => Some(1),
                    _ => {
                        certifiable = false;
                        Some(0)
                    }
                }
            })
            .collect();
        Self {
            center: s.center,
            columns: s.columns,
            lower: state_of(&lo),
            upper: state_of(&hi),
            l_axis,
            certifiable,
            set,
        }
    }

    /// A set whose first `known` columns are known and the rest L columns.
    pub fn leading(set: Zonotope, known: usize) -> Self {
        Self::new(set, |i| i >= known)
    }

    /// The exact gauge min ‖ξ‖_∞ (the containment LP).
    pub fn lp_norm(&self, x: &State) -> f64 {
        self.set
            .containment_norm(&DVector::from_column_slice(x.as_slice()))
            .expect("containment LP solves")
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// An explicit certificate; `fill` is the largest share of the L tube it used.
    Certified { fill: f64 },
    /// Outside the interval hull: certainly not in the set.
    OutsideHull,
    /// Decided by the exact LP (`Zonotope::contains`).
    Lp(bool),
    /// Inside the hull, no certificate, and the LP was not asked for.
    Undecided,
}

impl Verdict {
    /// Whether the point is known to be outside (an undecided point is not).
    pub fn outside(self) -> bool {
        matches!(self, Self::OutsideHull | Self::Lp(false))
    }
}

/// Whether x lies in the set, for a trajectory with coefficients `known` on the known
/// columns (in column order); the LP decides what the certificate does not when `use_lp`.
pub fn verdict(p: &PreparedSet, x: &State, known: &[f64], use_lp: bool) -> Verdict {
    if (0..3).any(|i| x[i] < p.lower[i] - CERT_SLACK || x[i] > p.upper[i] + CERT_SLACK) {
        return Verdict::OutsideHull;
    }
    if p.certifiable {
        let mut r = x - p.center;
        let mut sums = [0.0f64; 2];
        let mut it = known.iter();
        for (g, axis) in p.columns.iter().zip(&p.l_axis) {
            match axis {
                None => r -= g * *it.next().expect("a coefficient per known column"),
                Some(a) => sums[*a] += g[*a].abs(),
            }
        }
        assert!(it.next().is_none(), "more coefficients than known columns");
        let coef = |a: usize| if sums[a] > 0.0 { r[a] / sums[a] } else { 0.0 };
        let (cx, cy) = (coef(0), coef(1));
        let mut q = p.center;
        let mut norm = 0.0f64;
        let mut it = known.iter();
        for (g, axis) in p.columns.iter().zip(&p.l_axis) {
            let c = match axis {
                None => *it.next().expect("checked above"),
                Some(a) => g[*a].signum() * if *a == 0 { cx } else { cy },
            };
            norm = norm.max(c.abs());
            q += g * c;
        }
        if norm <= 1.0 + CONTAINS_TOL && (q - x).amax() <= CERT_SLACK {
            return Verdict::Certified {
                fill: cx.abs().max(cy.abs()),
            };
        }
    }
    if !use_lp {
        return Verdict::Undecided;
    }
    Verdict::Lp(
        p.set
            .contains(&DVector::from_column_slice(x.as_slice()), CONTAINS_TOL)
            .expect("containment LP solves"),
    )
}

/// What a tube check found.
#[derive(Debug, Default)]
pub struct TubeReport {
    /// Steps checked, and the trajectories started at each (in step order).
    pub steps: usize,
    pub per_step: Vec<usize>,
    /// Steps not checked (no plan, or not the kind of plan the check is for).
    pub skipped: Vec<usize>,
    pub trajectories: usize,
    pub points: usize,
    pub certified: usize,
    pub lp: usize,
    pub lp_cross_checks: usize,
    pub max_lp_norm: f64,
    /// Largest share of the accumulated L tube a certified point used.
    pub max_fill: f64,
    /// Points outside their set (hull or LP), and those of them outside the hull.
    pub outside: usize,
    pub outside_hull: usize,
    /// Points neither certified nor outside the hull, when the LP is not used.
    pub undecided: usize,
    pub first_outside: Option<String>,
}

impl TubeReport {
    /// Starts the count of a checked step.
    pub fn begin_step(&mut self) {
        self.steps += 1;
        self.per_step.push(0);
    }

    pub fn begin_trajectory(&mut self) {
        self.trajectories += 1;
        *self.per_step.last_mut().expect("begin_step first") += 1;
    }

    pub fn record(&mut self, v: Verdict, describe: impl FnOnce() -> String) {
        self.points += 1;
        match v {
            Verdict::Certified { fill } => {
                self.certified += 1;
                self.max_fill = self.max_fill.max(fill);
            }
            Verdict::Lp(_) => self.lp += 1,
            Verdict::OutsideHull => self.outside_hull += 1,
            Verdict::Undecided => self.undecided += 1,
        }
        if v.outside() {
            self.outside += 1;
            if self.first_outside.is_none() {
                self.first_outside = Some(format!("{} ({v:?})", describe()));
            }
        }
    }

    /// The exact LP on a point already decided, which must agree with a certificate.
    pub fn cross_check(&mut self, p: &PreparedSet, x: &State, v: Verdict, at: impl Fn() -> String) {
        let norm = p.lp_norm(x);
        self.lp_cross_checks += 1;
        self.max_lp_norm = self.max_lp_norm.max(norm);
        if matches!(v, Verdict::Certified { .. }) {
            assert!(
                norm <= 1.0 + CONTAINS_TOL,
                "certificate and LP disagree at {}: LP norm {norm}",
                at()
            );
        }
    }

    /// The counts, for the test's output.
    pub fn summary(&self) -> String {
        format!(
            "{} steps, {} trajectories, {} points: {} certified, {} by LP, {} LP cross-checks \
             (max LP ‖ξ‖ {:.9}), max L-tube fill {:.4}, outside {} (outside the hull {}, \
             undecided {})",
            self.steps,
            self.trajectories,
            self.points,
            self.certified,
            self.lp,
            self.lp_cross_checks,
            self.max_lp_norm,
            self.max_fill,
            self.outside,
            self.outside_hull,
            self.undecided
        )
    }

    /// No point was outside its set.
    #[track_caller]
    pub fn assert_all_inside(&self, what: &str) {
        assert_eq!(
            self.outside,
            0,
            "{what}: {} points outside; first: {}",
            self.outside,
            self.first_outside.as_deref().unwrap_or_default()
        );
    }

    /// Adds `other`'s counts to these (a total over runs).
    pub fn absorb(&mut self, other: &TubeReport) {
        self.steps += other.steps;
        self.per_step.extend_from_slice(&other.per_step);
        self.skipped.extend_from_slice(&other.skipped);
        self.trajectories += other.trajectories;
        self.points += other.points;
        self.certified += other.certified;
        self.lp += other.lp;
        self.lp_cross_checks += other.lp_cross_checks;
        self.max_lp_norm = self.max_lp_norm.max(other.max_lp_norm);
        self.max_fill = self.max_fill.max(other.max_fill);
        self.outside += other.outside;
        self.outside_hull += other.outside_hull;
        self.undecided += other.undecided;
        if self.first_outside.is_none() {
            self.first_outside.clone_from(&other.first_outside);
        }
    }

    /// The fewest trajectories any checked step had.
    pub fn min_per_step(&self) -> usize {
        self.per_step.iter().copied().min().unwrap_or(0)
    }
}

/// One step's planned tube against the exact plant: each start (coefficients of X_k's
/// generators) is driven by the planned `controls` through `flow` (step h), and x_j is
/// checked against `sets[j]`, the predicted X_{k+j} prepared with X_k's columns known.
/// Points of the first `cross_checks` starts also go to the exact LP; points without a
/// certificate go to it when `use_lp`.
pub struct PlannedTube<'a> {
    /// Names the step in messages.
    pub label: String,
    pub state: &'a Zonotope,
    pub controls: &'a [Input],
    pub sets: Vec<PreparedSet>,
    pub h: f64,
}

impl PlannedTube<'_> {
    pub fn check(
        &self,
        rep: &mut TubeReport,
        starts: &[Vec<f64>],
        cross_checks: usize,
        use_lp: bool,
    ) {
        let sampler = Sampler::new(self.state);
        rep.begin_step();
        for (s, xi0) in starts.iter().enumerate() {
            rep.begin_trajectory();
            let mut x = sampler.at(xi0);
            for (j, p) in self.sets.iter().enumerate() {
                let v = verdict(p, &x, xi0, use_lp);
                let at = || {
                    format!(
                        "{} j={j} ξ0={xi0:?} x_j={:?} set centre={:?} hull=[{:?}, {:?}]",
                        self.label,
                        x.as_slice(),
                        p.center.as_slice(),
                        p.lower.as_slice(),
                        p.upper.as_slice()
                    )
                };
                if s < cross_checks {
                    rep.cross_check(p, &x, v, at);
                }
                rep.record(v, at);
                if j < self.controls.len() {
                    x = flow(&x, &self.controls[j], self.h);
                }
            }
        }
    }
}
