//! Paths at a speed (docs/api.md, "Paths at a speed"): the polyline a session's path
//! describes, arc length along it, the nearest point of it, and the per-step reference a
//! session at `path.speed` plans against.
//!
//! **The polyline.** q_0 is the session's start (the centre of X_0), q_i = the waypoint i − 1:
//! the vehicle drives from where it starts to the first waypoint (the first target of a
//! session without speed too), then from waypoint to waypoint. s is the arc length along it
//! (m), s(q_0) = 0, L the whole length.
//!
//! **The reference at a speed v.** Predicted step j (= 1..N) of session step k aims at
//!
//! ```text
//! σ_{k,j} = min( v·t_{k+j},  s_k + j·h·v_max,  L ),   t_{k+j} = (k + j)·h,
//! p_ref,j = P(σ_{k,j}),
//! ```
//!
//! P(σ) the point at arc length σ, v_max the largest speed the input limits allow
//! (v* + dv_max, or the upper v of `config.input_bounds`), and s_k the vehicle's progress: the arc length of the nearest point of the
//! polyline to the centre of X_k, searched from s_{k−1} on (s_{−1} = 0; ties to the least s).
//! The first term is the schedule; the second keeps the reference within what the vehicle
//! can drive in j steps from where it is, so a vehicle held back (by an obstacle) is not given
//! a reference running away ahead of it; the third holds it at the path's end. The search
//! from s_{k−1} on keeps the progress from running back to an earlier leg that passes near
//! (a path that comes back on itself).

use super::config::PlannerConfig;

/// v_max (m/s): the largest forward speed U allows, v* + dv_max for the thesis's U
/// (dv ∈ [0, dv_max] around u*), the upper v bound of `config.input_bounds` when given.
pub fn max_speed(cfg: &PlannerConfig) -> f64 {
    cfg.operating_input[0] + cfg.input_set().hi[0]
}

/// A polyline q_0, q_1, …, q_m with its cumulative arc lengths.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    points: Vec<[f64; 2]>,
    /// s_i, the arc length at q_i (m); s_0 = 0.
    lengths: Vec<f64>,
}

impl Polyline {
    /// The polyline from `start` through `waypoints` in order.
    pub fn new(start: [f64; 2], waypoints: &[[f64; 2]]) -> Self {
        let mut points = Vec::with_capacity(waypoints.len() + 1);
        points.push(start);
        points.extend_from_slice(waypoints);
        let mut lengths = Vec::with_capacity(points.len());
        let mut s = 0.0;
        lengths.push(s);
        for w in points.windows(2) {
            s += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            lengths.push(s);
        }
        Self { points, lengths }
    }

    /// L (m).
    pub fn length(&self) -> f64 {
        self.lengths.last().copied().unwrap_or(0.0)
    }

    /// The vertices q_0..q_m.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// P(σ): the point at arc length σ, σ clamped to [0, L].
    pub fn point_at(&self, sigma: f64) -> [f64; 2] {
        let last = self.points.len() - 1;
        if sigma.is_nan() || sigma <= 0.0 {
            return self.points[0];
        }
        if sigma >= self.length() {
            return self.points[last];
        }
        // The segment i with s_i ≤ σ < s_{i+1} (a zero-length segment is never chosen).
        let i = self.lengths.partition_point(|&s| s <= sigma) - 1;
        let (a, b) = (self.points[i], self.points[i + 1]);
        let t = (sigma - self.lengths[i]) / (self.lengths[i + 1] - self.lengths[i]);
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    }

    /// The nearest point of the polyline to `p` among those with arc length ≥ `from`:
    /// (its arc length, its distance). Ties go to the least arc length.
    pub fn project(&self, p: [f64; 2], from: f64) -> (f64, f64) {
        let from = from.clamp(0.0, self.length());
        let mut best = (from, f64::INFINITY);
        if self.points.len() == 1 {
            let q = self.points[0];
            return (0.0, (p[0] - q[0]).hypot(p[1] - q[1]));
        }
        for i in 0..self.points.len() - 1 {
            let (s0, s1) = (self.lengths[i], self.lengths[i + 1]);
            if s1 < from {
                continue;
            }
            let (a, b) = (self.points[i], self.points[i + 1]);
            let len = s1 - s0;
            let (t, s) = if len > 0.0 {
                let t_lo = ((from - s0) / len).max(0.0);
                let d = [b[0] - a[0], b[1] - a[1]];
                let t =
                    (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / (len * len)).clamp(t_lo, 1.0);
                (t, s0 + t * len)
            } else {
                (0.0, s0)
            };
            let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            let dist = (p[0] - q[0]).hypot(p[1] - q[1]);
            if dist < best.1 {
                best = (s, dist);
            }
        }
        best
    }

    /// The distance from `p` to the polyline (m).
    pub fn distance(&self, p: [f64; 2]) -> f64 {
        self.project(p, 0.0).1
    }
}

/// σ_{k,j} for j = 1..=n (module docs): min(v·(k + j)·h, s_k + j·h·v_max, L).
pub fn timed_arc_lengths(
    line: &Polyline,
    speed: f64,
    v_max: f64,
    (k, progress): (usize, f64),
    h: f64,
    n: usize,
) -> impl Iterator<Item = f64> + '_ {
    let v_max = v_max.max(0.0);
    (1..=n).map(move |j| {
        let scheduled = speed * ((k + j) as f64 * h);
        let followable = progress + j as f64 * h * v_max;
        scheduled.min(followable).min(line.length())
    })
}

