# Prometheus alerting rules for zonoplan (a plain rule file: `rule_files:` in prometheus.yml,
# or the `spec` of a prometheus-operator PrometheusRule). Every expression groups by `job`, so
# one Prometheus can watch several zonoplan deployments. Checked in CI by .ci/prometheus.sh:
# `promtool check rules`, `promtool test rules alerts_test.yaml` (one test or more per alert),
# and each expression, its threshold removed, returns a series from a real Prometheus
# scraping a running zonoplan.
#
# Thresholds are starting points: tune them to your traffic and SLO.
groups:
  - name: zonoplan
    rules:
      # Failed replies over all replies: REST 5xx and the gRPC codes that mean the server (not
      # the request) failed. Shed requests (503 / RESOURCE_EXHAUSTED) count: the client got no
      # plan. Probes and /metrics are left out, since /readyz answers 503 on purpose while a
      # pod drains.
      - alert: ZonoplanHighErrorRatio
        expr: |
          sum by (job) (
              rate(zonoplan_http_requests_total{status=~"5..", route!~"/healthz|/readyz|/metrics"}[5m])
            or
              rate(zonoplan_grpc_requests_total{code=~"UNKNOWN|DEADLINE_EXCEEDED|RESOURCE_EXHAUSTED|INTERNAL|UNAVAILABLE|DATA_LOSS"}[5m])
          )
          /
          sum by (job) (
              rate(zonoplan_http_requests_total{route!~"/healthz|/readyz|/metrics"}[5m])
            or
              rate(zonoplan_grpc_requests_total[5m])
          )
          > 0.05
        for: 5m
        labels:
          severity: critical
        annotations:
          summary: "zonoplan {{ $labels.job }}: {{ $value | humanizePercentage }} of requests fail"
          description: >-
            Over 5 % of REST and gRPC requests failed (5xx, or a gRPC server-side code) for
            5 minutes. Break it down on the dashboard (Error ratio, REST responses by status,
            gRPC requests by code); shedding and deadlines have panels and alerts of their own.

      # Plan latency, both transports in one histogram (same buckets). A plan step takes well
      # under 10 ms on one core; 0.5 s at p99 means requests queue for a compute slot or the
      # pods are CPU-starved.
      - alert: ZonoplanPlanLatencyP99High
        expr: |
          histogram_quantile(0.99,
            sum by (job, le) (
                rate(zonoplan_http_request_duration_seconds_bucket{route="/v1/plan"}[5m])
              or
                rate(zonoplan_grpc_request_duration_seconds_bucket{method="Plan"}[5m])
            )
          )
          > 0.5
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "zonoplan {{ $labels.job }}: plan p99 latency {{ $value | humanizeDuration }}"
          description: >-
            The 99th percentile of POST /v1/plan and Planner/Plan latency has been over 0.5 s
            for 10 minutes. Compare "Plan compute time" (the solver itself) with the request
            latency: a gap is time spent waiting for a compute slot (scale out).

      # Shedding: requests refused at once at ZONOPLAN_MAX_IN_FLIGHT. Bursts are expected;
      # over 1 % of requests for 15 minutes is too little capacity.
      - alert: ZonoplanSustainedShedding
        expr: |
          sum by (job) (rate(zonoplan_requests_shed_total[5m]))
          /
          sum by (job) (
              rate(zonoplan_http_requests_total{route!~"/healthz|/readyz|/metrics"}[5m])
            or
              rate(zonoplan_grpc_requests_total[5m])
          )
          > 0.01
        for: 15m
        labels:
          severity: warning
        annotations:
          summary: "zonoplan {{ $labels.job }}: {{ $value | humanizePercentage }} of requests shed"
          description: >-
            Over 1 % of requests were shed (503 + Retry-After / RESOURCE_EXHAUSTED) for 15
            minutes. Add replicas (check the HorizontalPodAutoscaler's maxReplicas and CPU
            target) or raise ZONOPLAN_MAX_IN_FLIGHT if the pods have CPU to spare.

      # The active-set and Riccati solvers fall back to Clarabel when they fail numerically.
      # The answer stays correct but costs more; a steady share means badly conditioned
      # problems (or a regression).
      - alert: ZonoplanQpFallbacks
        expr: |
          sum by (job) (rate(zonoplan_qp_fallbacks_total[15m]))
          /
          sum by (job) (rate(zonoplan_qp_solves_total[15m]))
          > 0.01
        for: 15m
        labels:
          severity: warning
        annotations:
          summary: "zonoplan {{ $labels.job }}: {{ $value | humanizePercentage }} of QPs fell back to Clarabel"
          description: >-
            Over 1 % of QP solves failed numerically in the active-set or Riccati solver and
            were solved by Clarabel instead, for 15 minutes. See "QP fallbacks" and "QP
            solves by solver" on the dashboard, and docs/qp-solver.md.

      # A step whose safety certificate could not be met: the certified fallback applied
      # instead of the plan. Rare by design, so any is worth a look.
      - alert: ZonoplanUncertifiedSteps
        expr: |
          sum by (job) (increase(zonoplan_uncertified_steps_total[10m])) > 0
        labels:
          severity: warning
        annotations:
          summary: "zonoplan {{ $labels.job }}: {{ $value | humanize }} uncertified steps in 10 minutes"
          description: >-
            Plan steps could not be certified safe, and the certified fallback was applied.
            The callers' requests (obstacles, walls, uncertainty) may be at the edge of what
            can be planned; the request IDs in the logs name them.
