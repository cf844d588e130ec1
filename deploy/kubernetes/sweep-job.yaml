# A sweep as a Kubernetes Indexed Job: pod k runs shard k of `completions`.
#
#   kubectl create configmap walker-sweep-spec --from-file=spec.toml=SPEC.toml
#   kubectl apply -f deploy/kubernetes/sweep-job.yaml
#   kubectl wait --for=condition=complete job/walker-sweep --timeout=24h
#   kubectl apply -f deploy/kubernetes/merge-job.yaml
#
# The image is deploy/Dockerfile (the `walker` binary with the repository's assets in
# /walker, its working directory). The spec is mounted beside the shipped ones, at
# /walker/assets/sweeps/job.toml, so that its paths (relative to its folder, as
# `base = "../scenarios/nominal.toml"`) name the image's assets. Shards go to a
# ReadWriteMany volume shared by the pods.
# Keep `completions` and the N of `--shard` equal: a shard depends only on its index and N,
# so a retried pod rewrites the same file, and a pod finding its shard finished exits at once.
# Every pod is PID 1 in its own namespace: the shards' temporary files have random names
# (created exclusively, locked while written), so pods on the shared volume never touch each
# other's files; the first pod to write the folder's _spec.toml wins and the others check
# theirs against it. The folder is a Parquet dataset as is (pandas.read_parquet("sweep")).
apiVersion: batch/v1
kind: Job
metadata:
  name: walker-sweep
spec:
  completionMode: Indexed
  completions: 64
  parallelism: 16
  backoffLimit: 128
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: walker:latest
          command: ["sh", "-c"]
          args:
            - walker sweep /walker/assets/sweeps/job.toml --out /data/sweep --shard "${JOB_COMPLETION_INDEX}/64"
          env:
            - name: RAYON_NUM_THREADS
              value: "4"
          resources:
            requests:
              cpu: "4"
              memory: 1Gi
            limits:
              memory: 2Gi
          volumeMounts:
            - name: spec
              mountPath: /walker/assets/sweeps/job.toml
              subPath: spec.toml
              readOnly: true
            - name: data
              mountPath: /data
      volumes:
        - name: spec
          configMap:
            name: walker-sweep-spec
        - name: data
          persistentVolumeClaim:
            claimName: walker-sweeps
