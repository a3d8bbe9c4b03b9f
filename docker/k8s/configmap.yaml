# motexd limits, as MOTEXD_* environment variables (every flag has one; see server/config.h).
apiVersion: v1
kind: ConfigMap
metadata:
  name: motexd-config
  labels: { app.kubernetes.io/name: motexd }
data:
  MOTEXD_MAX_STREAMS: "1000"
  MOTEXD_MAX_SESSIONS: "10000"
  MOTEXD_MAX_FRAMES: "10000"
  MOTEXD_MAX_FPS: "120"
  MOTEXD_MORPH_CACHE_BYTES: "268435456"
  MOTEXD_WRITE_TIMEOUT: "10"
  MOTEXD_SHUTDOWN_GRACE: "5"
  MOTEXD_RETRY_AFTER: "5"
