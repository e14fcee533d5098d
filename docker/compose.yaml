# densik-server and a one-shot load test against it.
#
#   docker compose -f docker/compose.yaml up --build --abort-on-container-exit --exit-code-from loadtest
#   docker compose -f docker/compose.yaml down
#
# The load test starts once the server's HEALTHCHECK (densik-cli health) reports SERVING, runs
# for LOAD_SECONDS (default 10) and exits non-zero on any failed call.
name: densik

x-image: &image
  image: densik:local
  build:
    context: ..
    dockerfile: docker/Dockerfile

services:
  densik:
    <<: *image
    # Published on the host's loopback only; drop "127.0.0.1:" to expose it further.
    ports:
      - "127.0.0.1:50051:50051"
      - "127.0.0.1:9464:9464"
    # Registered obstacle maps survive restarts and re-creations of the container in the named
    # volume (the image's /var/cache/densik/maps, owned by uid 10001, seeds its ownership).
    # Mutual TLS (docs/SECURITY.md): mount the certificates, add the server flags, and give the
    # health check and the load test the client flags (the key readable by uid 10001).
    volumes:
      - densik-maps:/var/cache/densik/maps
    #   - ./tls:/etc/densik/tls:ro
    # command: ["--log-level", "info",
    #           "--tls-cert", "/etc/densik/tls/server.pem", "--tls-key", "/etc/densik/tls/server.key",
    #           "--tls-client-ca", "/etc/densik/tls/ca.pem"]
    # More than the server's 10 s drain deadline, so that SIGTERM drains before SIGKILL.
    stop_grace_period: 15s
    healthcheck:
      test: ["CMD", "densik-cli", "--server", "127.0.0.1:50051", "--timeout", "2", "health"]
      # With TLS: ["CMD", "densik-cli", "--server", "127.0.0.1:50051", "--timeout", "2",
      #            "--tls-ca", "/etc/densik/tls/ca.pem", "--tls-cert", "/etc/densik/tls/client.pem",
      #            "--tls-key", "/etc/densik/tls/client.key", "health"]
      interval: 2s
      timeout: 3s
      retries: 3
      start_period: 5s
    restart: unless-stopped

  loadtest:
    <<: *image
    depends_on:
      densik:
        condition: service_healthy
    restart: "no"
    entrypoint: ["densik-loadtest"]
    command:
      - --server=densik:50051
      - --method=solve
      - --concurrency=4
      - --duration=${LOAD_SECONDS:-10}
      - --time-limit=60
      - --max-requests=5000000
      - --circles=12
      - --compare-ping
      - --quiet
      # With TLS (and the same volume as the server): the server's certificate must name
      # "densik", or add --tls-server-name with a name it has.
      # - --tls-ca=/etc/densik/tls/ca.pem
      # - --tls-cert=/etc/densik/tls/client.pem
      # - --tls-key=/etc/densik/tls/client.key

volumes:
  densik-maps:
