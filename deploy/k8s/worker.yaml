# The workers: stateless, scaled by hand (kubectl scale deployment flapsweep-worker --replicas=N)
# or on the queue depth (keda-scaledobject.yaml). SIGTERM drains a pod: its running points finish
# within the grace period or go back to the queue.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: flapsweep-worker
  labels: {app: flapsweep, role: worker}
spec:
  replicas: 2
  selector:
    matchLabels: {app: flapsweep, role: worker}
  template:
    metadata:
      labels: {app: flapsweep, role: worker}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9100"
    spec:
      terminationGracePeriodSeconds: 40
      containers:
        - name: worker
          image: flapsweep:latest
          args: ["worker", "--concurrency", "2", "--shutdown-grace-s", "30", "--metrics-bind", "0.0.0.0:9100"]
          env:
            - name: FLAPSWEEP_DATABASE
              valueFrom: {secretKeyRef: {name: flapsweep, key: database-url}}
          ports:
            - {name: metrics, containerPort: 9100}
          resources:
            # One point per core at a time.
            requests: {cpu: "2", memory: 512Mi}
            limits: {cpu: "2", memory: 1Gi}
