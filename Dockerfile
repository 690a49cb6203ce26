# The ASR server: `docker build -t asr-server . && docker run -p 8080:8080 -v asr-data:/var/lib/asr asr-server`
# BASE is an exact Debian 12 point release (make docker-check builds it from a local base).
ARG BASE=debian:12.8-slim
# The npm registry the viewer's pinned packages come from (a mirror or proxy behind a firewall:
# --build-arg NPM_REGISTRY=https://npm.example/), and the PEM text of CA certificates npm should
# trust besides the system's (a TLS-inspecting proxy: --build-arg NPM_CA="$(cat proxy-ca.crt)").
ARG NPM_REGISTRY=https://registry.npmjs.org/
ARG NPM_CA=

FROM ${BASE} AS build
ARG NPM_REGISTRY
ARG NPM_CA
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends \
      cmake ninja-build g++ libeigen3-dev libboost-dev nlohmann-json3-dev libsqlite3-dev \
      libyaml-cpp-dev libpugixml-dev libcli11-dev libssl-dev libpq-dev \
      nodejs npm ca-certificates \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# The viewer's pinned three.js from npm (package-lock.json), first and alone: this layer is built
# once and taken from the build cache until the lock file changes (not on every source change).
COPY clients/web/package.json clients/web/package-lock.json clients/web/
RUN cd clients/web \
    && if [ -n "${NPM_CA}" ]; then printf '%s\n' "${NPM_CA}" > /tmp/npm-ca.pem; export NODE_EXTRA_CA_CERTS=/tmp/npm-ca.pem; fi \
    && npm ci --omit=dev --no-audit --no-fund --loglevel=error --registry "${NPM_REGISTRY}" \
    && rm -f /tmp/npm-ca.pem
COPY CMakeLists.txt ./
COPY engine engine
COPY storage storage
COPY codec codec
COPY robot_adapters robot_adapters
COPY server server
COPY api_spec api_spec
COPY bench bench
COPY tests/support tests/support
# The viewer (/ui) itself.
COPY clients/web clients/web
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DASR_BUILD_TESTS=OFF \
    && cmake --build build --target asr-server web_assets

FROM ${BASE}
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends libsqlite3-0 libpq5 libyaml-cpp0.7 libpugixml1v5 libssl3 \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --home-dir /var/lib/asr --shell /usr/sbin/nologin asr \
    && mkdir -p /var/lib/asr && chown asr:asr /var/lib/asr
COPY --from=build /src/build/bin/asr-server /usr/local/bin/asr-server
COPY --from=build /src/build/bin/web /usr/local/share/asr-server/web
# The demo data (data/asr-ros is BSD; data/asr-ros-objects is GPL and licensed separately).
COPY data /usr/share/asr/data
USER asr
WORKDIR /var/lib/asr
ENV ASR_DB=/var/lib/asr/asr.sqlite \
    ASR_PORT=8080 \
    ASR_SEED=/usr/share/asr/data/demo-data.txt
VOLUME /var/lib/asr
EXPOSE 8080
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 CMD ["asr-server", "healthcheck"]
ENTRYPOINT ["asr-server"]
# The demo data is seeded on the first start (an empty database); `docker run IMAGE import …`
# and the other subcommands work as well.
CMD ["serve", "--host", "0.0.0.0"]
