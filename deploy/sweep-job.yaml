# A sweep (docs/api.md, "Sweeps") as a Kubernetes Indexed Job: pod I of N runs shard I/N of
# the spec in the ConfigMap and writes it to /data/shard-I on a shared volume. When every
# index has succeeded, deploy/sweep-merge-job.yaml joins the shards (README, "Sweeps on
# Kubernetes").
#
# N is `completions` and must equal the N of `--shard` below; `parallelism` is how many
# pods run at once. A pod that is stopped (node drain, preemption) or fails is replaced and
# resumes its shard from the journal on the volume: finished runs are never redone.
apiVersion: v1
kind: ConfigMap
metadata:
  name: zonoplan-sweep-spec
  labels:
    app.kubernetes.io/name: zonoplan
    app.kubernetes.io/component: sweep
data:
  # Replace with your spec (e.g. sweeps/robustness.yaml).
  spec.yaml: |
    base:
      scenario: default
    grid:
      - pointer: /scenario
        values: [default, wall-0.15, wall-0.19, no-wall]
      - perturb: {seed: 1905721600, count: 250, xy: 0.003, theta: 0.02, nominal: true}
      - pointer: /config/error_bound
        values: [thesis, sound, tight]
---
# Every pod writes its own directory; pods on different nodes need ReadWriteMany.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: zonoplan-sweep-data
  labels:
    app.kubernetes.io/name: zonoplan
    app.kubernetes.io/component: sweep
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: zonoplan-sweep
  labels:
    app.kubernetes.io/name: zonoplan
    app.kubernetes.io/component: sweep
    app.kubernetes.io/version: "0.1.0"
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  # Retries per index, not for the whole Job: one bad node does not fail the other shards.
  backoffLimitPerIndex: 3
  # A pod evicted or preempted is not a failure of its shard (it resumes from the journal).
  podFailurePolicy:
    rules:
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
            status: "True"
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels:
        app.kubernetes.io/name: zonoplan
        app.kubernetes.io/component: sweep
    spec:
      restartPolicy: Never
      # SIGTERM stops the sweep within one session step; the journal is then complete.
      terminationGracePeriodSeconds: 30
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 65532
        runAsGroup: 65532
        # The volume is made writable for the image's user.
        fsGroup: 65532
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: sweep
          # Replace with the path the image was pushed to (see the Dockerfile).
          image: zonoplan:0.1.0
          imagePullPolicy: IfNotPresent
          # The image has no shell: the index comes in through the environment, and the
          # kubelet expands $(SHARD) in the arguments. "/4" is `completions`.
          args:
            - sweep
            - --spec
            - /spec/spec.yaml
            - --out
            - /data/shard-$(SHARD)
            - --shard
            - $(SHARD)/4
          env:
            - name: SHARD
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
            # One session at a time per whole core of the CPU limit.
            - name: ZONOPLAN_SWEEP_JOBS
              valueFrom:
                resourceFieldRef:
                  containerName: sweep
                  resource: limits.cpu
                  divisor: "1"
          resources:
            # CPU-bound; memory is the journal and one session per thread (a few MiB).
            requests:
              cpu: "2"
              memory: 128Mi
            limits:
              cpu: "2"
              memory: 512Mi
          volumeMounts:
            - name: spec
              mountPath: /spec
              readOnly: true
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
        - name: spec
          configMap:
            name: zonoplan-sweep-spec
        - name: data
          persistentVolumeClaim:
            claimName: zonoplan-sweep-data
