apiVersion: apps/v1
kind: Deployment
metadata:
  name: motexd
  labels: { app.kubernetes.io/name: motexd }
spec:
  replicas: 3
  selector:
    matchLabels: { app.kubernetes.io/name: motexd }
  strategy:
    type: RollingUpdate
    rollingUpdate: { maxUnavailable: 0, maxSurge: 1 }
  template:
    metadata:
      labels: { app.kubernetes.io/name: motexd }
    spec:
      # SIGTERM: readyz turns 503 (the pod leaves the Service), live streams get END "shutdown"
      # with their cursor and clients reconnect elsewhere; then motexd exits.
      terminationGracePeriodSeconds: 20
      automountServiceAccountToken: false   # motexd never talks to the API server
      enableServiceLinks: false
      # One replica per node where possible, and spread over zones: losing a node or a zone
      # leaves streams somewhere to resume.
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels: { app.kubernetes.io/name: motexd }
        - maxSkew: 1
          topologyKey: topology.kubernetes.io/zone
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels: { app.kubernetes.io/name: motexd }
      # The "restricted" Pod Security Standard: non-root (the image's uid 10001), no privilege
      # escalation, no capabilities, the runtime's seccomp profile, a read-only root filesystem.
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: { type: RuntimeDefault }
      containers:
        - name: motexd
          image: motexd:0.1.0           # docker build -f docker/Dockerfile -t motexd:0.1.0 . (kustomization.yaml pins it)
          imagePullPolicy: IfNotPresent
          args: []                      # e.g. ["--demo"] to seed an empty library
          ports:
            - { name: http, containerPort: 8080 }
          envFrom:
            - configMapRef: { name: motexd-config }
          env:
            - name: MOTEXD_TOKEN_FILE
              value: /run/secrets/motex/token
            - name: MOTEXD_CURSOR_KEY_FILE   # one key for all replicas: cursors resume on any pod
              value: /run/secrets/motex-cursor/key
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            runAsNonRoot: true
            capabilities: { drop: ["ALL"] }
            seccompProfile: { type: RuntimeDefault }
          readinessProbe:
            httpGet: { path: /readyz, port: http }
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            httpGet: { path: /healthz, port: http }
            initialDelaySeconds: 10
            periodSeconds: 10
            failureThreshold: 3
          startupProbe:                 # loading a large library can take a while
            httpGet: { path: /healthz, port: http }
            periodSeconds: 2
            failureThreshold: 60
          lifecycle:
            preStop:                    # let endpoints update before streams are told to move
              exec: { command: ["sleep", "3"] }
          # Sized from BENCHMARKS.md: a 30-minute soak with the default caches (256 MiB morphs +
          # 64 MiB responses) ends at 430 MiB RSS, 1,000 live streams add ~60 MB on pacers; the
          # serving benchmarks are CPU-bound on 2 cores. No CPU limit: CFS throttling would show
          # as lateness on every live stream of the pod. The mapped library is page cache (it
          # counts toward the limit but is reclaimable).
          resources:
            requests: { cpu: "1", memory: 768Mi }
            limits: { memory: 2Gi }
          volumeMounts:
            - { name: library, mountPath: /library }
            - { name: tmp, mountPath: /tmp }   # upload staging (the root filesystem is read-only)
            - { name: token, mountPath: /run/secrets/motex, readOnly: true }
            - { name: cursor-key, mountPath: /run/secrets/motex-cursor, readOnly: true }
      volumes:
        - name: library
          persistentVolumeClaim: { claimName: motex-library }
        - name: tmp
          emptyDir: { sizeLimit: 1Gi }
        - name: token
          secret:
            secretName: motex-token     # kustomization.yaml secretGenerator (make-secrets.sh)
            optional: false             # motexd exits if MOTEXD_TOKEN_FILE is unreadable
        - name: cursor-key
          secret:
            secretName: motex-cursor-key
            optional: false             # motexd exits if MOTEXD_CURSOR_KEY_FILE is unreadable
