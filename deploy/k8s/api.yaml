# The API: answers requests and the page, migrates the schema at start, solves nothing.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: flapsweep-api
  labels: {app: flapsweep, role: api}
spec:
  replicas: 1
  selector:
    matchLabels: {app: flapsweep, role: api}
  template:
    metadata:
      labels: {app: flapsweep, role: api}
    spec:
      containers:
        - name: api
          image: flapsweep:latest
          args: ["serve", "--workers", "0", "--bind", "0.0.0.0:8080"]
          env:
            - name: FLAPSWEEP_DATABASE
              valueFrom: {secretKeyRef: {name: flapsweep, key: database-url}}
            - name: FLAPSWEEP_API_TOKEN
              valueFrom: {secretKeyRef: {name: flapsweep, key: api-token}}
            # The names clients reach the service by (the Service's, and an Ingress host).
            - name: FLAPSWEEP_ALLOWED_HOSTS
              value: flapsweep-api,flapsweep-api.default.svc.cluster.local
          ports:
            - {name: http, containerPort: 8080}
          # The probes name a loopback host: the service answers only the hosts it is told.
          readinessProbe:
            httpGet:
              path: /healthz
              port: http
              httpHeaders: [{name: Host, value: localhost}]
            periodSeconds: 5
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
              httpHeaders: [{name: Host, value: localhost}]
            periodSeconds: 20
            failureThreshold: 3
          resources:
            requests: {cpu: 250m, memory: 256Mi}
---
apiVersion: v1
kind: Service
metadata:
  name: flapsweep-api
  labels: {app: flapsweep, role: api}
spec:
  selector: {app: flapsweep, role: api}
  ports:
    - {name: http, port: 80, targetPort: http}
