# The shared volume of a sharded grasplab sweep (docs/cluster.md): every shard pod of
# sweep-job.yaml writes its two files into shards/ on it, and merge-job.yaml reads them there
# and writes result.csv beside them. ReadWriteMany, since shard pods run on many nodes at once
# (NFS, CephFS, EFS, Filestore, Azure Files, …). A 10^6-run study's shards and its merged CSV
# take about twice the merged file's size; see docs/cluster.md for the measured row size.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: grasplab-results
  labels:
    app.kubernetes.io/name: grasplab
spec:
  accessModes:
    - ReadWriteMany
  resources:
    requests:
      storage: 8Gi
