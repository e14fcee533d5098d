# Scales the Deployment on CPU: solves are CPU-bound (a few microseconds each, no I/O), so CPU
# utilization of the request (1 core) is the load signal. Clients find new pods when they
# re-resolve the headless Service's DNS (docker/README.md, "Scaling").
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: densik
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: densik
  minReplicas: 2
  maxReplicas: 12
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      # Slow to remove pods: each removal moves its clients' connections elsewhere.
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
    scaleUp:
      stabilizationWindowSeconds: 0
      policies:
        - type: Percent
          value: 100
          periodSeconds: 30
