# PostgreSQL for running the sweep service's store on more than one machine. The default,
# single-machine store is embedded SQLite and needs none of this.
services:
  postgres:
    image: postgres:16
    environment:
      POSTGRES_DB: flapsweep
      POSTGRES_HOST_AUTH_METHOD: trust
    ports:
      - "127.0.0.1:5432:5432"
    volumes:
      - flapsweep-pg:/var/lib/postgresql/data
volumes:
  flapsweep-pg:
