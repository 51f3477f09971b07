# The autoscaler's bounds, to match the replica count of kustomization.yaml.
- op: replace
  path: /spec/minReplicas
  value: 3
- op: replace
  path: /spec/maxReplicas
  value: 20
