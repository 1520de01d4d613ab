# A sweep as a Kubernetes Indexed Job: pod i runs shard i/N (JOB_COMPLETION_INDEX is i),
# then the merge Job joins the shards. N is `completions`; keep it and SHARDS equal.
#
#   kubectl create configmap sepiida-sweep-spec --from-file=sweep.toml=sweeps/fig15-monte-carlo.toml
#   kubectl apply -f deploy/kubernetes/sweep-job.yaml
#   kubectl wait --for=condition=complete job/sepiida-sweep --timeout=1h
#   kubectl apply -f deploy/kubernetes/merge-job.yaml
#
# The image holds the sepiida binary (deploy/Containerfile). The results volume must be
# ReadWriteMany (NFS, CephFS, a cloud file share) so that every pod and the merge see it.
# A spec with a mission or files of its own: put those files in the ConfigMap too, with the
# relative paths the spec uses.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: sepiida-sweep-results
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: sepiida-sweep
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 2     # a failed pod reruns its own shard; shards are deterministic
  maxFailedIndexes: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: sepiida:latest
          env:
            - name: SHARDS
              value: "16"
            - name: THREADS
              value: "2"
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec sepiida sweep /spec/sweep.toml
              --shard "${JOB_COMPLETION_INDEX}/${SHARDS}"
              --threads "${THREADS}" --out /results
          resources:
            requests: {cpu: "2", memory: 512Mi}
            limits: {cpu: "2", memory: 1Gi}
          volumeMounts:
            - {name: spec, mountPath: /spec, readOnly: true}
            - {name: results, mountPath: /results}
      volumes:
        - name: spec
          configMap: {name: sepiida-sweep-spec}
        - name: results
          persistentVolumeClaim: {claimName: sepiida-sweep-results}
