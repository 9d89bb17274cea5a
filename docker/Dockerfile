# tcrl image: builds the project portably (no -march=native) with the same scripts the
# README uses, then runs the in-process trainer by default. The Python package tcrl and its
# examples are in /opt/tcrl/python (on PYTHONPATH). compose.yaml beside this file runs one
# server and several env clients, C++ and Python, from it.
#   docker build -f docker/Dockerfile -t tcrl .
#   docker run --rm tcrl                                   # tcrl-train solves cart-pole in-process
#   docker run --rm tcrl tcrl-train --env pendulum --json  # any executable
FROM debian:bookworm-slim AS build
WORKDIR /src
COPY scripts/setup.sh scripts/setup.sh
RUN scripts/setup.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN rm -rf build && scripts/build.sh -DTCRL_NATIVE=OFF -DTCRL_BUILD_TESTS=OFF

FROM debian:bookworm-slim
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      libstdc++6 libzmq5 libspdlog1.10 zlib1g libprometheus-cpp-core1.0 \
      libzip4 libpugixml1v5 libmuparser2v5 libtomlplusplus3 python3 python3-zmq python3-msgpack python3-numpy python3-onnx \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/bin/ /usr/local/bin/
COPY --from=build /src/build/fmu/cooling_plant.fmu /src/envs/fmu/cooling_plant.toml \
     /src/build/fmu/zone_heat_pump.fmu /src/envs/fmu/zone_heat_pump.toml /src/envs/fmu/zone_weather.csv /opt/tcrl/fmu/
COPY --from=build /src/scripts/ /opt/tcrl/scripts/
COPY --from=build /src/clients/python/ /opt/tcrl/python/
ENV PYTHONPATH=/opt/tcrl/python
ENTRYPOINT []
CMD ["tcrl-train", "--env", "cartpole", "--algo", "tc-dqn", "--seed", "1", "--until-solved"]
