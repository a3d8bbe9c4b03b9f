# JSON 6902 operations on the base Deployment (paths into docker/k8s/deployment.yaml).
# volumes/0 is the library, containers/0 motexd, env/0 its MOTEXD_TOKEN_FILE, volumeMounts/2
# the token: no token, so motexd refuses writes (403) and only serves.
- op: replace
  path: /spec/template/spec/volumes/0
  value:
    name: library
    emptyDir:
      sizeLimit: 20Gi
- op: remove
  path: /spec/template/spec/containers/0/volumeMounts/2
- op: remove
  path: /spec/template/spec/containers/0/env/0
- op: add
  path: /spec/template/spec/volumes/-
  value:
    name: rclone
    secret:
      secretName: motex-rclone
      optional: false
- op: add
  path: /spec/template/spec/initContainers
  value:
  - name: library-fetch
    image: rclone/rclone:1.68.2
    args:
    - sync
    - --config
    - /etc/rclone/rclone.conf
    - --cache-dir
    - /tmp/rclone
    - --include
    - '*.mtex'
    - $(MOTEX_LIBRARY_REMOTE)
    - /library
    envFrom:
    - configMapRef:
        name: motex-library-remote
    securityContext:
      allowPrivilegeEscalation: false
      readOnlyRootFilesystem: true
      runAsNonRoot: true
      capabilities:
        drop:
        - ALL
      seccompProfile:
        type: RuntimeDefault
    resources:
      requests:
        cpu: 50m
        memory: 64Mi
      limits:
        memory: 256Mi
    volumeMounts:
    - name: library
      mountPath: /library
    - name: tmp
      mountPath: /tmp
    - name: rclone
      mountPath: /etc/rclone
      readOnly: true
- op: add
  path: /spec/template/spec/containers/-
  value:
    name: library-sync
    image: rclone/rclone:1.68.2
    command:
    - /bin/sh
    - -c
    args:
    - while true; do rclone sync --config /etc/rclone/rclone.conf --cache-dir /tmp/rclone --include '*.mtex' "$MOTEX_LIBRARY_REMOTE"
      /library || echo "library sync failed"; sleep 10; done
    envFrom:
    - configMapRef:
        name: motex-library-remote
    securityContext:
      allowPrivilegeEscalation: false
      readOnlyRootFilesystem: true
      runAsNonRoot: true
      capabilities:
        drop:
        - ALL
      seccompProfile:
        type: RuntimeDefault
    resources:
      requests:
        cpu: 50m
        memory: 64Mi
      limits:
        memory: 256Mi
    volumeMounts:
    - name: library
      mountPath: /library
    - name: tmp
      mountPath: /tmp
    - name: rclone
      mountPath: /etc/rclone
      readOnly: true
