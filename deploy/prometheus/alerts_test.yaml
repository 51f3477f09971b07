# promtool test rules deploy/prometheus/alerts_test.yaml (run by .ci/prometheus.sh): at least
# one firing and one quiet case per alert in alerts.yaml.
rule_files:
  - alerts.yaml
evaluation_interval: 1m

tests:
  # 2 of 12 REST requests a minute fail (16.7 %), and a gRPC call too: fires after 5 min.
  # The readiness probe's 503s while draining are not errors.
  - interval: 1m
    input_series:
      - series: 'zonoplan_http_requests_total{job="zonoplan", instance="a", route="/v1/plan", method="POST", status="200"}'
        values: '0+10x20'
      - series: 'zonoplan_http_requests_total{job="zonoplan", instance="a", route="/v1/plan", method="POST", status="503"}'
        values: '0+2x20'
      - series: 'zonoplan_http_requests_total{job="zonoplan", instance="a", route="/readyz", method="GET", status="503"}'
        values: '0+100x20'
      - series: 'zonoplan_grpc_requests_total{job="zonoplan", instance="a", method="Plan", code="OK"}'
        values: '0+7x20'
      - series: 'zonoplan_grpc_requests_total{job="zonoplan", instance="a", method="Plan", code="INTERNAL"}'
        values: '0+1x20'
    alert_rule_test:
      - alertname: ZonoplanHighErrorRatio
        eval_time: 3m
        exp_alerts: []
      - alertname: ZonoplanHighErrorRatio
        eval_time: 15m
        exp_alerts:
          - exp_labels:
              severity: critical
              job: zonoplan
            exp_annotations:
              summary: "zonoplan zonoplan: 15% of requests fail"
              description: >-
                Over 5 % of REST and gRPC requests failed (5xx, or a gRPC server-side code) for
                5 minutes. Break it down on the dashboard (Error ratio, REST responses by status,
                gRPC requests by code); shedding and deadlines have panels and alerts of their own.

  # 1 error in 100 requests, and many probe 503s: quiet.
  - interval: 1m
    input_series:
      - series: 'zonoplan_http_requests_total{job="zonoplan", instance="a", route="/v1/plan", method="POST", status="200"}'
        values: '0+99x20'
      - series: 'zonoplan_http_requests_total{job="zonoplan", instance="a", route="/v1/plan", method="POST", status="504"}'
        values: '0+1x20'
      - series: 'zonoplan_http_requests_total{job="zonoplan", instance="a", route="/readyz", method="GET", status="503"}'
        values: '0+1000x20'
    alert_rule_test:
      - alertname: ZonoplanHighErrorRatio
        eval_time: 15m
        exp_alerts: []

  # Plan latency: REST plans at 1 s, gRPC plans at 1 ms, half each: p99 lands in the REST
  # bucket (0.5, 1], so it fires after 10 min; fast plans alone stay quiet.
  - interval: 1m
    input_series:
      - series: 'zonoplan_http_request_duration_seconds_bucket{job="zonoplan", instance="a", route="/v1/plan", method="POST", le="0.001"}'
        values: '0x30'
      - series: 'zonoplan_http_request_duration_seconds_bucket{job="zonoplan", instance="a", route="/v1/plan", method="POST", le="0.5"}'
        values: '0x30'
      - series: 'zonoplan_http_request_duration_seconds_bucket{job="zonoplan", instance="a", route="/v1/plan", method="POST", le="1"}'
        values: '0+60x30'
      - series: 'zonoplan_http_request_duration_seconds_bucket{job="zonoplan", instance="a", route="/v1/plan", method="POST", le="+Inf"}'
        values: '0+60x30'
      - series: 'zonoplan_grpc_request_duration_seconds_bucket{job="zonoplan", instance="a", method="Plan", le="0.001"}'
        values: '0+60x30'
      - series: 'zonoplan_grpc_request_duration_seconds_bucket{job="zonoplan", instance="a", method="Plan", le="0.5"}'
        values: '0+60x30'
      - series: 'zonoplan_grpc_request_duration_seconds_bucket{job="zonoplan", instance="a", method="Plan", le="1"}'
        values: '0+60x30'
      - series: 'zonoplan_grpc_request_duration_seconds_bucket{job="zonoplan", instance="a", method="Plan", le="+Inf"}'
        values: '0+60x30'
      # another job whose plans are all fast
      - series: 'zonoplan_grpc_request_duration_seconds_bucket{job="fast", instance="b", method="Plan", le="0.001"}'
        values: '0+60x30'
      - series: 'zonoplan_grpc_request_duration_seconds_bucket{job="fast", instance="b", method="Plan", le="0.5"}'
        values: '0+60x30'
      - series: 'zonoplan_grpc_request_duration_seconds_bucket{job="fast", instance="b", method="Plan", le="1"}'
        values: '0+60x30'
      - series: 'zonoplan_grpc_request_duration_seconds_bucket{job="fast", instance="b", method="Plan", le="+Inf"}'
        values: '0+60x30'
    alert_rule_test:
      - alertname: ZonoplanPlanLatencyP99High
        eval_time: 8m
        exp_alerts: []
      - alertname: ZonoplanPlanLatencyP99High
        eval_time: 20m
        exp_alerts:
          - exp_labels:
              severity: warning
              job: zonoplan
            exp_annotations:
              summary: "zonoplan zonoplan: plan p99 latency 990ms"
              description: >-
                The 99th percentile of POST /v1/plan and Planner/Plan latency has been over 0.5 s
                for 10 minutes. Compare "Plan compute time" (the solver itself) with the request
                latency: a gap is time spent waiting for a compute slot (scale out).

  # Shedding: 5 of 100 requests a minute shed for 20 min fires after 15; a 3-minute burst
  # does not.
  - interval: 1m
    input_series:
      - series: 'zonoplan_http_requests_total{job="zonoplan", instance="a", route="/v1/plan", method="POST", status="200"}'
        values: '0+95x30'
      - series: 'zonoplan_http_requests_total{job="zonoplan", instance="a", route="/v1/plan", method="POST", status="503"}'
        values: '0+5x30'
      - series: 'zonoplan_requests_shed_total{job="zonoplan", instance="a", transport="http"}'
        values: '0+5x30'
      - series: 'zonoplan_requests_shed_total{job="zonoplan", instance="a", transport="grpc"}'
        values: '0x30'
      - series: 'zonoplan_grpc_requests_total{job="burst", instance="b", method="Plan", code="OK"}'
        values: '0+100x30'
      - series: 'zonoplan_requests_shed_total{job="burst", instance="b", transport="grpc"}'
        values: '0 0 0 0 0 50 100 150 150x23'
    alert_rule_test:
      - alertname: ZonoplanSustainedShedding
        eval_time: 10m
        exp_alerts: []
      - alertname: ZonoplanSustainedShedding
        eval_time: 25m
        exp_alerts:
          - exp_labels:
              severity: warning
              job: zonoplan
            exp_annotations:
              summary: "zonoplan zonoplan: 5% of requests shed"
              description: >-
                Over 1 % of requests were shed (503 + Retry-After / RESOURCE_EXHAUSTED) for 15
                minutes. Add replicas (check the HorizontalPodAutoscaler's maxReplicas and CPU
                target) or raise ZONOPLAN_MAX_IN_FLIGHT if the pods have CPU to spare.

  # QP fallbacks: 3 of 100 QPs fall back, steadily: fires after 15 min. Another job with 1 in
  # 1000 stays quiet.
  - interval: 1m
    input_series:
      - series: 'zonoplan_qp_solves_total{job="zonoplan", instance="a", solver="active_set"}'
        values: '0+97x40'
      - series: 'zonoplan_qp_solves_total{job="zonoplan", instance="a", solver="clarabel"}'
        values: '0+3x40'
      - series: 'zonoplan_qp_fallbacks_total{job="zonoplan", instance="a", solver="active_set"}'
        values: '0+3x40'
      - series: 'zonoplan_qp_solves_total{job="rare", instance="b", solver="active_set"}'
        values: '0+999x40'
      - series: 'zonoplan_qp_fallbacks_total{job="rare", instance="b", solver="riccati"}'
        values: '0+1x40'
    alert_rule_test:
      - alertname: ZonoplanQpFallbacks
        eval_time: 10m
        exp_alerts: []
      - alertname: ZonoplanQpFallbacks
        eval_time: 35m
        exp_alerts:
          - exp_labels:
              severity: warning
              job: zonoplan
            exp_annotations:
              summary: "zonoplan zonoplan: 3% of QPs fell back to Clarabel"
              description: >-
                Over 1 % of QP solves failed numerically in the active-set or Riccati solver and
                were solved by Clarabel instead, for 15 minutes. See "QP fallbacks" and "QP
                solves by solver" on the dashboard, and docs/qp-solver.md.

  # One uncertified step fires at once, and clears 10 min later.
  - interval: 1m
    input_series:
      - series: 'zonoplan_uncertified_steps_total{job="zonoplan", instance="a"}'
        values: '0 0 0 0 0 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1'
    alert_rule_test:
      - alertname: ZonoplanUncertifiedSteps
        eval_time: 4m
        exp_alerts: []
      - alertname: ZonoplanUncertifiedSteps
        eval_time: 6m
        exp_alerts:
          - exp_labels:
              severity: warning
              job: zonoplan
            exp_annotations:
              summary: "zonoplan zonoplan: 1 uncertified steps in 10 minutes"
              description: >-
                Plan steps could not be certified safe, and the certified fallback was applied.
                The callers' requests (obstacles, walls, uncertainty) may be at the edge of what
                can be planned; the request IDs in the logs name them.
      - alertname: ZonoplanUncertifiedSteps
        eval_time: 20m
        exp_alerts: []
