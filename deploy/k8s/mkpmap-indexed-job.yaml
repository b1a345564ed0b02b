# An Indexed Job: one photon-map shard per completion index, then a merge.
# Pods share /data (a ReadWriteMany volume). Apply with kubectl apply -f;
# run merge-maps (the second Job) once the first has completed:
#   kubectl wait --for=condition=complete job/slowlight-mkpmap
#   kubectl apply -f mkpmap-indexed-job.yaml -l step=merge   (or keep it separate)
# Not tested here (no cluster); the commands are those of deploy/slurm.
apiVersion: batch/v1
kind: Job
metadata:
  name: slowlight-mkpmap
  labels: {app: slowlight, step: shards}
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 4   # a failed index is retried; shards depend only on it
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: mkpmap
          image: slowlight:latest   # an image with the slowlight binary on PATH
          workingDir: /data
          command: ["sh", "-c"]
          args:
            - slowlight mkpmap -fo+ -apt office.tpm 100m 3934284226 --shard "$JOB_COMPLETION_INDEX/8" office.rad
          resources:
            requests: {cpu: "2", memory: "2Gi"}
          volumeMounts: [{name: data, mountPath: /data}]
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: slowlight-data}
---
apiVersion: batch/v1
kind: Job
metadata:
  name: slowlight-merge-maps
  labels: {app: slowlight, step: merge}
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: slowlight:latest
          workingDir: /data
          command: ["sh", "-c", "slowlight merge-maps --force -o office.tpm office.tpm.shard-*-of-8"]
          volumeMounts: [{name: data, mountPath: /data}]
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: slowlight-data}
