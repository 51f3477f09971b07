# The ackermann-turn world (docs/ackermann.md) with the unicycle and cars of three least
# turning radii (L / tan 0.55 = 0.16, 0.41 and 0.82 m), 4 sessions:
#   zonoplan sweep --spec sweeps/ackermann.yaml --out out/ackermann
# tests/it/sweep.rs checks that no run crosses a box and that the car with the largest
# radius is the one that cannot make the turn.
base:
  scenario: ackermann-turn
grid:
  - pointer: /config/model
    values:
      - {kind: unicycle}
      - {kind: ackermann, wheelbase: 0.1, max_steering: 0.55}
      - {kind: ackermann, wheelbase: 0.25, max_steering: 0.55}
      - {kind: ackermann, wheelbase: 0.5, max_steering: 0.55}
summary:
  metrics:
    - {metric: min_position_error, worst: max}
    - {metric: infeasible_steps, worst: max}
    - {metric: violations, worst: max}
    - {metric: min_clearance, worst: min}
plot:
  x: /config/model
  y: min_position_error
