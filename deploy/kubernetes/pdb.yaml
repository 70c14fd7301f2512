# Voluntary disruptions (node drains, cluster upgrades) take at most one pod at a
# time, so with the minimum of 2 replicas one always serves.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: kinserve
  labels:
    app.kubernetes.io/name: kinserve
    app.kubernetes.io/component: server
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: kinserve
      app.kubernetes.io/component: server
