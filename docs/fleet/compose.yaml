# A fleet on one host: PostgreSQL, three asr-server replicas and HAProxy in front (docs/FLEET.md).
#   docker compose -f docs/fleet/compose.yaml up --build     then http://localhost:8080/v1/...
# The image is the repository's Dockerfile; the first replica to start seeds the demo data into
# the empty database (ASR_SEED; the others find it seeded).
services:
  db:
    image: postgres:15
    environment:
      POSTGRES_USER: asr
      POSTGRES_PASSWORD: asr-change-me
      POSTGRES_DB: asr
    volumes: [asr-db:/var/lib/postgresql/data]
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "asr", "-d", "asr"]
      interval: 5s
      retries: 12
  asr-1: &asr
    build: ../..
    command: ["serve", "--host", "0.0.0.0", "--insecure"]
    environment: &asr-env
      ASR_DB: postgresql://asr:asr-change-me@db:5432/asr
      ASR_INSTANCE_ID: asr-1
      ASR_SESSION_LEASE_SECONDS: "10"
    depends_on:
      db: {condition: service_healthy}
    stop_grace_period: 30s
  asr-2:
    <<: *asr
    environment: {<<: *asr-env, ASR_INSTANCE_ID: asr-2}
  asr-3:
    <<: *asr
    environment: {<<: *asr-env, ASR_INSTANCE_ID: asr-3}
  lb:
    image: haproxy:2.6
    volumes: ["./haproxy.cfg:/usr/local/etc/haproxy/haproxy.cfg:ro"]
    ports: ["8080:8080"]
    depends_on: [asr-1, asr-2, asr-3]
volumes:
  asr-db:
