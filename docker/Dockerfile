# tcrl image: builds the project portably (no -march=native) with the same scripts the
# README uses, then runs the in-process trainer by default. compose.yaml beside this file
# runs one server and several env clients from it.
#   docker build -f docker/Dockerfile -t tcrl .
#   docker run --rm tcrl                                   # the demo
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
      libstdc++6 libzmq5 libspdlog1.10 zlib1g python3 \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/bin/ /usr/local/bin/
COPY --from=build /src/scripts/ /opt/tcrl/scripts/
ENTRYPOINT []
CMD ["tcrl-train", "--env", "cartpole", "--algo", "tc-dqn", "--seed", "1", "--until-solved"]
