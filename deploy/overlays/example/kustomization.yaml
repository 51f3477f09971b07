# An example overlay: copy this directory next to your own manifests and edit it.
#   kubectl kustomize deploy/overlays/example      # print what would be applied
#   kubectl apply -k deploy/overlays/example
# It changes only what a cluster usually needs: the namespace, the image, the replica count
# (and the autoscaler's bounds with it) and the container's resources. Everything else comes
# from the base in deploy/base/.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: planning
resources:
  - ../../base
# The image you pushed (see the Dockerfile); a digest pins it better than a tag.
images:
  - name: zonoplan
    newName: registry.example.com/robotics/zonoplan
    newTag: "0.1.0"
# The starting replica count. The HorizontalPodAutoscaler owns the count once it runs, so
# its bounds are patched too (hpa-bounds.yaml).
replicas:
  - name: zonoplan
    count: 3
patches:
  - path: resources.yaml
    target:
      group: apps
      version: v1
      kind: Deployment
      name: zonoplan
  - path: hpa-bounds.yaml
    target:
      group: autoscaling
      version: v2
      kind: HorizontalPodAutoscaler
      name: zonoplan
