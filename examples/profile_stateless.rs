//! The stateless plan request in a loop, for a profiler: `PlannerService::plan` of the load
//! test's request (`tight`, N = 4, no warm start) with the active-set solver, as
//! `benches/qp_solvers.rs`'s `stateless/active_set` times it.
//!
//! ```sh
//! cargo build --release --example profile_stateless
//! valgrind --tool=callgrind target/release/examples/profile_stateless 500
//! perf record -g target/release/examples/profile_stateless 20000
//! target/release/examples/profile_stateless trace
//! ```
//!
//! The argument is the number of plans (default 20,000); it prints the mean wall time per
//! plan. `trace` prints the iterates of one plan instead (kind, certified, settled).

use std::hint::black_box;
use std::time::Instant;

use zonoplan::core::config::QpSolverKind;
use zonoplan::service::request::PlanRequest;
use zonoplan::service::PlannerService;

fn request() -> PlanRequest {
    let mut wire = zonoplan::loadtest::default_plan_request();
    if let Some(config) = wire.config.as_mut() {
        config.qp_solver = Some(QpSolverKind::ActiveSet.as_str().into());
    }
    PlanRequest::try_from(wire).expect("the load test's request is valid")
}

fn main() {
    let service = PlannerService::default();
    let req = request();
    let arg = std::env::args().nth(1);
    if arg.as_deref() == Some("trace") {
        let step = service.plan(&req).expect("a plan");
        for it in step.tight.iter().flat_map(|t| &t.iterates) {
            println!(
                "{:?}: certified {}, settled {}",
                it.fraction(),
                it.certified,
                it.settled
            );
        }
        return;
    }
    let n: usize = arg.and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let started = Instant::now();
    for _ in 0..n {
        black_box(service.plan(black_box(&req)).expect("a plan"));
    }
    let per_plan = started.elapsed().as_secs_f64() * 1e6 / n.max(1) as f64;
    println!("{n} plans, {per_plan:.2} µs per plan");
}
