# The merge of the sweep in sweep.yaml: gathers the jobs' files, keeps the best restarts and writes
# the policies, curves and summary into /data/policies. It fails, naming them, if jobs are missing.
apiVersion: batch/v1
kind: Job
metadata:
  name: btc-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: btc:latest
          workingDir: /btc
          command: ["btc", "train", "trees/minecraft.bts", "--seed", "0",
                    "--merge", "/data/sweep", "--out", "/data/policies"]
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: btc-sweep }
