# Scale on CPU: kinserve's work is CPU-bound batches on a pool of KINSERVE_THREADS
# workers (= the CPU limit), so CPU utilisation of the request tracks load directly.
# 70 % leaves headroom for bursts while new pods start (a few seconds: the robots
# load in well under a second).
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: kinserve
  labels:
    app.kubernetes.io/name: kinserve
    app.kubernetes.io/component: server
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: kinserve
  minReplicas: 2
  maxReplicas: 20
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 0
      policies:
        - type: Percent
          value: 100
          periodSeconds: 30
    scaleDown:
      # Slowly: each removed pod drains its connections (and gRPC clients then
      # reconnect), so avoid flapping.
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
