# A btc training sweep as a Kubernetes Indexed Job: one pod per job of `btc train --plan`
# (completions = the number of lines it prints: 24 for trees/minecraft.bts), each running job
# JOB_COMPLETION_INDEX (`--shard auto`) into a shared volume, where every job writes only its own
# files; then a second Job merges them. Build an image holding btc, btc-train, libtorch (LIBTORCH)
# and the project's trees/, actions/ and scenarios/ (here `btc:latest`, with them under /btc), and a
# ReadWriteMany claim `btc-sweep`. Apply this, wait for `btc-sweep` to complete, then apply
# merge.yaml.
apiVersion: batch/v1
kind: Job
metadata:
  name: btc-sweep
spec:
  completionMode: Indexed
  completions: 24
  parallelism: 8
  backoffLimitPerIndex: 3
  # A failed pod's retry starts only once the failed pod has stopped, so that two pods of one index
  # never write its files at once (the retry, named JOB-INDEX as the pod before it, then takes over
  # its lock: docs/sweeps.md).
  podReplacementPolicy: Failed
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: train
          image: btc:latest
          workingDir: /btc
          command: ["btc", "train", "trees/minecraft.bts", "--shard", "auto", "--jobs", "1",
                    "--seed", "0", "--out", "/data/sweep"]
          resources:
            requests: { cpu: "1", memory: 1Gi }
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: btc-sweep }
