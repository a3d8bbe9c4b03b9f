# motexd without a ReadWriteMany volume: the library lives in an object store (S3, GCS, Azure
# Blob: anything rclone reads). Each pod keeps its own copy in an emptyDir, filled before motexd
# starts (initContainer) and kept in sync every 10 s (sidecar); motexd's directory poll serves
# what the sync brings. The fleet is read-only: textures are built by a pipeline (`motex build`)
# and published with `rclone copy x.mtex motex:BUCKET/library/` (write to a temp name and move,
# or rclone's own upload, which is atomic per object); uploads to motexd are off (no token), as
# a write to one pod's copy would be undone by the next sync. Convergence: the sync interval.
#
#   docker/k8s/make-secrets.sh
#   cp docker/k8s/object-store/rclone.conf.example docker/k8s/object-store/secrets/rclone.conf   # fill in
#   kubectl apply -k docker/k8s/object-store
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ..
secretGenerator:
  - name: motex-rclone
    files: [rclone.conf=secrets/rclone.conf]
configMapGenerator:
  - name: motex-library-remote
    literals:
      - MOTEX_LIBRARY_REMOTE=motex:my-bucket/library   # remote "motex" of rclone.conf, then the path
patches:
  - path: no-shared-volume.yaml          # the claim goes
  - path: sync-sidecar.yaml
    target: { kind: Deployment, name: motexd }
