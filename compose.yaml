# grasplab on PostgreSQL: two replicas behind nginx (docs/deploy.md). The same shape as
# tests/deployment.rs runs on loopback: PostgreSQL, `grasplab serve --database postgres://…` per
# replica, nginx with deploy/nginx.conf. Not run in CI (no Docker engine there).
#
#   docker compose up --build        # then http://localhost:8080/
#
# Change the password (here and in the URL) before exposing anything.

x-grasplab: &grasplab
  build: .
  image: grasplab
  restart: unless-stopped
  depends_on:
    postgres:
      condition: service_healthy

services:
  postgres:
    image: postgres:15-bookworm
    restart: unless-stopped
    environment:
      POSTGRES_USER: grasplab
      POSTGRES_PASSWORD: grasplab
      POSTGRES_DB: grasplab
    volumes:
      - postgres-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U grasplab -d grasplab"]
      interval: 2s
      timeout: 3s
      retries: 30

  # The image listens on 0.0.0.0:8080 (GRASPLAB_ADDR in the Dockerfile); the data folder
  # (/var/lib/grasplab) holds nothing but what is not in the database.
  grasplab-1:
    <<: *grasplab
    environment:
      # Inside the compose network: no TLS. For a database on another host use
      # ?sslmode=verify-full&sslrootcert=/path/to/ca.pem (docs/deploy.md).
      GRASPLAB_DATABASE_URL: postgres://grasplab:grasplab@postgres:5432/grasplab?sslmode=disable
      GRASPLAB_REPLICA_ID: grasplab-1
    volumes:
      - grasplab-1-data:/var/lib/grasplab

  grasplab-2:
    <<: *grasplab
    environment:
      GRASPLAB_DATABASE_URL: postgres://grasplab:grasplab@postgres:5432/grasplab?sslmode=disable
      GRASPLAB_REPLICA_ID: grasplab-2
    volumes:
      - grasplab-2-data:/var/lib/grasplab

  nginx:
    image: nginx:1.22
    restart: unless-stopped
    ports:
      - "8080:8080"
    volumes:
      - ./deploy/nginx.conf:/etc/nginx/nginx.conf:ro
    depends_on:
      - grasplab-1
      - grasplab-2

volumes:
  postgres-data:
  grasplab-1-data:
  grasplab-2-data:
