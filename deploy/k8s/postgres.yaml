# PostgreSQL in the cluster, for when no managed database is at hand: one replica with a volume.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: flapsweep-postgres
  labels: {app: flapsweep, role: database}
spec:
  serviceName: flapsweep-postgres
  replicas: 1
  selector:
    matchLabels: {app: flapsweep, role: database}
  template:
    metadata:
      labels: {app: flapsweep, role: database}
    spec:
      containers:
        - name: postgres
          image: postgres:16
          env:
            - {name: POSTGRES_DB, value: flapsweep}
            - {name: POSTGRES_USER, value: flapsweep}
            - name: POSTGRES_PASSWORD
              valueFrom: {secretKeyRef: {name: flapsweep, key: postgres-password}}
            - {name: PGDATA, value: /var/lib/postgresql/data/pgdata}
          ports:
            - {name: postgres, containerPort: 5432}
          readinessProbe:
            exec: {command: ["pg_isready", "-U", "flapsweep", "-d", "flapsweep"]}
            periodSeconds: 5
          volumeMounts:
            - {name: data, mountPath: /var/lib/postgresql/data}
  volumeClaimTemplates:
    - metadata: {name: data}
      spec:
        accessModes: [ReadWriteOnce]
        resources: {requests: {storage: 10Gi}}
---
apiVersion: v1
kind: Service
metadata:
  name: flapsweep-postgres
  labels: {app: flapsweep, role: database}
spec:
  selector: {app: flapsweep, role: database}
  ports:
    - {name: postgres, port: 5432, targetPort: postgres}
