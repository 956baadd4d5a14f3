# A sharded grasplab sweep as an Indexed Job (docs/cluster.md). Kubernetes runs `completions`
# pods, each with its own JOB_COMPLETION_INDEX K in 0..completions-1; the container runs the
# sweep's runs whose index % N == K (N = --shards, equal to completions) and writes
# shards/shard-K-of-N.csv (rows as they finish) and .json (complete or not) on the shared
# volume. A pod that fails or is evicted is replaced for the same index, and the new one
# continues after the last complete row on the volume.
#
# The sweep file comes from the ConfigMap grasplab-sweep, key sweep.json:
#   kubectl create configmap grasplab-sweep --from-file=sweep.json=examples/cluster/study.json
# The image is the repository's Dockerfile (`grasplab` on PATH, user 10001), pushed where the
# cluster pulls from. When the Job is complete, merge-job.yaml merges the shards.
#
# scripts/test-cluster.sh runs this container's command line as the pod would (the same
# arguments, JOB_COMPLETION_INDEX set, the volumes as folders), for every index.
apiVersion: batch/v1
kind: Job
metadata:
  name: grasplab-sweep
  labels:
    app.kubernetes.io/name: grasplab
    app.kubernetes.io/component: sweep
spec:
  completionMode: Indexed
  # The number of shards: the same number as --shards below.
  completions: 100
  # Pods at a time (one CPU each).
  parallelism: 20
  # Retries of each index on its own; any index that fails for good fails the Job.
  backoffLimitPerIndex: 3
  maxFailedIndexes: 0
  podFailurePolicy:
    rules:
      # An evicted or preempted pod is not the shard's fault: retry it without counting.
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
  template:
    metadata:
      labels:
        app.kubernetes.io/name: grasplab
        app.kubernetes.io/component: sweep
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: shard
          image: grasplab:0.1.0
          imagePullPolicy: IfNotPresent
          command:
            - grasplab
            - sweep
            - /etc/grasplab/sweep.json
            - --shards
            - "100"
            - --out
            - /var/lib/grasplab/shards
          env:
            # One worker thread: the pod's one CPU.
            - name: RAYON_NUM_THREADS
              value: "1"
          resources:
            requests:
              cpu: "1"
              memory: 128Mi
            limits:
              cpu: "1"
              memory: 512Mi
          volumeMounts:
            - name: sweep
              mountPath: /etc/grasplab
              readOnly: true
            - name: results
              mountPath: /var/lib/grasplab
      volumes:
        - name: sweep
          configMap:
            name: grasplab-sweep
        - name: results
          persistentVolumeClaim:
            claimName: grasplab-results
