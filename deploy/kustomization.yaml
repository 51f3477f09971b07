# `kubectl apply -k deploy/` installs the zonoplan service (in the current namespace, or
# `-n NAMESPACE`): the base in base/, unchanged. Overlays patch the same base
# (overlays/example/: namespace, image, replicas, resources).
#
# Not included, on purpose: sweep-job.yaml and sweep-merge-job.yaml (one-off batch Jobs,
# applied by hand; README, "Sweeps on Kubernetes"), and grafana/ and prometheus/ (the
# dashboard and the alert rules go to your Grafana and Prometheus, not to the API server).
# The base lives in its own directory because kustomize refuses an overlay inside the
# directory of its base (a cycle).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - base
