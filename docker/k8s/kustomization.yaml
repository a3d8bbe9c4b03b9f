# docker/k8s/make-secrets.sh && kubectl apply -k docker/k8s
# Needs a ReadWriteMany storage class for the library (pvc.yaml); without one, use the
# object-store overlay instead: kubectl apply -k docker/k8s/object-store
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs: { app.kubernetes.io/part-of: motex }
resources:
  - configmap.yaml
  - pvc.yaml
  - deployment.yaml
  - service.yaml
  - pdb.yaml
  - ingress.yaml
# The Secrets the Deployment mounts (motex-token, motex-cursor-key). kustomize appends a hash of
# the content to each name and rewrites the Deployment's references, so a new secret rolls the
# pods. The files are not committed: make-secrets.sh writes them (openssl rand).
secretGenerator:
  - name: motex-token
    files: [token=secrets/token]
  - name: motex-cursor-key
    files: [key=secrets/cursor_key]
images:
  - name: motexd                      # the tag is the project version (CMakeLists.txt); pin a digest in production
    newTag: "0.1.0"
