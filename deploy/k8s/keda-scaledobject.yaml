# Scales the workers on the queue depth the API's /metrics exports (flapsweep_queue_depth),
# through KEDA's Prometheus scaler: one worker pod per 20 queued points, none when the queue is
# empty. Needs KEDA and a Prometheus that scrapes the API.
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: flapsweep-worker
spec:
  scaleTargetRef:
    name: flapsweep-worker
  minReplicaCount: 0
  maxReplicaCount: 50
  cooldownPeriod: 120
  triggers:
    - type: prometheus
      metadata:
        serverAddress: http://prometheus-server.monitoring.svc
        query: max(flapsweep_queue_depth)
        threshold: "20"
