# Joins the shards of deploy/sweep-job.yaml into /data/merged (runs.csv, summary.md,
# plot.svg). Create it once that Job is complete (README, "Sweeps on Kubernetes"):
#   kubectl wait --for=condition=complete job/zonoplan-sweep --timeout=24h
#   kubectl create -f deploy/sweep-merge-job.yaml
# It refuses, naming them, missing, duplicated or mismatched shards; list every shard.
apiVersion: batch/v1
kind: Job
metadata:
  name: zonoplan-sweep-merge
  labels:
    app.kubernetes.io/name: zonoplan
    app.kubernetes.io/component: sweep-merge
    app.kubernetes.io/version: "0.1.0"
spec:
  backoffLimit: 1
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels:
        app.kubernetes.io/name: zonoplan
        app.kubernetes.io/component: sweep-merge
    spec:
      restartPolicy: Never
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 65532
        runAsGroup: 65532
        fsGroup: 65532
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: merge
          image: zonoplan:0.1.0
          imagePullPolicy: IfNotPresent
          args:
            - sweep
            - merge
            - --out
            - /data/merged
            - /data/shard-0
            - /data/shard-1
            - /data/shard-2
            - /data/shard-3
          resources:
            requests:
              cpu: 250m
              memory: 64Mi
            limits:
              cpu: "1"
              memory: 256Mi
          volumeMounts:
            - name: data
              mountPath: /data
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
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: zonoplan-sweep-data
