# Checks that every shard of the sweep is there and writes _summary.json and the maps
# (`walker sweep --merge`); run it after deploy/kubernetes/sweep-job.yaml completes. It fails,
# naming the missing shards, if some are not there.
apiVersion: batch/v1
kind: Job
metadata:
  name: walker-sweep-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: walker:latest
          command: ["walker", "sweep", "--merge", "/data/sweep"]
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: walker-sweeps
