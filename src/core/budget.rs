//! The compute budget of the work running on this thread: the deadline of the request it
//! serves. Long computations (Monte-Carlo loops, series of conic programs) check it, so
//! every endpoint stops at its deadline instead of only its wait for a compute slot.
//!
//! A thread-local scope rather than a parameter of every numerical function: the numerics
//! stay callable without one (no deadline), and the service sets it once around the work
//! it runs on a compute slot.

use std::cell::Cell;
use std::time::{Duration, Instant};

thread_local! {
    static DEADLINE: Cell<Option<Instant>> = const { Cell::new(None) };
}

/// Runs `work` with `deadline` as this thread's deadline (the earlier of it and an
/// enclosing one), restoring the enclosing deadline afterwards, also on a panic.
pub fn with_deadline<R>(deadline: Instant, work: impl FnOnce() -> R) -> R {
    struct Restore(Option<Instant>);
    impl Drop for Restore {
        fn drop(&mut self) {
            DEADLINE.with(|d| d.set(self.0));
        }
    }
    let outer = DEADLINE.with(Cell::get);
    let _restore = Restore(outer);
    let inner = outer.map_or(deadline, |o| o.min(deadline));
    DEADLINE.with(|d| d.set(Some(inner)));
    work()
}

/// Time left before this thread's deadline; `None` when there is none.
pub fn time_left() -> Option<Duration> {
    DEADLINE
        .with(Cell::get)
        .map(|d| d.saturating_duration_since(Instant::now()))
}

/// Whether this thread's deadline has passed.
pub fn expired() -> bool {
    time_left().is_some_and(|left| left.is_zero())
}

/// Whether `deadline` has passed (for callers that hold it outside the scope).
pub fn expired_at(deadline: Instant) -> bool {
    Instant::now() >= deadline
}

/// A solver time limit (s): `limit`, cut to the time left before the deadline.
pub fn time_limit(limit: f64) -> f64 {
    time_left().map_or(limit, |left| limit.min(left.as_secs_f64()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_deadline_means_no_limit() {
        assert_eq!(time_left(), None);
        assert!(!expired());
        assert_eq!(time_limit(5.0), 5.0);
    }

    #[test]
    fn the_scope_sets_nests_and_restores() {
        let far = Instant::now() + Duration::from_secs(60);
        with_deadline(far, || {
            let left = time_left().unwrap();
            assert!(left > Duration::from_secs(59) && left <= Duration::from_secs(60));
            assert!(time_limit(5.0) == 5.0);
            // An inner, later deadline does not extend the outer one.
            with_deadline(far + Duration::from_secs(60), || {
                assert!(time_left().unwrap() <= Duration::from_secs(60));
            });
            with_deadline(Instant::now(), || {
                assert!(expired());
                assert_eq!(time_limit(5.0), 0.0);
            });
            assert!(!expired());
        });
        assert_eq!(time_left(), None);
    }

    #[test]
    fn a_panic_restores_the_enclosing_deadline() {
        let r = std::panic::catch_unwind(|| with_deadline(Instant::now(), || panic!("boom")));
        assert!(r.is_err());
        assert_eq!(time_left(), None);
    }
}
