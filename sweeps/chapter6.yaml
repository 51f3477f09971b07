# The thesis's Chapter 6 (Tables 6.4, 6.7, 6.9, 6.10, 6.13) and RESULTS.md's mode table: the
# 16 thesis presets in the three error-bound modes, 48 sessions.
#   zonoplan sweep --spec sweeps/chapter6.yaml --out out/chapter6
# tests/it/sweep.rs checks the result against what tests/it/thesis_fidelity.rs and
# tests/it/tight_performance.rs assert.
base:
  scenario: default
grid:
  - pointer: /scenario
    values:
      - default
      - wall-0.15
      - wall-0.19
      - no-wall
      - horizon6-wall-0.15
      - horizon6-wall-0.19
      - horizon6-wall-0.22
      - horizon6-no-wall
      - uncertainty-0.05
      - uncertainty-0.005
      - step-0.05
      - step-0.2
      - actuation-wall-0.15
      - actuation-wall-0.19
      - actuation-wall-0.22
      - actuation-no-wall
  - pointer: /config/error_bound
    values: [thesis, sound, tight]
summary:
  metrics:
    - {metric: min_position_error, worst: max}
    - {metric: min_error_step, worst: max}
    - {metric: infeasible_steps, worst: max}
    - {metric: violations, worst: max}
    - {metric: min_clearance, worst: min}
    - {metric: qp_solves, worst: max}
plot:
  x: /scenario
  y: min_position_error
  series: /config/error_bound
