# Voluntary disruptions (node drains, cluster upgrades) take one replica at a time; its live
# streams get END "shutdown" with their cursors and resume on the others.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: motexd
  labels: { app.kubernetes.io/name: motexd }
spec:
  maxUnavailable: 1
  selector:
    matchLabels: { app.kubernetes.io/name: motexd }
