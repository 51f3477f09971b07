//! Holds on session work that a test controls, so that a test needing work in flight (a
//! client that leaves, a deadline that passes, a stream seen mid-way) holds it on something
//! it owns instead of betting that the machine is slow. `serve` installs none of these
//! unless a test asks for one; an open or absent gate costs one branch per step.
//!
//! - [`StepGate`], in-process: an [`crate::service::AppState`] can carry one; a session
//!   waits before handing each step on while the gate is closed.
//! - [`FifoGate`], across processes: with `ZONOPLAN_TEST_STEP_GATE=<path of a FIFO>` in
//!   its environment, a process reads one byte from the FIFO before each session step, so
//!   the test that writes the bytes decides how many steps run; closing the writer opens
//!   the gate for good (every read then returns at once).

use std::fs::File;
use std::io::Read;
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::time::Duration;

/// How often a held step looks at its give-up condition (a client gone, a deadline).
const RECHECK: Duration = Duration::from_millis(5);

/// An in-process gate: open, closed, or open for a number of steps.
#[derive(Debug, Default)]
pub struct StepGate {
    state: Mutex<GateState>,
    changed: Condvar,
}

#[derive(Debug, Default)]
struct GateState {
    /// `None`: open. `Some(n)`: n more steps may pass, then it is closed.
    allowance: Option<u64>,
    /// Steps waiting at the gate now.
    held: usize,
}

impl StepGate {
    /// A gate that lets every step through until closed.
    pub fn open() -> Arc<Self> {
        Arc::new(Self::default())
    }

    /// A gate that holds every step until opened or allowed.
    pub fn closed() -> Arc<Self> {
        let gate = Self::open();
        gate.allow(0);
        gate
    }

    /// Lets `steps` more steps pass (over all runs), then holds the rest.
    pub fn allow(&self, steps: u64) {
        self.lock().allowance = Some(steps);
        self.changed.notify_all();
    }

    /// Lets every step through from now on.
    pub fn release(&self) {
        self.lock().allowance = None;
        self.changed.notify_all();
    }

    /// The steps waiting at the gate now.
    pub fn held(&self) -> usize {
        self.lock().held
    }

    /// Waits while the gate is closed, or until `give_up` says the run should stop (it is
    /// looked at every few milliseconds, so a held run still ends at its deadline or when
    /// its client leaves).
    pub fn pass(&self, give_up: impl Fn() -> bool) {
        let mut s = self.lock();
        s.held += 1;
        loop {
            match s.allowance {
                None => break,
                Some(n) if n > 0 => {
                    s.allowance = Some(n - 1);
                    break;
                }
                Some(_) if give_up() => break,
                Some(_) => {
                    s = self
                        .changed
                        .wait_timeout(s, RECHECK)
                        .unwrap_or_else(std::sync::PoisonError::into_inner)
                        .0;
                }
            }
        }
        s.held -= 1;
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, GateState> {
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// The environment variable naming the FIFO of a [`FifoGate`].
pub const FIFO_GATE_ENV: &str = "ZONOPLAN_TEST_STEP_GATE";

/// A gate read from a FIFO that a test writes: one byte lets one step pass.
#[derive(Debug)]
pub struct FifoGate {
    fifo: Mutex<Option<File>>,
    path: String,
}

impl FifoGate {
    /// The process's gate, when `ZONOPLAN_TEST_STEP_GATE` names one (read once).
    pub fn from_env() -> Option<&'static FifoGate> {
        static GATE: OnceLock<Option<FifoGate>> = OnceLock::new();
        GATE.get_or_init(|| {
            std::env::var(FIFO_GATE_ENV).ok().map(|path| FifoGate {
                fifo: Mutex::new(None),
                path,
            })
        })
        .as_ref()
    }

    /// Blocks until the test writes a byte, or has closed its end (then passes at once).
    /// The FIFO is opened at the first step, which waits for the test's writer.
    pub fn pass(&self) {
        let mut fifo = self
            .fifo
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if fifo.is_none() {
            match File::open(&self.path) {
                Ok(f) => *fifo = Some(f),
                Err(e) => {
                    tracing::error!(path = %self.path, error = %e, "cannot open the step gate");
                    return;
                }
            }
        }
        let mut byte = [0u8; 1];
        if let Some(f) = fifo.as_mut() {
            // Ok(0) is the writer gone: the gate stays open from then on.
            let _ = f.read(&mut byte);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_closed_gate_holds_until_allowed() {
        let gate = StepGate::closed();
        let passed = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let worker = {
            let (gate, passed) = (gate.clone(), passed.clone());
            std::thread::spawn(move || {
                for _ in 0..3 {
                    gate.pass(|| false);
                    passed.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                }
            })
        };
        while gate.held() == 0 {
            std::thread::yield_now();
        }
        assert_eq!(passed.load(std::sync::atomic::Ordering::SeqCst), 0);
        gate.allow(2);
        while passed.load(std::sync::atomic::Ordering::SeqCst) < 2 || gate.held() == 0 {
            std::thread::yield_now();
        }
        assert_eq!(passed.load(std::sync::atomic::Ordering::SeqCst), 2);
        gate.release();
        worker.join().unwrap();
        assert_eq!(passed.load(std::sync::atomic::Ordering::SeqCst), 3);
    }

    #[test]
    fn a_held_step_gives_up_when_told() {
        let gate = StepGate::closed();
        let stop = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|s| {
            let waiter = s.spawn(|| gate.pass(|| stop.load(std::sync::atomic::Ordering::SeqCst)));
            while gate.held() == 0 {
                std::thread::yield_now();
            }
            stop.store(true, std::sync::atomic::Ordering::SeqCst);
            waiter.join().unwrap();
        });
        assert_eq!(gate.held(), 0);
    }
}
