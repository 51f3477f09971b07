//! The command line: `simulate`, `scenarios`, `plan`, `sweep` (in `crate::sweep`). Every
//! failure is one line on stderr and a non-zero exit status, never a panic.

use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use crate::api::json::{
    AccelerationLimitsJson, ConfigJson, FailureJson, FootprintJson, InputBoundsJson,
    MeasurementJson, ModelJson, PassiveSafetyJson, PlanRequestJson, PropagateRequestJson,
    SessionRequestJson, VerifyRequestJson,
};
use crate::api::render;
use crate::core::config::QpSolverKind;
use crate::core::passive::{passive_safety, PassiveReport};
use crate::core::session::{FailureMode, SessionMetrics};
use crate::service::request::PlanRequest;
use crate::service::{
    any_session::StepItem, figures, models, scenarios, AnySessionRequest, AnyVerifyRequest,
    PlannerService, PropagateRequest, ServiceError,
};

/// `println!` that does not panic when stdout is closed (`zonoplan … | head`): the rest of
/// the output is dropped instead.
macro_rules! outln {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

#[derive(Debug, Parser)]
#[command(
    name = "zonoplan",
    version,
    about = "Passively safe trajectory planning with zonotopes (MPC + Lagrange-remainder error bounds)"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ErrorBoundArg {
    Tight,
    Sound,
    Thesis,
}

impl ErrorBoundArg {
    fn as_str(self) -> &'static str {
        match self {
            Self::Tight => "tight",
            Self::Sound => "sound",
            Self::Thesis => "thesis",
        }
    }
}

/// `config.qp_solver` (docs/api.md).
#[derive(Debug, Clone, Copy, ValueEnum)]
enum QpSolverArg {
    Auto,
    Clarabel,
    // The wire name, so that the flag and `config.qp_solver` are spelt alike.
    #[value(name = "active_set")]
    ActiveSet,
    Riccati,
}

impl QpSolverArg {
    fn kind(self) -> QpSolverKind {
        match self {
            Self::Auto => QpSolverKind::Auto,
            Self::Clarabel => QpSolverKind::Clarabel,
            Self::ActiveSet => QpSolverKind::ActiveSet,
            Self::Riccati => QpSolverKind::Riccati,
        }
    }
}

/// `--qp-solver` and the passive-safety flags, on every command that plans.
#[derive(Debug, Clone, clap::Args)]
struct SolverArgs {
    /// Which QP solver plans [default: the request's, else auto].
    #[arg(long, value_enum)]
    qp_solver: Option<QpSolverArg>,
    /// Plan for passive safety: every predicted set's continuation under these failures
    /// (comma-separated) stays clear for the failure horizon (`config.passive_safety`).
    #[arg(long, value_enum, value_delimiter = ',')]
    passive_safety: Vec<FailureModeArg>,
    /// The failure horizon T (s) of passive safety [default: N·h]; alone, it plans for
    /// all three failures.
    #[arg(long)]
    passive_horizon: Option<f64>,
    /// The vehicle's body (`config.footprint`): `disc:R` or `polygon:X,Y;X,Y;...` (m, body
    /// frame, convex; docs/footprint.md).
    #[arg(long, value_parser = parse_footprint)]
    footprint: Option<FootprintJson>,
    /// Limits on consecutive inputs (`config.acceleration_limits`): A_MIN,A_MAX,ALPHA_MAX
    /// (m/s², m/s², rad/s²; docs/acceleration-limits.md).
    #[arg(long, value_parser = parse_acceleration_limits, allow_hyphen_values = true)]
    acceleration_limits: Option<AccelerationLimitsJson>,
    /// Absolute bounds on the inputs (`config.input_bounds`): V_MIN,V_MAX,W_MIN,W_MAX (m/s,
    /// rad/s); they replace the input limits about u* (docs/api.md, "Input bounds").
    #[arg(long, value_parser = parse_input_bounds, allow_hyphen_values = true)]
    input_bounds: Option<InputBoundsJson>,
    /// The motion model (`config.model`): `unicycle`, `ackermann:WHEELBASE,MAX_STEERING`, `omni` or `unicycle_dynamic`
    /// (m, rad; docs/ackermann.md).
    #[arg(long, value_parser = parse_model)]
    model: Option<ModelJson>,
}

/// The vehicle's body, its input bounds and its acceleration limits, when any is set.
fn body_line(cfg: &crate::core::config::PlannerConfig) -> Option<String> {
    use crate::core::footprint::Footprint;
    let body = match &cfg.footprint {
        Footprint::Point => None,
        Footprint::Disc { radius } => Some(format!("footprint disc r = {radius} m")),
        Footprint::Polygon { vertices } => Some(format!(
            "footprint polygon of {} vertices, reach {:.4} m",
            vertices.len(),
            cfg.footprint.reach()
        )),
    };
    let model = match cfg.model {
        crate::core::motion::MotionModel::Unicycle => None,
        crate::core::motion::MotionModel::Ackermann {
            wheelbase,
            max_steering,
        } => Some(format!(
            "model ackermann, wheelbase {wheelbase} m, max steering {max_steering} rad \
             (least turning radius {:.4} m)",
            cfg.model.min_turning_radius().unwrap_or(f64::INFINITY)
        )),
    };
    let bounds = cfg.input_bounds.map(|b| {
        format!(
            "input bounds v in [{}, {}] m/s, w in [{}, {}] rad/s",
            b.lower[0], b.upper[0], b.lower[1], b.upper[1]
        )
    });
    let limits = cfg.acceleration_limits.map(|a| {
        format!(
            "acceleration limits a in [{}, {}] m/s^2, |alpha| <= {} rad/s^2",
            a.linear[0], a.linear[1], a.angular
        )
    });
    let parts: Vec<String> = model
        .into_iter()
        .chain(body)
        .chain(bounds)
        .chain(limits)
        .collect();
    (!parts.is_empty()).then(|| parts.join("; "))
}

