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
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: motexd
          image: motexd:latest          # docker build -f docker/Dockerfile -t motexd .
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
          resources:
            requests: { cpu: "1", memory: 512Mi }
            limits: { memory: 2Gi }
          volumeMounts:
            - { name: library, mountPath: /library }
            - { name: token, mountPath: /run/secrets/motex, readOnly: true }
            - { name: cursor-key, mountPath: /run/secrets/motex-cursor, readOnly: true }
      volumes:
        - name: library
          persistentVolumeClaim: { claimName: motex-library }
        - name: token
          secret:
            secretName: motex-token     # kubectl create secret generic motex-token --from-literal=token=$(openssl rand -hex 32)
            optional: false             # motexd exits if MOTEXD_TOKEN_FILE is unreadable
        - name: cursor-key
          secret:
            secretName: motex-cursor-key   # kubectl create secret generic motex-cursor-key --from-literal=key=$(openssl rand -hex 32)
            optional: false                # motexd exits if MOTEXD_CURSOR_KEY_FILE is unreadable
