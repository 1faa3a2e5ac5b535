# Merges the parts that render-job.yaml wrote to the claim `snell-out` into
# /out/image.exr; apply it once the render job is complete:
#
#   kubectl wait --for=condition=complete --timeout=24h job/snell-render
#   kubectl apply -f scripts/k8s/merge-job.yaml
#   kubectl wait --for=condition=complete --timeout=1h job/snell-merge
#
# It runs `snell merge /out/part-*.exr -o /out/image.exr` (the finished parts, not the
# part-K.partial.exr checkpoints); snell checks that the parts are all there and agree.
# The image is the render job's placeholder (see render-job.yaml). For a PNG, make the
# output /out/image.png.
apiVersion: batch/v1
kind: Job
metadata:
  name: snell-merge
spec:
  completions: 1
  backoffLimit: 2
  template:
    metadata:
      labels:
        app: snell-merge
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example.com/snell:latest
          command:
            - /bin/sh
            - -c
            - |
              set --
              for f in /out/part-*.exr; do
                case $f in *.partial.exr) ;; *) set -- "$@" "$f" ;; esac
              done
              exec snell merge "$@" -o /out/image.exr
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: snell-out
