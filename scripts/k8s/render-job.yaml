# Renders a scene in N parts on Kubernetes: an Indexed Job whose pod K runs
#   snell render SCENE --part auto --parts N -o /out/part-K.exr --resume
# (`--part auto` reads K from JOB_COMPLETION_INDEX) on a shared volume, the claim
# `snell-out` below, mounted at /out; merge-job.yaml then merges the parts.
#
#   kubectl apply -f scripts/k8s/render-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/snell-render
#   kubectl apply -f scripts/k8s/merge-job.yaml
#   kubectl wait --for=condition=complete --timeout=1h job/snell-merge
#
# Edit before applying:
# - image: `registry.example.com/snell:latest` is a placeholder for an image with
#   `snell` on its PATH and /bin/sh (the merge job's glob), e.g. a Debian image with
#   libembree and the release binary.
# - N: `completions`, and `--parts` in the args, must be the same number;
#   `parallelism` is how many pods render at once.
# - the scene: the built-in `showcase` here; a scene file can sit on the volume
#   (`/out/scene.toml`) or in the image. More snell flags go after `--resume`.
# - the claim: ReadWriteMany, so that pods on different nodes share it (NFS, CephFS…).
#
# An evicted, preempted or failed pod gets SIGTERM, on which snell writes its finished
# tiles to /out/part-K.partial.exr (it also does so now and then); the pod that
# replaces it resumes from there (--resume) and writes the same part.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: snell-out
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 10Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: snell-render
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimit: 8
  template:
    metadata:
      labels:
        app: snell-render
    spec:
      restartPolicy: Never
      # time for the checkpoint that SIGTERM starts
      terminationGracePeriodSeconds: 60
      containers:
        - name: render
          image: registry.example.com/snell:latest
          args:
            - render
            - showcase
            - --part
            - auto
            - --parts
            - "4"
            - -o
            - /out/part-{part}.exr
            - --resume
          resources:
            requests:
              cpu: "4"
              memory: 2Gi
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: snell-out
