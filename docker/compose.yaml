# One tcrl-server and several env clients on a private network.
#   docker compose -f docker/compose.yaml up --build
# The server keeps its checkpoints in the tcrl-state volume. pendulum-session creates a
# TC-DDPG session and leaves its id in the shared volume; pendulum-a and pendulum-b then
# feed that one session as two actor streams. python-cartpole trains a pure-Python
# cart-pole through the tcrl Python package.
services:
  server:
    build: { context: .., dockerfile: docker/Dockerfile }
    image: tcrl
    command: ["tcrl-server", "--endpoint", "tcp://0.0.0.0:5555", "--state-dir", "/state", "--log-level", "info"]
    volumes: ["tcrl-state:/state"]
    stop_signal: SIGTERM
    stop_grace_period: 30s

  cartpole:
    image: tcrl
    depends_on: [server]
    command: ["tcrl-cartpole", "--endpoint", "tcp://server:5555", "--algo", "tc-dqn", "--seed", "1",
              "--until-solved", "--json", "--retries", "100"]

  python-cartpole:
    image: tcrl
    depends_on: [server]
    command: ["python3", "/opt/tcrl/python/examples/cartpole.py", "--endpoint", "tcp://server:5555", "--seed", "1"]

  pendulum-session:
    image: tcrl
    depends_on: [server]
    volumes: ["tcrl-shared:/shared"]
    entrypoint: ["sh", "-c", "tcrl-pendulum --endpoint tcp://server:5555 --algo tc-ddpg --seed 2 --create-only --retries 100 > /shared/pendulum.session"]

  pendulum-a:
    image: tcrl
    depends_on:
      pendulum-session: { condition: service_completed_successfully }
    volumes: ["tcrl-shared:/shared"]
    entrypoint: ["sh", "-c", "exec tcrl-pendulum --endpoint tcp://server:5555 --session $$(cat /shared/pendulum.session) --actor a --seed 2 --steps 20000 --json --retries 100"]

  pendulum-b:
    image: tcrl
    depends_on:
      pendulum-session: { condition: service_completed_successfully }
    volumes: ["tcrl-shared:/shared"]
    entrypoint: ["sh", "-c", "exec tcrl-pendulum --endpoint tcp://server:5555 --session $$(cat /shared/pendulum.session) --actor b --seed 3 --steps 20000 --json --retries 100"]

volumes:
  tcrl-state:
  tcrl-shared:
