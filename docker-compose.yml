# One machine, several workers (docs/deploy.md): PostgreSQL, the API that solves nothing, and
# workers to scale:
#
#   FLAPSWEEP_API_TOKEN=… docker compose up --build --scale worker=4
#
# The API binds a non-loopback address inside its container, so it needs the write token; it
# answers the host names below besides localhost. The workers wait for the API to migrate the
# schema: a worker refuses a store without it, exits non-zero, and is restarted.
services:
  postgres:
    image: postgres:16
    environment:
      POSTGRES_DB: flapsweep
      POSTGRES_USER: flapsweep
      POSTGRES_HOST_AUTH_METHOD: trust
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U flapsweep -d flapsweep"]
      interval: 2s
      timeout: 3s
      retries: 30
    volumes:
      - flapsweep-pg:/var/lib/postgresql/data

  api:
    build: .
    image: flapsweep
    command: ["serve", "--workers", "0", "--bind", "0.0.0.0:8080"]
    environment:
      FLAPSWEEP_DATABASE: postgres://flapsweep@postgres/flapsweep
      FLAPSWEEP_API_TOKEN: ${FLAPSWEEP_API_TOKEN:?set FLAPSWEEP_API_TOKEN to the API's write token}
      FLAPSWEEP_ALLOWED_HOSTS: api
    ports:
      - "127.0.0.1:8080:8080"
    depends_on:
      postgres:
        condition: service_healthy

  worker:
    image: flapsweep
    command: ["worker", "--metrics-bind", "0.0.0.0:9100"]
    environment:
      FLAPSWEEP_DATABASE: postgres://flapsweep@postgres/flapsweep
    depends_on:
      api:
        condition: service_started
    restart: on-failure
    stop_grace_period: 40s

volumes:
  flapsweep-pg:
