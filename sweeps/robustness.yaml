# The 80 perturbed runs of tests/it/tight_performance.rs: each of the 16 thesis presets from
# its own initial state and from 4 seeded perturbations of it (x, y uniform in ±3 mm, θ in
# ±0.02 rad; ChaCha8 seeded 0x7197_0100, drawn preset by preset), each in the `thesis` and
# the `tight` mode from the same initial state: 160 sessions.
#   zonoplan sweep --spec sweeps/robustness.yaml --out out/robustness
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
  # After the preset (drawn per preset), before the mode (shared by both modes).
  - perturb: {seed: 1905721600, count: 4, xy: 0.003, theta: 0.02, nominal: true}
  - pointer: /config/error_bound
    values: [thesis, tight]
summary:
  metrics:
    - {metric: min_position_error, worst: max}
    - {metric: infeasible_steps, worst: max}
    - {metric: violations, worst: max}
    - {metric: min_clearance, worst: min}
plot:
  x: /scenario
  y: min_position_error
  series: /config/error_bound