/// A path followed at a speed: the polyline and the progress s_k, kept from step to step.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedPath {
    line: Polyline,
    /// v (m/s).
    speed: f64,
    /// v_max (m/s): the largest speed the input limits allow.
    v_max: f64,
    /// s_{k−1}, the progress of the last step (m).
    progress: f64,
}

impl TimedPath {
    pub fn new(line: Polyline, speed: f64, v_max: f64) -> Self {
        Self {
            line,
            speed,
            v_max,
            progress: 0.0,
        }
    }

    /// Step k with the centre of X_k at `position`: updates s_k and gives p_ref of predicted
    /// steps j = 1..=n (module docs).
    pub fn references(&mut self, k: usize, position: [f64; 2], h: f64, n: usize) -> Vec<[f64; 2]> {
        self.progress = self.line.project(position, self.progress).0;
        timed_arc_lengths(&self.line, self.speed, self.v_max, (k, self.progress), h, n)
            .map(|s| self.line.point_at(s))
            .collect()
    }

    /// s_k of the last step (m).
    pub fn progress(&self) -> f64 {
        self.progress
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_length_points_and_projection_on_an_l() {
        // (0, 0) → (0, 1) → (1, 1): L = 2.
        let line = Polyline::new([0.0, 0.0], &[[0.0, 1.0], [1.0, 1.0]]);
        assert_eq!(line.length(), 2.0);
        assert_eq!(line.point_at(-1.0), [0.0, 0.0]);
        assert_eq!(line.point_at(0.5), [0.0, 0.5]);
        assert_eq!(line.point_at(1.0), [0.0, 1.0]);
        assert_eq!(line.point_at(1.25), [0.25, 1.0]);
        assert_eq!(line.point_at(5.0), [1.0, 1.0]);
        assert_eq!(line.project([0.5, 0.25], 0.0), (0.25, 0.5));
        assert_eq!(line.project([0.75, 2.0], 0.0), (1.75, 1.0));
        // From s = 1.5 on, the nearest point to (0, 0.5) is (0.5, 1).
        let (s, d) = line.project([0.0, 0.5], 1.5);
        assert_eq!(s, 1.5);
        assert!((d - 0.5f64.hypot(0.5)).abs() < 1e-15);
        assert_eq!(line.distance([2.0, 1.0]), 1.0);
    }

    #[test]
    fn repeated_and_single_points_are_no_trouble() {
        let line = Polyline::new([0.0, 0.0], &[[0.0, 0.0], [0.0, 1.0]]);
        assert_eq!(line.length(), 1.0);
        assert_eq!(line.point_at(0.0), [0.0, 0.0]);
        assert_eq!(line.point_at(0.5), [0.0, 0.5]);
        let dot = Polyline::new([1.0, 1.0], &[[1.0, 1.0]]);
        assert_eq!(dot.length(), 0.0);
        assert_eq!(dot.point_at(3.0), [1.0, 1.0]);
        assert_eq!(dot.project([1.0, 2.0], 0.0), (0.0, 1.0));
    }

    #[test]
    fn the_schedule_the_follow_limit_and_the_end_each_bind() {
        let line = Polyline::new([0.0, 0.0], &[[0.0, 1.0]]);
        // v = 0.4 m/s, h = 0.1 s, v_max = 0.5: at k = 2 from s_k = 0.08 the schedule binds.
        let s: Vec<f64> = timed_arc_lengths(&line, 0.4, 0.5, (2, 0.08), 0.1, 3).collect();
        let want = [0.4 * (3.0 * 0.1), 0.4 * (4.0 * 0.1), 0.4 * (5.0 * 0.1)];
        assert_eq!(s, want);
        // Held back at s_k = 0: j·h·v_max binds.
        let s: Vec<f64> = timed_arc_lengths(&line, 0.4, 0.5, (20, 0.0), 0.1, 2).collect();
        assert_eq!(s, [0.1 * 0.5, 2.0 * 0.1 * 0.5]);
        // Late in the run: the end.
        let s: Vec<f64> = timed_arc_lengths(&line, 0.4, 0.5, (30, 0.99), 0.1, 2).collect();
        assert_eq!(s, [1.0, 1.0]);
    }

    #[test]
    fn progress_never_runs_back_to_an_earlier_leg() {
        // Out along y = 0 and back along y = 0.1: a vehicle on the way back at (0.2, 0.04)
        // stays on the way back though the way out passes nearer.
        let line = Polyline::new([0.0, 0.0], &[[1.0, 0.0], [1.0, 0.1], [0.0, 0.1]]);
        let mut path = TimedPath::new(line, 1.0, 2.0);
        path.references(0, [0.0, 0.0], 0.1, 1);
        path.references(1, [1.0, 0.05], 0.1, 1);
        assert!((path.progress() - 1.05).abs() < 1e-12);
        path.references(2, [0.2, 0.04], 0.1, 1);
        assert!((path.progress() - 1.9).abs() < 1e-12, "{}", path.progress());
        let (s, _) = Polyline::new([0.0, 0.0], &[[1.0, 0.0], [1.0, 0.1], [0.0, 0.1]])
            .project([0.2, 0.04], 0.0);
        assert!((s - 0.2).abs() < 1e-12, "the way out is the nearer: {s}");
    }
}
