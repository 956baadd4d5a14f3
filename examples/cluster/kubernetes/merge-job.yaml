# Merges the shards of sweep-job.yaml into one CSV on the shared volume, byte for byte what
# `grasplab sweep FILE --out result.csv` writes on one machine (docs/cluster.md). grasplab
# refuses a missing, incomplete, duplicate or foreign shard, and then the pod fails. Apply it
# once the sweep is complete:
#   kubectl wait --for=condition=Complete job/grasplab-sweep --timeout=24h
#   kubectl apply -f examples/cluster/kubernetes/merge-job.yaml
#
# scripts/test-cluster.sh runs this container's command line as the pod would, after the
# shards, and compares the result with the single-machine CSV.
apiVersion: batch/v1
kind: Job
metadata:
  name: grasplab-merge
  labels:
    app.kubernetes.io/name: grasplab
    app.kubernetes.io/component: merge
spec:
  backoffLimit: 2
  template:
    metadata:
      labels:
        app.kubernetes.io/name: grasplab
        app.kubernetes.io/component: merge
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: merge
          image: grasplab:0.1.0
          imagePullPolicy: IfNotPresent
          command:
            - grasplab
            - sweep
            - merge
            - /var/lib/grasplab/shards
            - --out
            - /var/lib/grasplab/result.csv
          resources:
            requests:
              cpu: "1"
              memory: 128Mi
            limits:
              cpu: "1"
              memory: 512Mi
          volumeMounts:
            - name: results
              mountPath: /var/lib/grasplab
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: grasplab-results
