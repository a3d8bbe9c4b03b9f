# One library shared by every replica. ReadWriteMany (NFS, CephFS, EFS, Filestore...) lets the
# replica that receives an upload write the .mtex; the others see it after a reload (SIGHUP or
# POST /v1/library/reload). For a read-only fleet fed by a CI job, use ReadOnlyMany and mount it
# readOnly in deployment.yaml.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: motex-library
  labels: { app.kubernetes.io/name: motexd }
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 10Gi
  # storageClassName: nfs-client
