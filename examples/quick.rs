use nalgebra::{DMatrix, DVector};
use zonoplan::core::config::*;
use zonoplan::core::mpc::QpSettings;
use zonoplan::core::session::*;
use zonoplan::core::zonotope::Zonotope;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = if args.get(1).map(|s| s.as_str()) == Some("sound") {
        ErrorBoundMode::Sound
    } else {
        ErrorBoundMode::Thesis
    };
    for (wall, n, unc, dv, dw, dur) in [
        (Some(0.22), 4, 0.01, 1.0, std::f64::consts::FRAC_PI_4, 3.0),
        (Some(0.15), 4, 0.01, 1.0, std::f64::consts::FRAC_PI_4, 3.0),
        (Some(0.19), 4, 0.01, 1.0, std::f64::consts::FRAC_PI_4, 3.0),
        (None, 4, 0.01, 1.0, std::f64::consts::FRAC_PI_4, 3.0),
        (Some(0.15), 6, 0.01, 1.0, std::f64::consts::FRAC_PI_4, 3.0),
        (Some(0.19), 6, 0.01, 1.0, std::f64::consts::FRAC_PI_4, 3.0),
        (Some(0.22), 6, 0.01, 1.0, std::f64::consts::FRAC_PI_4, 3.0),
        (None, 6, 0.01, 1.0, std::f64::consts::FRAC_PI_4, 3.0),
        (Some(0.22), 4, 0.05, 1.0, std::f64::consts::FRAC_PI_4, 3.0),
        (Some(0.22), 4, 0.005, 1.0, std::f64::consts::FRAC_PI_4, 3.0),
        (Some(0.15), 4, 0.01, 0.5, std::f64::consts::FRAC_PI_8, 5.0),
        (Some(0.19), 4, 0.01, 0.5, std::f64::consts::FRAC_PI_8, 5.0),
        (Some(0.22), 4, 0.01, 0.5, std::f64::consts::FRAC_PI_8, 5.0),
        (None, 4, 0.01, 0.5, std::f64::consts::FRAC_PI_8, 5.0),
    ] {
        let mut config = PlannerConfig::default();
        config.error_bound = mode;
        config.horizon = n;
        config.input_limits = InputLimits {
            dv_max: dv,
            dw_max: dw,
        };
        let g = DMatrix::from_diagonal_element(3, 3, unc);
        let spec = SessionSpec {
            initial_state: Zonotope::new(
                DVector::from_vec(vec![0.0, 0.0, 0.4 * std::f64::consts::PI]),
                g.clone(),
            )
            .unwrap(),
            reference: [0.15, 2.0],
            walls: Walls::new(None, wall, None, None),
            config,
            duration: dur,
            measurement_generators: g,
            update: MeasurementUpdate::Replace,
        };
        let mut first = Vec::new();
        let out = run_session(&spec, QpSettings::default(), |s| {
            if s.k < 4 {
                first.push((
                    s.k,
                    s.control,
                    s.plan
                        .qp
                        .model_error
                        .iter()
                        .map(|l| (l.generators()[(0, 0)], l.generators()[(1, 1)]))
                        .collect::<Vec<_>>(),
                    s.plan.qp.controls.clone(),
                ));
            }
            std::ops::ControlFlow::Continue(())
        });
        let m = out.metrics;
        println!(
            "wall {:?} N {} unc {} dv {} : ep {:.5} t {} inf {} viol {} clear {:?} ms {:.2}",
            wall,
            n,
            unc,
            dv,
            m.min_position_error,
            m.min_error_step,
            m.infeasible_steps,
            m.violations,
            m.min_clearance,
            m.elapsed_ms
        );
        if wall == Some(0.15) && n == 4 && dv == 1.0 {
            for f in &first {
                println!("   {:?}", f);
            }
        }
    }
}
