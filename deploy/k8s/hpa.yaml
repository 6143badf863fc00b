# Planning is CPU-bound, so CPU utilisation is the signal to add or remove pods.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: caplan
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: caplan
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 120
