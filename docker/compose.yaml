# One tcrl-server and several env clients on a private network.
#   docker compose -f docker/compose.yaml up --build
# The server keeps its checkpoints in the tcrl-state volume. pendulum-session creates a
# TC-DDPG session and leaves its id in the shared volume; pendulum-a and pendulum-b then
# feed that one session as two actor streams. python-cartpole trains a pure-Python
# cart-pole through the tcrl Python package. prometheus scrapes the server's /metrics and
# grafana shows them on the tcrl dashboard (docker/grafana/dashboards/tcrl.json) at
# http://localhost:3000 (Prometheus itself at http://localhost:9090).
# Connections use CURVE: the keys service makes the server's pair and one client pair
# ("plant") in the tcrl-keys volume once; the server admits the keys in /keys/authorized.
# On real machines each simulator host makes its own pair (README: "Simulators on other
# machines").
x-client-keys: &client-keys
  volumes: ["tcrl-keys:/keys:ro", "tcrl-shared:/shared"]
  environment:
    TCRL_SERVER_KEY: /keys/server/server.key
    TCRL_CLIENT_KEY: /keys/plant/plant.key_secret

services:
  keys:
    build: { context: .., dockerfile: docker/Dockerfile }
    image: tcrl
    volumes: ["tcrl-keys:/keys"]
    entrypoint: ["sh", "-c", "test -f /keys/server/server.key_secret || { tcrl-keygen /keys/server server && tcrl-keygen /keys/plant plant && mkdir -p /keys/authorized && cp /keys/plant/plant.key /keys/authorized/; }"]

  server:
    image: tcrl
    depends_on:
      keys: { condition: service_completed_successfully }
    command: ["tcrl-server", "--endpoint", "tcp://0.0.0.0:5555", "--state-dir", "/state", "--log-level", "info",
              "--curve-secret-key", "/keys/server/server.key_secret", "--authorized-keys", "/keys/authorized",
              "--metrics-endpoint", "0.0.0.0:9464"]
    volumes: ["tcrl-state:/state", "tcrl-keys:/keys:ro"]
    stop_signal: SIGTERM
    stop_grace_period: 30s

  cartpole:
    <<: *client-keys
    image: tcrl
    depends_on: [server]
    command: ["tcrl-cartpole", "--endpoint", "tcp://server:5555", "--algo", "tc-dqn", "--seed", "1",
              "--until-solved", "--json", "--retries", "100",
              "--server-key", "/keys/server/server.key", "--client-key", "/keys/plant/plant.key_secret"]

  python-cartpole:
    <<: *client-keys
    image: tcrl
    depends_on: [server]
    command: ["python3", "/opt/tcrl/python/examples/cartpole.py", "--endpoint", "tcp://server:5555", "--seed", "1"]

  pendulum-session:
    <<: *client-keys
    image: tcrl
    depends_on: [server]
    entrypoint: ["sh", "-c", "tcrl-pendulum --endpoint tcp://server:5555 --server-key $$TCRL_SERVER_KEY --client-key $$TCRL_CLIENT_KEY --algo tc-ddpg --seed 2 --create-only --retries 100 > /shared/pendulum.session"]

  pendulum-a:
    <<: *client-keys
    image: tcrl
    depends_on:
      pendulum-session: { condition: service_completed_successfully }
    entrypoint: ["sh", "-c", "exec tcrl-pendulum --endpoint tcp://server:5555 --server-key $$TCRL_SERVER_KEY --client-key $$TCRL_CLIENT_KEY --session $$(cat /shared/pendulum.session) --actor a --seed 2 --steps 20000 --json --retries 100"]

  pendulum-b:
    <<: *client-keys
    image: tcrl
    depends_on:
      pendulum-session: { condition: service_completed_successfully }
    entrypoint: ["sh", "-c", "exec tcrl-pendulum --endpoint tcp://server:5555 --server-key $$TCRL_SERVER_KEY --client-key $$TCRL_CLIENT_KEY --session $$(cat /shared/pendulum.session) --actor b --seed 3 --steps 20000 --json --retries 100"]

  prometheus:
    image: prom/prometheus:v2.42.0
    depends_on: [server]
    command: ["--config.file=/etc/prometheus/prometheus.yml", "--storage.tsdb.path=/prometheus"]
    volumes: ["./prometheus.yml:/etc/prometheus/prometheus.yml:ro", "prometheus-data:/prometheus"]
    ports: ["127.0.0.1:9090:9090"]

  grafana:
    image: grafana/grafana:9.5.2
    depends_on: [prometheus]
    environment:
      GF_AUTH_ANONYMOUS_ENABLED: "true"
      GF_AUTH_ANONYMOUS_ORG_ROLE: Viewer
      GF_DASHBOARDS_DEFAULT_HOME_DASHBOARD_PATH: /var/lib/grafana/dashboards/tcrl.json
    volumes: ["./grafana/provisioning:/etc/grafana/provisioning:ro", "./grafana/dashboards:/var/lib/grafana/dashboards:ro"]
    ports: ["127.0.0.1:3000:3000"]

volumes:
  prometheus-data:
  tcrl-state:
  tcrl-shared:
  tcrl-keys:
