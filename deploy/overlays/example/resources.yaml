# Bigger pods: 2 cores requested, 4 allowed. ZONOPLAN_COMPUTE_THREADS follows limits.cpu by
# itself (a resourceFieldRef in the base), and the admission limit is raised with the cores.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: zonoplan
spec:
  template:
    spec:
      containers:
        - name: zonoplan
          resources:
            requests:
              cpu: "2"
              memory: 128Mi
            limits:
              cpu: "4"
              memory: 512Mi
          env:
            - name: ZONOPLAN_MAX_IN_FLIGHT
              value: "128"
