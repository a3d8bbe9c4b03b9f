# One library shared by every replica: a ReadWriteMany volume (NFS, CephFS, EFS, Filestore,
# Azure Files). The replica that receives an upload writes ID.mtex into it atomically (temp
# file + rename) and job state into .jobs/. Every replica follows the directory: inotify does not
# see another node's writes on a network filesystem, so motexd detects one (statfs) and rescans
# it every second (--library-poll; README "Running a cluster"), and serves a change within that.
#
# The default storage classes of the big managed clusters are ReadWriteOnce (GKE standard-rwo,
# EKS gp2/gp3, AKS managed-csi): with them this claim stays Pending and so do the pods. Either
# name a ReadWriteMany class below, or use the object-store variant, which needs no shared
# volume: kubectl apply -k docker/k8s/object-store (README "Kubernetes").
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
  # storageClassName: nfs-client        # a ReadWriteMany class of your cluster
