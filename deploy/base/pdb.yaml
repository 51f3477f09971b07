# Voluntary disruptions (node drains, cluster upgrades) take down at most one zonoplan pod at
# a time, so at least one of the two minimum replicas keeps serving.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: zonoplan
  labels:
    app.kubernetes.io/name: zonoplan
    app.kubernetes.io/component: planner
spec:
  maxUnavailable: 1
  unhealthyPodEvictionPolicy: AlwaysAllow
  selector:
    matchLabels:
      app.kubernetes.io/name: zonoplan
      app.kubernetes.io/component: planner
