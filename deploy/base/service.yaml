# Two Services for the zonoplan pods.
#
# zonoplan (ClusterIP): one virtual IP for both ports. Fine for REST and for gRPC clients
# that open many short connections. But gRPC runs over HTTP/2, whose connections are
# long-lived and carry every call multiplexed: kube-proxy balances per TCP connection (L4),
# so a client with one channel sends everything to one pod, and pods added by the autoscaler
# get no traffic from existing channels. For gRPC, balance per call (L7) instead:
#   - client side: point the channel at the headless Service below,
#     dns:///zonoplan-headless.<namespace>.svc.cluster.local:50051, with the round_robin
#     policy, and set a max connection age / re-resolve so new pods are picked up; or
#   - a proxy that speaks HTTP/2 (Envoy, Linkerd or Istio sidecars, a gRPC-aware ingress or
#     Gateway API GRPCRoute) in front of the ClusterIP Service; appProtocol below tells it
#     the port is cleartext HTTP/2.
apiVersion: v1
kind: Service
metadata:
  name: zonoplan
  labels:
    app.kubernetes.io/name: zonoplan
    app.kubernetes.io/component: planner
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: zonoplan
    app.kubernetes.io/component: planner
  ports:
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
      appProtocol: http
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
---
# Headless: DNS returns every ready pod's IP, for client-side per-call gRPC balancing.
# Not-ready pods (starting, or draining with /readyz at 503) are left out.
apiVersion: v1
kind: Service
metadata:
  name: zonoplan-headless
  labels:
    app.kubernetes.io/name: zonoplan
    app.kubernetes.io/component: planner
spec:
  clusterIP: None
  publishNotReadyAddresses: false
  selector:
    app.kubernetes.io/name: zonoplan
    app.kubernetes.io/component: planner
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
      appProtocol: http
