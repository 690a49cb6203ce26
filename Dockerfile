# A first, working image: builds the server and serves the bundled demo data.
FROM debian:12-slim AS build
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends \
      cmake ninja-build g++ libeigen3-dev libboost-dev nlohmann-json3-dev libsqlite3-dev catch2 \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DASR_BUILD_TESTS=OFF \
    && cmake --build build --target asr-server

FROM debian:12-slim
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends libsqlite3-0 \
    && rm -rf /var/lib/apt/lists/* && useradd --system --home /var/lib/asr asr \
    && mkdir -p /var/lib/asr && chown asr /var/lib/asr
COPY --from=build /src/build/bin/asr-server /usr/local/bin/asr-server
COPY --from=build /src/data /usr/share/asr/data
COPY --from=build /src/scripts/run-demo.sh /usr/share/asr/run-demo.sh
USER asr
WORKDIR /usr/share/asr
ENV ASR_DB=/var/lib/asr/asr.sqlite
EXPOSE 8080
# The demo importer runs once, when the database volume is empty.
CMD ["bash", "/usr/share/asr/run-demo.sh", "/usr/local/bin/asr-server", "/var/lib/asr/asr.sqlite", "0.0.0.0", "8080"]