/// `A_MIN,A_MAX,ALPHA_MAX` as the wire's acceleration limits (the service validates them).
fn parse_acceleration_limits(s: &str) -> Result<AccelerationLimitsJson, String> {
    let v = s
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|e| format!("{x:?}: {e}")))
        .collect::<Result<Vec<f64>, _>>()?;
    match v[..] {
        [lo, hi, angular] => Ok(AccelerationLimitsJson {
            linear: vec![lo, hi],
            angular,
            lateral: None,
        }),
        _ => Err(format!(
            "expected A_MIN,A_MAX,ALPHA_MAX, got {} numbers",
            v.len()
        )),
    }
}

/// `unicycle`, `omni`, `unicycle_dynamic` or `ackermann:L,DELTA_MAX` as the wire's model (the service
/// validates it).
fn parse_model(s: &str) -> Result<ModelJson, String> {
    match s.split_once(':') {
        None if matches!(s, "unicycle" | "omni" | "unicycle_dynamic") => Ok(ModelJson {
            kind: s.into(),
            ..ModelJson::default()
        }),
        Some(("ackermann", rest)) => {
            let v = rest
                .split(',')
                .map(|x| x.trim().parse::<f64>().map_err(|e| format!("{x:?}: {e}")))
                .collect::<Result<Vec<f64>, _>>()?;
            match v[..] {
                [wheelbase, max_steering] => Ok(ModelJson {
                    kind: "ackermann".into(),
                    wheelbase: Some(wheelbase),
                    max_steering: Some(max_steering),
                    ..ModelJson::default()
                }),
                _ => Err(format!(
                    "expected ackermann:WHEELBASE,MAX_STEERING, got {} numbers",
                    v.len()
                )),
            }
        }
        _ => Err("expected unicycle or ackermann:WHEELBASE,MAX_STEERING".into()),
    }
}

/// `V_MIN,V_MAX,W_MIN,W_MAX` as the wire's input bounds (the service validates them).
fn parse_input_bounds(s: &str) -> Result<InputBoundsJson, String> {
    let v = s
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|e| format!("{x:?}: {e}")))
        .collect::<Result<Vec<f64>, _>>()?;
    match v[..] {
        [v_min, v_max, w_min, w_max] => Ok(InputBoundsJson {
            lower: vec![v_min, w_min],
            upper: vec![v_max, w_max],
        }),
        _ => Err(format!(
            "expected V_MIN,V_MAX,W_MIN,W_MAX, got {} numbers",
            v.len()
        )),
    }
}

/// `disc:R` or `polygon:X,Y;X,Y;...` as the wire's footprint (the service validates it).
fn parse_footprint(s: &str) -> Result<FootprintJson, String> {
    let number = |x: &str| {
        x.trim()
            .parse::<f64>()
            .map_err(|e| format!("{x:?} is not a number: {e}"))
    };
    match s.split_once(':') {
        Some(("disc", r)) => Ok(FootprintJson {
            kind: "disc".into(),
            radius: Some(number(r)?),
            vertices: None,
        }),
        Some(("polygon", list)) => Ok(FootprintJson {
            kind: "polygon".into(),
            radius: None,
            vertices: Some(
                list.split(';')
                    .map(|p| p.split(',').map(number).collect::<Result<Vec<f64>, _>>())
                    .collect::<Result<_, _>>()?,
            ),
        }),
        _ => Err("expected disc:R or polygon:X,Y;X,Y;...".into()),
    }
}

impl SolverArgs {
    /// Overlays the flags, when given, onto a request's config.
    fn apply(&self, config: &mut Option<ConfigJson>) {
        if let Some(kind) = self.qp_solver {
            config.get_or_insert_with(ConfigJson::default).qp_solver =
                Some(kind.kind().as_str().into());
        }
        if let Some(f) = &self.footprint {
            config.get_or_insert_with(ConfigJson::default).footprint = Some(f.clone());
        }
        if let Some(a) = &self.acceleration_limits {
            config
                .get_or_insert_with(ConfigJson::default)
                .acceleration_limits = Some(a.clone());
        }
        if let Some(b) = &self.input_bounds {
            config.get_or_insert_with(ConfigJson::default).input_bounds = Some(b.clone());
        }
        if let Some(m) = &self.model {
            config.get_or_insert_with(ConfigJson::default).model = Some(m.clone());
        }
        if self.plans_passive() {
            let failures = (!self.passive_safety.is_empty()).then(|| {
                self.passive_safety
                    .iter()
                    .map(|m| m.as_str().into())
                    .collect()
            });
            config
                .get_or_insert_with(ConfigJson::default)
                .passive_safety = Some(PassiveSafetyJson {
                failures,
                horizon: self.passive_horizon,
                enabled: None,
            });
        }
    }

    fn plans_passive(&self) -> bool {
        !self.passive_safety.is_empty() || self.passive_horizon.is_some()
    }

    /// The same flags without passive safety.
    fn without_passive(&self) -> Self {
        Self {
            passive_safety: Vec::new(),
            passive_horizon: None,
            ..self.clone()
        }
    }
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum LinearizationArg {
    Current,
    Fixed,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum MeasurementArg {
    /// X_{k+1} = M_{k+1} (thesis Chapter 6).
    Replace,
    /// X_{k+1} encloses X̂_{k+1} ∩ M_{k+1} (Algorithm 2 line 8).
    Intersect,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum FailureModeArg {
    Nominal,
    Zero,
    Stuck,
    /// To v = 0, ω = 0 within the acceleration limits.
    Brake,
}

impl FailureModeArg {
    fn as_str(self) -> &'static str {
        self.mode().as_str()
    }

    fn mode(self) -> FailureMode {
        match self {
            Self::Nominal => FailureMode::Nominal,
            Self::Zero => FailureMode::Zero,
            Self::Stuck => FailureMode::Stuck,
            Self::Brake => FailureMode::Brake,
        }
    }
}

/// How a simulated session measures (absent: the scenario's or the request file's).
#[derive(Debug, Clone, clap::Args)]
struct MeasureArgs {
    /// Measurement update of Algorithm 2 [default: replace].
    #[arg(long, value_enum)]
    measurement: Option<MeasurementArg>,
    /// Seed of the `intersect` measurement noise [default: 0].
    #[arg(long)]
    seed: Option<u64>,
}

impl MeasureArgs {
    /// Overlays the flags given onto the request's measurement (its G_M stays).
    fn apply(&self, req: &mut SessionRequestJson) {
        if self.measurement.is_none() && self.seed.is_none() {
            return;
        }
        let m = req.measurement.get_or_insert_with(MeasurementJson::default);
        if let Some(update) = self.measurement {
            m.update = Some(
                match update {
                    MeasurementArg::Replace => "replace",
                    MeasurementArg::Intersect => "intersect",
                }
                .into(),
            );
        }
        if let Some(seed) = self.seed {
            m.seed = Some(seed);
        }
    }
}

/// How a simulated session measures and whether its actuator fails.
#[derive(Debug, Clone, clap::Args)]
struct SessionArgs {
    #[command(flatten)]
    measure: MeasureArgs,
    /// Stop obeying the planner from this step on.
    #[arg(long)]
    failure_step: Option<u64>,
    /// What the failed actuator does.
    #[arg(long, value_enum, default_value = "nominal", requires = "failure_step")]
    failure_mode: FailureModeArg,
}

impl SessionArgs {
    fn apply(&self, req: &mut SessionRequestJson) {
        self.measure.apply(req);
        if let Some(k) = self.failure_step {
            req.failure = Some(FailureJson {
                at_step: k,
                mode: self.failure_mode.as_str().into(),
            });
        }
    }
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Serve the REST and gRPC APIs until SIGTERM/SIGINT (then drain and exit 0).
    Serve(ServeArgs),
    /// Send bounded load (open or closed loop) to a running server's plan endpoint; loopback only.
    Loadtest(crate::loadtest::LoadtestArgs),
    /// Run a closed-loop simulation (Algorithm 2) of a scenario preset or a session request
    /// file and print its metrics.
    Simulate {
        /// Scenario name (see `zonoplan scenarios`).
        #[arg(long, default_value = scenarios::DEFAULT, conflicts_with_all = ["all", "request"])]
        scenario: String,
        /// A session request (POST /v1/sessions JSON, `-` for standard input): obstacles,
        /// paths and any other field over its `scenario`; the flags below override it.
        #[arg(long, conflicts_with = "all")]
        request: Option<PathBuf>,
        /// Run every scenario and print one table row each.
        #[arg(long)]
        all: bool,
        /// Error-bound mode of Algorithm 1 [default: the request's, else tight].
        #[arg(long, value_enum)]
        error_bound: Option<ErrorBoundArg>,
        /// Operating point: the current state centre each step, or fixed for the run
        /// [default: the request's, else current].
        #[arg(long, value_enum)]
        linearization: Option<LinearizationArg>,
        #[command(flatten)]
        solver: SolverArgs,
        /// Write the session response (the JSON of POST /v1/sessions) to this file.
        #[arg(long, conflicts_with = "all")]
        json: Option<PathBuf>,
        /// With --json: include every step's plan (predicted sets, L, tightening).
        #[arg(long, requires = "json")]
        include_plans: bool,
        /// Write the session figure (thesis Figs. 6.1–6.3) as SVG to this file.
        #[arg(long, conflicts_with = "all")]
        svg: Option<PathBuf>,
        #[command(flatten)]
        session: SessionArgs,
    },
    /// Run a sweep spec's grid of sessions on every core (resumable, shardable), or merge
    /// the shards' outputs (docs/api.md, "Sweeps").
    Sweep(crate::sweep::SweepArgs),
    /// List the scenario presets.
    Scenarios,
    /// One step of the §5.2 CCG set propagation for a request (POST /v1/propagate JSON); prints
    /// the response.
    Propagate {
        /// The request file (`-` for standard input).
        #[arg(long)]
        request: PathBuf,
        /// Also write the figure (thesis Fig. 5.4) as SVG to this file.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// Measure the passive-safety claim, or check a plan by Monte-Carlo sampling.
    Verify {
        #[command(subcommand)]
        what: VerifyCommand,
    },
    /// Exit 0 if the service answers 200 at the URL (for container HEALTHCHECKs, which
    /// have no curl in a distroless image).
    Healthcheck {
        /// Default: /healthz on ZONOPLAN_HTTP_ADDR (an unspecified IP probed on loopback),
        /// else on 127.0.0.1:8080.
        #[arg(long, env = "ZONOPLAN_HEALTHCHECK_URL")]
        url: Option<String>,
        /// Give up after this many milliseconds.
        #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..=60_000))]
        timeout_ms: u64,
    },
    /// Solve one MPC step for a plan request (POST /v1/plan JSON) and print the plan response.
    Plan {
        /// The request file (`-` for standard input).
        #[arg(long)]
        request: PathBuf,
        /// Also write the plan figure (thesis Figs. 6.7–6.8) as SVG to this file.
        #[arg(long)]
        svg: Option<PathBuf>,
        #[command(flatten)]
        solver: SolverArgs,
    },
}

#[derive(Debug, Subcommand)]
enum VerifyCommand {
    /// Run the scenario once per failure step k = 0..K-1 and failure mode, and print whether
    /// the vehicle stayed clear of the walls for the N steps after the failure and for the
    /// rest of the run (a markdown table).
    Passive {
        #[arg(long, default_value = scenarios::DEFAULT)]
        scenario: String,
        /// Error-bound mode; repeat it to put several side by side.
        #[arg(long, value_enum, default_values = ["tight"])]
        error_bound: Vec<ErrorBoundArg>,
        /// Failure modes to run (default: all three).
        #[arg(long = "mode", value_enum)]
        modes: Vec<FailureModeArg>,
        #[command(flatten)]
        measure: MeasureArgs,
        #[command(flatten)]
        solver: SolverArgs,
    },
    /// Plan a request (POST /v1/verify JSON: a plan request plus `samples`, `seed` and
    /// `instants`) and check the plan by Monte-Carlo sampling of the model's exact flow; prints the
    /// verify response.
    Plan {
        /// The request file (`-` for standard input).
        #[arg(long)]
        request: PathBuf,
        /// Instants per step at which every trajectory is checked against the walls and
        /// obstacles between the samples (overrides the request's `instants`; default 20).
        #[arg(long)]
        instants: Option<u64>,
        #[command(flatten)]
        solver: SolverArgs,
    },
}

#[derive(Debug, clap::Args)]
struct ServeArgs {
    /// REST listen address.
    #[arg(long, env = "ZONOPLAN_HTTP_ADDR", default_value = "127.0.0.1:8080")]
    http: std::net::SocketAddr,
    /// gRPC listen address.
    #[arg(long, env = "ZONOPLAN_GRPC_ADDR", default_value = "127.0.0.1:50051")]
    grpc: std::net::SocketAddr,
    /// Log format on stderr.
    #[arg(long, env = "ZONOPLAN_LOG_FORMAT", value_enum, default_value = "text")]
    log_format: crate::telemetry::LogFormat,
    /// Requests admitted at once; more are shed with 503 / RESOURCE_EXHAUSTED.
    #[arg(long, env = "ZONOPLAN_MAX_IN_FLIGHT", default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    max_in_flight: u32,
    /// Solver threads (default: the number of cores).
    #[arg(long, env = "ZONOPLAN_COMPUTE_THREADS", value_parser = clap::value_parser!(u32).range(1..=1024))]
    compute_threads: Option<u32>,
    /// Compute budget per request (ms); a shorter gRPC deadline wins.
    #[arg(long, env = "ZONOPLAN_BUDGET_MS", default_value_t = 30_000, value_parser = clap::value_parser!(u64).range(1..=3_600_000))]
    budget_ms: u64,
    /// Pause between readiness turning off and the listeners closing (ms).
    #[arg(long, env = "ZONOPLAN_DRAIN_MS", default_value_t = 0, value_parser = clap::value_parser!(u64).range(0..=600_000))]
    drain_ms: u64,
    /// Longest time to receive a request head, the HTTP/2 preface, or a request body (ms).
    #[arg(long, env = "ZONOPLAN_READ_TIMEOUT_MS", default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..=3_600_000))]
    read_timeout_ms: u64,
    /// A connection with no request in flight and no bytes moving is closed after this (ms).
    #[arg(long, env = "ZONOPLAN_IDLE_TIMEOUT_MS", default_value_t = 60_000, value_parser = clap::value_parser!(u64).range(1..=3_600_000))]
    idle_timeout_ms: u64,
    /// A reader that takes no data for this long has its stream or connection ended (ms).
    #[arg(long, env = "ZONOPLAN_WRITE_TIMEOUT_MS", default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..=3_600_000))]
    write_timeout_ms: u64,
    /// Bound on the whole shutdown after SIGTERM/SIGINT (ms): the drain pause, then the
    /// connections' drain; the connections left after it are closed and the process exits 0.
    #[arg(long, env = "ZONOPLAN_SHUTDOWN_TIMEOUT_MS", default_value_t = 20_000, value_parser = clap::value_parser!(u64).range(1..=3_600_000))]
    shutdown_timeout_ms: u64,
    /// Open connections per listener; more are closed at once.
    #[arg(long, env = "ZONOPLAN_MAX_CONNECTIONS", default_value_t = 2048, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    max_connections: u32,
}

fn serve(args: ServeArgs) -> Result<(), String> {
    use crate::server::{self, ServeConfig};
    use crate::service::runner::RunnerLimits;
    use crate::service::AppState;
    let ms = std::time::Duration::from_millis;
    let defaults = RunnerLimits::default();
    let limits = RunnerLimits {
        max_in_flight: args.max_in_flight as usize,
        compute_threads: args
            .compute_threads
            .map_or(defaults.compute_threads, |n| n as usize),
        budget: std::time::Duration::from_millis(args.budget_ms),
    };
    // Solver work runs on the blocking pool, at most `compute_threads` at a time. Keep those
    // threads alive instead of letting them exit after 10 s idle and be replaced: each new
    // thread can take a fresh malloc arena, which showed as slow RSS growth under load.
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        // One blocking thread per admitted request at most: a session stream waiting for
        // its reader keeps its thread (not its compute slot), and must not starve the others.
        .max_blocking_threads(limits.max_in_flight + limits.compute_threads + 4)
        .thread_keep_alive(std::time::Duration::from_secs(3600))
        .build()
        .map_err(|e| format!("starting the runtime: {e}"))?;
    // Logs, and traces when OTEL_EXPORTER_OTLP_ENDPOINT is set: the exporter's channel
    // lives on the runtime, so it is made inside it.
    let traces = {
        let _runtime = runtime.enter();
        crate::telemetry::init_tracing_from_env(args.log_format)?
    };
    // Presets that do not parse refuse the start-up, loudly, rather than serve none.
    let presets = scenarios::check()?;
    tracing::debug!(presets, "embedded scenarios parsed");
    let shutdown_timeout = ms(args.shutdown_timeout_ms);
    let signalled = std::sync::Arc::new(std::sync::OnceLock::new());
    let signal_seen = signalled.clone();
    let served = runtime.block_on(async move {
        let cfg = ServeConfig {
            http: args.http,
            grpc: args.grpc,
            drain_delay: std::time::Duration::from_millis(args.drain_ms),
        };
        let conn = crate::net::ConnLimits {
            read_timeout: ms(args.read_timeout_ms),
            idle_timeout: ms(args.idle_timeout_ms),
            write_timeout: ms(args.write_timeout_ms),
            max_connections: args.max_connections as usize,
            shutdown_timeout: ms(args.shutdown_timeout_ms),
            ..crate::net::ConnLimits::default()
        };
        let (http, grpc) = server::bind(&cfg)
            .await
            .map_err(|e| format!("binding {} / {}: {e}", cfg.http, cfg.grpc))?;
        let state = AppState::new(PlannerService::default(), limits).with_conn_limits(conn);
        tokio::spawn(server::shutdown_on_signal(state.clone()));
        let signal = state.shutdown_signal();
        tokio::spawn(async move {
            signal.await;
            let _ = signal_seen.set(std::time::Instant::now());
        });
        server::run(state, http, grpc, cfg.drain_delay)
            .await
            .map_err(|e| format!("serving: {e}"))
    });
    // The spans still queued get what is left of the shutdown timeout, while the runtime
    // that carries their export still runs.
    let left = signalled
        .get()
        .map_or(shutdown_timeout, |at: &std::time::Instant| {
            shutdown_timeout.saturating_sub(at.elapsed())
        });
    traces.shutdown(left);
    // Work still on the blocking pool belongs to connections closed at the shutdown
    // timeout (a plan within its budget, a session within one step of its cancel): it is
    // not waited for.
    runtime.shutdown_timeout(std::time::Duration::from_millis(100));
    served
}

/// Parses the arguments and runs the command.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version: clap's own output, exit 0.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("{}", one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

/// clap's multi-line usage errors folded into one line.
fn one_line(text: &str) -> String {
    text.lines()
        .map(str::trim)
        .filter(|l| {
            !l.is_empty() && !l.starts_with("For more information") && !l.starts_with("Usage:")
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn run(cli: Cli) -> Result<(), String> {
    let service = PlannerService::default();
    match cli.command {
        Command::Serve(args) => serve(args),
        Command::Healthcheck { url, timeout_ms } => {
            healthcheck(&url.unwrap_or_else(default_health_url), timeout_ms)
        }
        Command::Loadtest(args) => crate::loadtest::run(args),
        Command::Sweep(args) => crate::sweep::run(args),
        Command::Scenarios => {
            let mut out = std::io::stdout().lock();
            for s in scenarios::all() {
                writeln!(
                    out,
                    "{:<22} {} ({})",
                    s.name, s.spec.description, s.spec.source
                )
                .map_err(|e| e.to_string())?;
            }
            Ok(())
        }
        Command::Verify { what } => match what {
            VerifyCommand::Passive {
                scenario,
                error_bound,
                modes,
                measure,
                solver,
            } => verify_passive(&scenario, &error_bound, &modes, &measure, &solver),
            VerifyCommand::Plan {
                request,
                instants,
                solver,
            } => {
                let req: AnyVerifyRequest = read_request::<VerifyRequestJson, _>(&request, |w| {
                    solver.apply(&mut w.config);
                    if instants.is_some() {
                        w.instants = instants;
                    }
                })?;
                let json = service.verify_any(&req).map_err(describe)?;
                print_json(&json)?;
                Ok(())
            }
        },
        Command::Propagate { request, svg } => {
            let req: PropagateRequest = read_request::<PropagateRequestJson, _>(&request, |_| ())?;
            let out = service.propagate(&req).map_err(describe)?;
            let figure = || figures::propagation_figure(&req, &out);
            reply(&svg, figure, &render::propagation(&out, req.core.model))
        }
        Command::Plan {
            request,
            svg,
            solver,
        } => {
            let mut wire: PlanRequestJson = parse_json(&read_input(&request)?, &request)?;
            solver.apply(&mut wire.config);
            // A `core::generic` model takes its own planner, as POST /v1/plan does.
            if let Some(kind) = models::kind_of(wire.config.as_ref()) {
                let req = models::plan_request(kind, &wire).map_err(|e| e.to_string())?;
                let reply = service.plan_model(&req, svg.is_some()).map_err(describe)?;
                if let Some(path) = &svg {
                    let figure = reply.svg.ok_or_else(|| {
                        ServiceError::Internal("the plan figure was not drawn".into())
                    });
                    write_svg(path, figure)?;
                }
                return print_json(&reply.json);
            }
            let req = PlanRequest::try_from(wire).map_err(|e| e.to_string())?;
            let step = service.plan(&req).map_err(describe)?;
            reply(
                &svg,
                || figures::plan_figure(&req, &step),
                &render::plan(&step, req.config.error_bound),
            )
        }
        Command::Simulate {
            scenario,
            request,
            all,
            error_bound,
            linearization,
            solver,
            json,
            include_plans,
            svg,
            session,
        } => {
            let mut config = Some(ConfigJson {
                error_bound: error_bound.map(|m| m.as_str().into()),
                linearization: linearization.map(|l| match l {
                    LinearizationArg::Current => "current".into(),
                    LinearizationArg::Fixed => "fixed".into(),
                }),
                ..ConfigJson::default()
            });
            solver.apply(&mut config);
            let config = config.unwrap_or_default();
            if all {
                simulate_all(&service, &config, &session)
            } else {
                let base = match &request {
                    Some(path) => parse_json(&read_input(path)?, path)?,
                    None => SessionRequestJson {
                        scenario: Some(scenario),
                        ..SessionRequestJson::default()
                    },
                };
                simulate_one(
                    &service,
                    base,
                    config,
                    &session,
                    json.as_deref(),
                    svg.as_deref(),
                    include_plans,
                )
            }
        }
    }
}

/// /healthz on the address `serve` listens on (ZONOPLAN_HTTP_ADDR), probed on loopback when
/// it is the unspecified address.
fn default_health_url() -> String {
    let addr: std::net::SocketAddr = std::env::var("ZONOPLAN_HTTP_ADDR")
        .ok()
        .and_then(|a| a.parse().ok())
        .unwrap_or_else(|| std::net::SocketAddr::from(([127, 0, 0, 1], 8080)));
    let ip = match addr.ip() {
        ip if ip.is_unspecified() && ip.is_ipv4() => std::net::IpAddr::from([127, 0, 0, 1]),
        ip if ip.is_unspecified() => std::net::IpAddr::from(std::net::Ipv6Addr::LOCALHOST),
        ip => ip,
    };
    format!(
        "http://{}/healthz",
        std::net::SocketAddr::new(ip, addr.port())
    )
}

fn healthcheck(url: &str, timeout_ms: u64) -> Result<(), String> {
    let uri: http::Uri = url.parse().map_err(|e| format!("--url {url}: {e}"))?;
    if uri.scheme_str() != Some("http") {
        return Err(format!("--url {url}: only http:// is supported"));
    }
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| format!("starting the runtime: {e}"))?;
    runtime.block_on(async move {
        let client =
            hyper_util::client::legacy::Client::builder(hyper_util::rt::TokioExecutor::new())
                .build_http::<http_body_util::Empty<bytes::Bytes>>();
        let call = client.get(uri);
        match tokio::time::timeout(std::time::Duration::from_millis(timeout_ms), call).await {
            Err(_) => Err(format!("{url}: no answer within {timeout_ms} ms")),
            Ok(Err(e)) => Err(format!("{url}: {e}")),
            Ok(Ok(res)) if res.status() == http::StatusCode::OK => Ok(()),
            Ok(Ok(res)) => Err(format!("{url}: status {}", res.status())),
        }
    })
}

/// A request file (`-`: standard input) as its wire type `W`, with the flags' overrides
/// `edit` applied, then validated into `R`.
fn read_request<W, R>(path: &Path, edit: impl FnOnce(&mut W)) -> Result<R, String>
where
    W: serde::de::DeserializeOwned + serde::Serialize,
    R: TryFrom<W>,
    R::Error: std::fmt::Display,
{
    let mut wire: W = parse_json(&read_input(path)?, path)?;
    edit(&mut wire);
    R::try_from(wire).map_err(|e| e.to_string())
}

fn read_input(path: &Path) -> Result<String, String> {
    if path == Path::new("-") {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin(), &mut s)
            .map_err(|e| format!("reading standard input: {e}"))?;
        Ok(s)
    } else {
        std::fs::read_to_string(path).map_err(|e| format!("reading {}: {e}", path.display()))
    }
}

/// Deserialises, naming the offending field by its JSON pointer.
fn parse_json<T: serde::de::DeserializeOwned + serde::Serialize>(
    text: &str,
    path: &Path,
) -> Result<T, String> {
    crate::api::parse::from_json_str(text).map_err(|v| {
        let field = if v.field.is_empty() {
            "/"
        } else {
            v.field.as_str()
        };
        format!("{}: at {field}: {}", path.display(), v.message)
    })
}

fn describe(e: ServiceError) -> String {
    match e {
        ServiceError::InvalidArgument(v) => v
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join("; "),
        other => other.to_string(),
    }
}

fn session_request(
    mut req: SessionRequestJson,
    config: ConfigJson,
    session: &SessionArgs,
    include_plans: bool,
) -> Result<AnySessionRequest, String> {
    // The flags given override the request; the scenario's own G_M stays (request.rs
    // overlays only the given fields).
    req.config = Some(config.overlay(&req.config.unwrap_or_default()));
    req.include_plans = Some(include_plans);
    session.apply(&mut req);
    AnySessionRequest::from_json(req).map_err(|e| e.to_string())
}

/// The session reply (`render::session`) written to `path`.
fn write_session_json(
    path: &Path,
    steps: Vec<crate::api::json::SessionStepJson>,
    outcome: &crate::core::session::SessionOutcome,
) -> Result<(), String> {
    let body = render::session(steps, &outcome.final_state, &outcome.metrics);
    let text = serde_json::to_string_pretty(&body).map_err(|e| e.to_string())?;
    std::fs::write(path, text + "\n").map_err(|e| format!("writing {}: {e}", path.display()))?;
    outln!("wrote {}", path.display());
    Ok(())
}

/// A `core::generic` model's session (docs/motion-models.md): its summary, the JSON file
/// and the figure when asked.
fn simulate_model(
    service: &PlannerService,
    name: &str,
    req: &AnySessionRequest,
    json: Option<&Path>,
    svg: Option<&Path>,
) -> Result<(), String> {
    let AnySessionRequest::Model { session, .. } = req else {
        return Err("not a generic model's session".into());
    };
    let (mode, include_plans) = (req.error_bound(), req.include_plans());
    let mut steps = Vec::new();
    let mut raw = Vec::new();
    let outcome = service
        .run_any_session(req, |step| {
            if json.is_some() {
                steps.push(step.json(mode, include_plans));
            }
            if let (Some(_), StepItem::Model(step)) = (svg, step) {
                raw.push(step);
            }
            ControlFlow::Continue(())
        })
        .map_err(describe)?;
    if let Some(path) = svg {
        write_svg(path, figures::model_session_figure(session, &raw, &outcome))?;
    }
    let m = &outcome.metrics;
    let preset = scenarios::get(name).map(|s| &s.spec);
    outln!(
        "scenario {name}: {} ({})",
        preset.map_or("", |p| p.description.as_str()),
        preset.map_or("", |p| p.source.as_str())
    );
    let (n, h) = session.horizon_and_step();
    outln!(
        "model {}, error bound {}, N = {n}, h = {h} s, K = {}",
        req.kind(),
        mode.as_str(),
        m.steps
    );
    outln!(
        "e_p = {:.5} m at t(e_p) = {}",
        m.min_position_error,
        m.min_error_step
    );
    outln!(
        "infeasible steps {}, uncertified steps {}, violations {}, min clearance {}",
        m.infeasible_steps,
        m.uncertified_steps,
        m.violations,
        clearance(m)
    );
    outln!(
        "mean widths of X_k {}; true state outside X_k at {} steps, {} resets",
        widths(&m.mean_width),
        m.estimate_misses,
        m.estimate_resets
    );
    if let Some(p) = &m.path {
        outln!(
            "path: {}; distance to the path max {:.4} m, mean {:.4} m",
            p.time_to_end
                .map_or("end never reached".into(), |t| format!(
                    "end reached at {t:.2} s"
                )),
            p.max_distance,
            p.mean_distance
        );
    }
    outln!(
        "{} QPs ({} fallbacks to clarabel); elapsed {:.2} ms ({:.1} µs per step)",
        m.qp_solves,
        m.qp_counts.fallbacks,
        m.elapsed_ms,
        1e3 * m.elapsed_ms / m.steps.max(1) as f64
    );
    if let Some(path) = json {
        write_session_json(path, steps, &outcome)?;
    }
    Ok(())
}

fn simulate_one(
    service: &PlannerService,
    base: SessionRequestJson,
    config: ConfigJson,
    session: &SessionArgs,
    json: Option<&Path>,
    svg: Option<&Path>,
    include_plans: bool,
) -> Result<(), String> {
    let name = base
        .scenario
        .clone()
        .unwrap_or_else(|| scenarios::DEFAULT.to_string());
    let req = match session_request(base, config, session, include_plans)? {
        AnySessionRequest::Unicycle(req) => req,
        model => return simulate_model(service, &name, &model, json, svg),
    };
    let mode = req.spec.config.error_bound;
    let mut steps = Vec::new();
    let mut raw = Vec::new();
    let outcome = service
        .run_session(&req, |step| {
            if json.is_some() {
                steps.push(render::session_step(&step, mode, include_plans));
            }
            if svg.is_some() {
                raw.push(step);
            }
            ControlFlow::Continue(())
        })
        .map_err(describe)?;
    if let Some(path) = svg {
        write_svg(path, figures::session_figure(&req, &raw, &outcome))?;
    }
    let m = &outcome.metrics;
    let preset = scenarios::get(&name).map(|s| &s.spec);
    outln!(
        "scenario {name}: {} ({})",
        preset.map_or("", |p| p.description.as_str()),
        preset.map_or("", |p| p.source.as_str())
    );
    outln!(
        "error bound {}, linearization {}, N = {}, h = {} s, K = {}",
        mode.as_str(),
        req.spec.config.linearization.as_str(),
        req.spec.config.horizon,
        req.spec.config.step,
        m.steps
    );
    if let Some(body) = body_line(&req.spec.config) {
        outln!("{body}");
    }
    outln!(
        "e_p = {:.5} m at t(e_p) = {}",
        m.min_position_error,
        m.min_error_step
    );
    outln!(
        "infeasible steps {}, violations {}, min clearance {}",
        m.infeasible_steps,
        m.violations,
        clearance(m)
    );
    outln!(
        "measurement {}: mean widths of X_k {}; true state outside X_k at {} steps, {} resets",
        req.spec.update.as_str(),
        widths(&m.mean_width),
        m.estimate_misses,
        m.estimate_resets
    );
    if let Some(f) = &m.failure {
        outln!(
            "failure {} at step {}: true state first crosses a wall at {}, the set at {}; least clearance over the next {} steps: set {}, true state {}; rest of the run: true state {}",
            f.mode.as_str(),
            f.at_step,
            f.first_crossing_step.map_or("never".into(), |k| k.to_string()),
            f.set_first_crossing_step.map_or("never".into(), |k| k.to_string()),
            // The window the metrics watched: N, or ⌈T/h⌉ under passive safety.
            match &req.spec.config.passive_safety {
                Some(p) => format!("⌈T/h⌉ = {}", p.steps(req.spec.config.step)),
                None => format!("N = {}", req.spec.config.horizon),
            },
            metres(f.min_clearance_horizon),
            metres(f.min_true_clearance_horizon),
            metres(f.min_true_clearance_rest),
        );
    }
    if let (Some(p), Some(path)) = (&m.path, &req.spec.path) {
        outln!(
            "path of {} waypoints{}: {}; distance to the path max {:.4} m, mean {:.4} m",
            path.waypoints.len(),
            path.speed.map_or(String::new(), |v| format!(" at {v} m/s")),
            p.time_to_end
                .map_or("end never reached".into(), |t| format!(
                    "end reached at {t:.2} s"
                )),
            p.max_distance,
            p.mean_distance
        );
    }
    let q = &m.qp_counts;
    outln!(
        "QP solver {}: {} QPs (clarabel {}, active_set {}), {} fallbacks to clarabel",
        req.spec.config.qp_solver.as_str(),
        m.qp_solves,
        q.clarabel,
        q.active_set,
        q.fallbacks
    );
    outln!(
        "elapsed {:.2} ms ({:.1} µs per step)",
        m.elapsed_ms,
        1e3 * m.elapsed_ms / m.steps.max(1) as f64
    );
    if let Some(path) = json {
        write_session_json(path, steps, &outcome)?;
    }
    Ok(())
}

/// A reply as pretty JSON on stdout.
/// The mean widths of the sets, one per state, with their units: x, y (m), θ (rad), and the
/// dynamic unicycle's v (m/s), ω (rad/s).
fn widths(w: &[f64]) -> String {
    const UNITS: [&str; 5] = ["m", "m", "rad", "m/s", "rad/s"];
    w.iter()
        .zip(UNITS)
        .map(|(w, unit)| format!("{w:.5} {unit}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn print_json(value: &impl serde::Serialize) -> Result<(), String> {
    let text = serde_json::to_string_pretty(value).map_err(|e| e.to_string())?;
    outln!("{text}");
    Ok(())
}

/// Writes the figure to `svg` when one is asked for, then prints the reply.
fn reply(
    svg: &Option<PathBuf>,
    figure: impl FnOnce() -> Result<String, ServiceError>,
    json: &impl serde::Serialize,
) -> Result<(), String> {
    if let Some(path) = svg {
        write_svg(path, figure())?;
    }
    print_json(json)
}

fn write_svg(path: &Path, svg: Result<String, ServiceError>) -> Result<(), String> {
    let svg = svg.map_err(describe)?;
    std::fs::write(path, svg).map_err(|e| format!("writing {}: {e}", path.display()))?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

fn metres(d: Option<f64>) -> String {
    d.map_or("- (no wall)".into(), |c| format!("{c:.4} m"))
}

fn clearance(m: &SessionMetrics) -> String {
    m.min_clearance
        .map_or("- (no wall)".into(), |c| format!("{c:.4} m"))
}

fn simulate_all(
    service: &PlannerService,
    config: &ConfigJson,
    session: &SessionArgs,
) -> Result<(), String> {
    let all = scenarios::all();
    let bar = ProgressBar::new(all.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut rows = Vec::new();
    for s in all {
        bar.set_message(s.name.clone());
        let base = SessionRequestJson {
            scenario: Some(s.name.clone()),
            ..SessionRequestJson::default()
        };
        // A preset that refuses the flags (passive safety under `thesis`) gets a row that
        // says why; the others still run.
        let row = match session_request(base, config.clone(), session, false) {
            Ok(req) => Ok(service
                .run_any_session(&req, |_| ControlFlow::Continue(()))
                .map_err(describe)?
                .metrics),
            Err(why) => Err(why),
        };
        rows.push((s.name.clone(), row));
        bar.inc(1);
    }
    bar.finish_and_clear();
    outln!(
        "{:<22} {:>9} {:>7} {:>6} {:>10} {:>10} {:>13} {:>11} {:>11} {:>7} {:>10}",
        "scenario",
        "e_p (m)",
        "t(e_p)",
        "steps",
        "infeasible",
        "violations",
        "clearance (m)",
        "width x (m)",
        "width y (m)",
        "misses",
        "time (ms)"
    );
    for (name, row) in rows {
        let m = match row {
            Ok(m) => m,
            Err(why) => {
                outln!("{name:<22} refused: {}", why.replace('\n', "; "));
                continue;
            }
        };
        outln!(
            "{:<22} {:>9.5} {:>7} {:>6} {:>10} {:>10} {:>13} {:>11.5} {:>11.5} {:>7} {:>10.2}",
            name,
            m.min_position_error,
            m.min_error_step,
            m.steps,
            m.infeasible_steps,
            m.violations,
            m.min_clearance.map_or("-".into(), |c| format!("{c:.4}")),
            m.mean_width[0],
            m.mean_width[1],
            m.estimate_misses,
            m.elapsed_ms
        );
    }
    Ok(())
}

/// `verify passive`: one markdown table, the error-bound modes side by side; with the
/// passive-safety flags, each mode without and with the constraint.
fn verify_passive(
    name: &str,
    bounds: &[ErrorBoundArg],
    modes: &[FailureModeArg],
    measure: &MeasureArgs,
    solver: &SolverArgs,
) -> Result<(), String> {
    let modes: Vec<FailureMode> = if modes.is_empty() {
        FailureMode::ALL.to_vec()
    } else {
        modes.iter().map(|m| m.mode()).collect()
    };
    let mut variants = vec![(false, solver.without_passive())];
    if solver.plans_passive() {
        variants.push((true, solver.clone()));
    }
    let mut reports: Vec<(String, PassiveReport)> = Vec::new();
    let mut spec_line = String::new();
    for &bound in bounds {
        for (passive, args) in &variants {
            let mut req = SessionRequestJson {
                scenario: Some(name.to_string()),
                config: Some(ConfigJson {
                    error_bound: Some(bound.as_str().into()),
                    ..ConfigJson::default()
                }),
                ..SessionRequestJson::default()
            };
            measure.apply(&mut req);
            args.apply(&mut req.config);
            let req = AnySessionRequest::from_json(req).map_err(|e| e.to_string())?;
            // The unicycle's sessions, or a `core::generic` model's (its own planner).
            let (horizon, step, steps, update, planned) = match &req {
                AnySessionRequest::Unicycle(r) => {
                    let c = &r.spec.config;
                    let (k, u) = (r.spec.steps(), r.spec.update);
                    (c.horizon, c.step, k, u, c.passive_safety.clone())
                }
                AnySessionRequest::Model { session, .. } => {
                    let (n, h) = session.horizon_and_step();
                    let (k, u) = (session.steps(), session.update());
                    (n, h, k, u, session.passive_safety())
                }
            };
            spec_line = format!(
                "scenario {name}: N = {horizon}, h = {step} s, K = {steps}, measurement {}",
                update.as_str()
            );
            let label = match &planned {
                Some(p) if *passive => format!(
                    "{} + passive ({}; T = {} s)",
                    bound.as_str(),
                    p.failures
                        .iter()
                        .map(|m| m.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                    // N·h in binary is 0.6000000000000001 s for N = 6, h = 0.1.
                    format!("{:.6}", p.horizon)
                        .trim_end_matches('0')
                        .trim_end_matches('.')
                ),
                _ => bound.as_str().to_owned(),
            };
            let report = match &req {
                AnySessionRequest::Unicycle(r) => {
                    passive_safety(&r.spec, Default::default(), &modes)
                }
                AnySessionRequest::Model { session, .. } => session.passive_report(&modes),
            };
            reports.push((label, report));
        }
    }
    outln!("passive safety, {spec_line}");
    outln!();
    let mut header = String::from("| failure | k_f |");
    let mut rule = String::from("|---|---:|");
    for (label, r) in &reports {
        header.push_str(&format!(
            " {b}: safe {n} steps | {b}: least clearance {n} steps (m) | {b}: safe to the end | {b}: first crossing | {b}: covered by |",
            b = label,
            n = r.horizon
        ));
        rule.push_str("---|---:|---|---:|---|");
    }
    outln!("{header}");
    outln!("{rule}");
    let Some((_, first)) = reports.first() else {
        return Ok(());
    };
    for (i, row) in first.rows.iter().enumerate() {
        let mut line = format!("| {} | {} |", row.mode.as_str(), row.at_step);
        for (_, r) in &reports {
            let x = &r.rows[i];
            line.push_str(&format!(
                " {} | {} | {} | {} | {} |",
                yes_no(x.safe_horizon),
                x.min_true_clearance_horizon
                    .map_or("-".into(), |c| format!("{c:.4}")),
                yes_no(x.safe_rest),
                x.first_crossing_step.map_or("never".into(), |k| {
                    if x.struck_by_moving_obstacle {
                        format!("{k} (run into)")
                    } else {
                        k.to_string()
                    }
                }),
                x.cover.as_str()
            ));
        }
        outln!("{line}");
    }
    outln!();
    for (label, r) in &reports {
        for s in r.summary() {
            outln!(
                "{} / {}: safe for the {} steps after the failure in {} of {} runs (least clearance {}), safe to the end in {} of {}; run into by a moving obstacle in {}; covered by a plan or a stop in {}, of which unsafe: {}",
                label,
                s.mode.as_str(),
                r.horizon,
                s.safe_horizon,
                s.runs,
                s.min_true_clearance_horizon
                    .map_or("- (no wall)".into(), |c| format!("{c:.4} m")),
                s.safe_rest,
                s.runs,
                s.struck_by_moving_obstacle,
                s.covered,
                s.covered_unsafe
            );
        }
    }
    Ok(())
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}
