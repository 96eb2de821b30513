# The database URL and the API's write token. Fill in and apply once; never commit real values.
apiVersion: v1
kind: Secret
metadata:
  name: flapsweep
type: Opaque
stringData:
  database-url: postgres://flapsweep:CHANGE-ME@flapsweep-postgres/flapsweep
  api-token: CHANGE-ME
  postgres-password: CHANGE-ME
