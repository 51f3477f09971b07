# The dynamic unicycle's top speed around acados' discs (docs/motion-models.md): the
# dynamic-discs preset with v_max = 0.6, 0.8 and 1 m/s (a pointer into config.model), its
# path at 1 m/s followed no faster than the vehicle can, 3 sessions:
#   zonoplan sweep --spec sweeps/motion-models.yaml --out out/motion-models
# tests/it/sweep.rs checks that no run touches a disc and that the path's end comes sooner
# the faster the vehicle may go.
base:
  scenario: dynamic-discs
  # Long enough for the slowest to reach the path's end (about 10 m of path).
  duration: 25.0
grid:
  - pointer: /config/model/speed
    values:
      - [0.0, 0.6]
      - [0.0, 0.8]
      - [0.0, 1.0]
summary:
  metrics:
    - {metric: time_to_path_end, worst: max}
    - {metric: max_path_distance, worst: max}
    - {metric: violations, worst: max}
    - {metric: min_clearance, worst: min}
plot:
  x: /config/model/speed
  y: time_to_path_end
