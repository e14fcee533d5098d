# densik-server image: build with `docker build -f docker/Dockerfile .` from the repository root.
#
#   builder: Debian 12 with the -dev packages; builds densik-server, densik-cli and
#            densik-loadtest (no tests, no benchmarks), then starts densik-server once with
#            --cache-dir so that the density cache of paper-17 is built here, not at every start.
#   runtime: Debian 12 with only the shared libraries the binaries link, the binaries, the cache,
#            a non-root user. A container loads the cache and reports SERVING in well under a
#            second.
#
# Ports: 50051 gRPC (densik.v1.InverseKinematics, grpc.health.v1, reflection), 9464 Prometheus
# /metrics. Both listen on all interfaces inside the container.

ARG DEBIAN_IMAGE=debian:bookworm

# ---- builder ---------------------------------------------------------------------------------
FROM ${DEBIAN_IMAGE} AS builder
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      g++ cmake ninja-build pkg-config \
      libyaml-cpp-dev libpng-dev \
      libeigen3-dev libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc \
      libspdlog-dev libfmt-dev libcli11-dev nlohmann-json3-dev libssl-dev prometheus-cpp-dev \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /src
COPY . .
# One job per core of the building machine; BUILD_JOBS=1 on a small shared one.
ARG BUILD_JOBS=
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DDENSIK_BUILD_TESTS=OFF -DDENSIK_BUILD_BENCHMARKS=OFF -DDENSIK_BUILD_SERVER=ON \
 && cmake --build /build ${BUILD_JOBS:+-j ${BUILD_JOBS}} \
      --target densik-server densik-cli densik-loadtest \
 && install -d /out/bin \
 && install -s /build/server/densik-server /build/client/densik-cli \
      /build/client/densik-loadtest /out/bin/

# The density cache: densik-server has no "build the cache and exit" flag, so it is started
# once with the cache folder, asked for health until SERVING (bounded: 300 checks, 1 s apart at
# most) and sent SIGTERM. It writes the cache just after turning SERVING, before it starts
# waiting for signals (SIGTERM stays pending until then), so the file is complete once the
# server has exited; the step fails when it is not there. The map store's folder (maps/) is
# made here so that the image holds it owned by the server's user: a volume mounted on it
# (docker/README.md) starts with that owner.
RUN set -e; \
    mkdir -p /out/cache/maps; \
    /out/bin/densik-server --listen 127.0.0.1:50051 --metrics 127.0.0.1:0 --cache-dir /out/cache & \
    server=$!; \
    for i in $(seq 1 300); do \
      if /out/bin/densik-cli --server 127.0.0.1:50051 --timeout 1 health > /dev/null 2>&1; then \
        break; \
      fi; \
      kill -0 "$server" || exit 1; \
      sleep 1; \
    done; \
    /out/bin/densik-cli --server 127.0.0.1:50051 health; \
    kill -TERM "$server"; wait "$server"; \
    ls -l /out/cache; ls /out/cache/*.densities > /dev/null

# ---- runtime ---------------------------------------------------------------------------------
FROM ${DEBIAN_IMAGE} AS runtime
# The shared libraries of the three binaries (ldd), nothing else: libgrpc++1.51 brings libgrpc29,
# abseil, c-ares and re2; libprometheus-cpp-pull1.0 brings civetweb and zlib; libyaml-cpp0.7
# reads manipulator files (--manipulator-file).
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libspdlog1.10 libfmt9 libprometheus-cpp-core1.0 \
      libprometheus-cpp-pull1.0 libssl3 libpng16-16 libyaml-cpp0.7 \
 && apt-get clean \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin \
 && groupadd --system --gid 10001 densik \
 && useradd --system --uid 10001 --gid densik --no-create-home --home-dir /nonexistent \
      --shell /usr/sbin/nologin densik

COPY --from=builder /out/bin/ /usr/local/bin/
COPY --from=builder --chown=densik:densik /out/cache/ /var/cache/densik/

USER densik:densik
EXPOSE 50051 9464
# The health service is SERVING only once the densities are resident. densik-cli exits 0 only
# when SERVING.
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["densik-cli", "--server", "127.0.0.1:50051", "--timeout", "2", "health"]
# SIGTERM drains in-flight calls for up to --drain-seconds (default 10 s): give `docker stop`
# more than that (docker stop -t 15; Kubernetes: terminationGracePeriodSeconds).
STOPSIGNAL SIGTERM
ENTRYPOINT ["densik-server", "--listen", "0.0.0.0:50051", "--metrics", "0.0.0.0:9464", \
            "--cache-dir", "/var/cache/densik"]
CMD ["--log-level", "info"]
