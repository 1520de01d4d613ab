# Join the shards of the sepiida-sweep Indexed Job into /results/results.parquet, summary.md
# and plots/ (see sweep-job.yaml). Read them out with e.g. `kubectl cp` from a pod that
# mounts the volume.
apiVersion: batch/v1
kind: Job
metadata:
  name: sepiida-sweep-merge
spec:
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: sepiida:latest
          command: ["/bin/sh", "-c"]
          args:
            - exec sepiida sweep merge /spec/sweep.toml /results/results-shard-*-of-*.parquet --out /results
          resources:
            requests: {cpu: "1", memory: 1Gi}
          volumeMounts:
            - {name: spec, mountPath: /spec, readOnly: true}
            - {name: results, mountPath: /results}
      volumes:
        - name: spec
          configMap: {name: sepiida-sweep-spec}
        - name: results
          persistentVolumeClaim: {claimName: sepiida-sweep-results}
