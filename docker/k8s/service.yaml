# Streams are long-lived HTTP responses; kube-proxy balances connections. Sessions live in one
# replica's memory, so the Service keeps a client on one pod (ClientIP affinity); a client that
# loses its pod resumes its stream with its cursor on another one.
apiVersion: v1
kind: Service
metadata:
  name: motexd
  labels: { app.kubernetes.io/name: motexd }
spec:
  selector: { app.kubernetes.io/name: motexd }
  ports:
    - { name: http, port: 80, targetPort: http }
  sessionAffinity: ClientIP
  sessionAffinityConfig:
    clientIP: { timeoutSeconds: 3600 }
