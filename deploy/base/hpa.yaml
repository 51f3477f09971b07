# Scale zonoplan on CPU: the solver is CPU-bound, and utilisation is measured against the
# pod's CPU request (1 core in deployment.yaml). Needs metrics-server in the cluster.
# Past the admission limit (ZONOPLAN_MAX_IN_FLIGHT) a pod sheds with 503 / RESOURCE_EXHAUSTED
# rather than queueing, so CPU, not latency, is the signal to scale on.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: zonoplan
  labels:
    app.kubernetes.io/name: zonoplan
    app.kubernetes.io/component: planner
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: zonoplan
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 0
      selectPolicy: Max
      policies:
        - type: Percent
          value: 100
          periodSeconds: 30
        - type: Pods
          value: 2
          periodSeconds: 30
    scaleDown:
      # Wait 5 minutes of lower load before removing pods, then at most half per minute.
      stabilizationWindowSeconds: 300
      selectPolicy: Max
      policies:
        - type: Percent
          value: 50
          periodSeconds: 60
