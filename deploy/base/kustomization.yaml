# The zonoplan service: Deployment, Services, HorizontalPodAutoscaler, PodDisruptionBudget.
# deploy/kustomization.yaml applies it as is; overlays (deploy/overlays/example/) patch it.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
