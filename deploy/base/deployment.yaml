# zonoplan Deployment: REST on the "http" port (8080), gRPC on the "grpc" port (50051).
#
# Shutdown, in order, when a pod is deleted (rollout, scale-in, node drain):
#   1. the pod turns Terminating and its endpoints leave the Services; kube-proxy and load
#      balancers take a few seconds to notice, so
#   2. the preStop hook sleeps 5 s while traffic that already picked this pod still arrives;
#   3. SIGTERM: /readyz answers 503 (gRPC health NOT_SERVING) and the server keeps serving
#      for ZONOPLAN_DRAIN_MS (5 s) before closing its listeners, for balancers that go by
#      readiness rather than endpoints; nothing is refused meanwhile;
#   4. the listeners close: HTTP/1 replies carry Connection: close, HTTP/2 gets GOAWAY, and
#      in-flight requests finish (each is bounded by ZONOPLAN_BUDGET_MS, 30 s); then exit 0.
#      ZONOPLAN_SHUTDOWN_TIMEOUT_MS (35 s = the 5 s pause + one budget) bounds 3 and 4: the
#      connections left then are closed and counted in the log.
# terminationGracePeriodSeconds covers all of it: 5 + 35 + 5 s of margin = 45 s. Raise it
# together with ZONOPLAN_BUDGET_MS and ZONOPLAN_SHUTDOWN_TIMEOUT_MS.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: zonoplan
  labels:
    app.kubernetes.io/name: zonoplan
    app.kubernetes.io/component: planner
    app.kubernetes.io/version: "0.1.0"
spec:
  # The HorizontalPodAutoscaler (hpa.yaml) owns the count once it runs; this is the start.
  replicas: 2
  revisionHistoryLimit: 5
  minReadySeconds: 5
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
  selector:
    matchLabels:
      app.kubernetes.io/name: zonoplan
      app.kubernetes.io/component: planner
  template:
    metadata:
      labels:
        app.kubernetes.io/name: zonoplan
        app.kubernetes.io/component: planner
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      terminationGracePeriodSeconds: 45
      automountServiceAccountToken: false
      # Service links would inject ZONOPLAN_SERVICE_HOST, ZONOPLAN_PORT, ... for the Service
      # named zonoplan: the same prefix as the server's own settings. Keep the env explicit.
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 65532
        runAsGroup: 65532
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: zonoplan
              app.kubernetes.io/component: planner
        - maxSkew: 1
          topologyKey: topology.kubernetes.io/zone
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: zonoplan
              app.kubernetes.io/component: planner
      containers:
        - name: zonoplan
          # Replace with the path the image was pushed to (see the Dockerfile).
          image: zonoplan:0.1.0
          imagePullPolicy: IfNotPresent
          args: ["serve"]
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
            - name: grpc
              containerPort: 50051
              protocol: TCP
          env:
            # 0.0.0.0 is IPv4 only; on an IPv6-only cluster use [::]:8080 and [::]:50051.
            - name: ZONOPLAN_HTTP_ADDR
              value: "0.0.0.0:8080"
            - name: ZONOPLAN_GRPC_ADDR
              value: "0.0.0.0:50051"
            - name: ZONOPLAN_LOG_FORMAT
              value: json
            - name: ZONOPLAN_DRAIN_MS
              value: "5000"
            - name: ZONOPLAN_SHUTDOWN_TIMEOUT_MS
              value: "35000"
            - name: ZONOPLAN_BUDGET_MS
              value: "30000"
            - name: ZONOPLAN_MAX_IN_FLIGHT
              value: "64"
            # Connection defences (the defaults, stated): slow heads and bodies, readers that
            # stop reading, idle connections, and a cap per listener. Keep the idle timeout
            # above the idle timeout of any load balancer in front (often 60 s) so the
            # balancer, not the pod, closes idle connections first.
            - name: ZONOPLAN_READ_TIMEOUT_MS
              value: "10000"
            - name: ZONOPLAN_WRITE_TIMEOUT_MS
              value: "10000"
            - name: ZONOPLAN_IDLE_TIMEOUT_MS
              value: "65000"
            - name: ZONOPLAN_MAX_CONNECTIONS
              value: "2048"
            # One solver thread per whole core of the CPU limit (rounded up).
            - name: ZONOPLAN_COMPUTE_THREADS
              valueFrom:
                resourceFieldRef:
                  containerName: zonoplan
                  resource: limits.cpu
                  divisor: "1"
          resources:
            # The solver is CPU-bound; the HPA's utilisation target is relative to the request.
            # Memory: about 10 MiB resident at peak with 8 concurrent default sessions
            # (include_plans); the limit leaves room for 64 admitted requests.
            requests:
              cpu: "1"
              memory: 64Mi
            limits:
              cpu: "2"
              memory: 256Mi
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 2
            timeoutSeconds: 2
            failureThreshold: 15
          # Liveness: the process answers at all. It stays 200 while draining, so a draining
          # pod is not restarted.
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          # Readiness: 503 once SIGTERM arrives. HTTP and gRPC share one process and one
          # readiness flag, so this probe covers both ports. A gRPC probe is the alternative
          # (grpc.health.v1.Health): `grpc: {port: 50051}`.
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 2
            successThreshold: 1
            failureThreshold: 2
          lifecycle:
            # The image has no shell or sleep binary: the kubelet's own sleep action
            # (Kubernetes 1.30+, on by default).
            preStop:
              sleep:
                seconds: 5
          securityContext:
            runAsNonRoot: true
            runAsUser: 65532
            runAsGroup: 65532
            allowPrivilegeEscalation: false
            privileged: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
            seccompProfile:
              type: RuntimeDefault
