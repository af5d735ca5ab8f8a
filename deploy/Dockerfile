# pace-server image: Debian 12, multi-stage, runs as a non-root user. Build from the repository root:
#   docker build -f deploy/Dockerfile -t pace-server .
# NOT built on the development machines (no docker there); see deploy/README.md.
FROM debian:12 AS build
RUN apt-get update && apt-get install -y --no-install-recommends \
      build-essential cmake ninja-build git ca-certificates pkg-config \
      libeigen3-dev libspdlog-dev libcli11-dev nlohmann-json3-dev libcpp-httplib-dev libsqlite3-dev libhiredis-dev \
      libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc libtorch-dev \
      libopencv-dev libgtest-dev libgmock-dev libbenchmark-dev \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
 && cmake --build build --target pace-server pace-robot pace-supervisor pace-oracle -j"$(nproc)"

FROM debian:12
# Runtime libraries only; libopenblas0-openmp, the BLAS scripts/setup-deps.sh installs for the tests and benchmarks.
RUN apt-get update && apt-get install -y --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libtorch1.13 libopenblas0-openmp libspdlog1.10 libsqlite3-0 libhiredis0.14 \
      libopencv-imgcodecs406 libopencv-imgproc406 ca-certificates \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --home /var/lib/pace --create-home pace
COPY --from=build /src/build/bin/pace-server /src/build/bin/pace-robot /src/build/bin/pace-supervisor /src/build/bin/pace-oracle /usr/local/bin/
COPY models/weights/compact /opt/pace/model
USER pace
WORKDIR /var/lib/pace
EXPOSE 50051 9464
ENV PACE_MODEL_DIR=/opt/pace/model
ENTRYPOINT ["pace-server", "--listen", "0.0.0.0:50051", "--metrics-listen", "0.0.0.0:9464", \
            "--fleet-db", "/var/lib/pace/pace-fleet.db"]
