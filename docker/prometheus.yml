# Prometheus scraping tcrl-server's /metrics (compose.yaml: the server's --metrics-endpoint
# 0.0.0.0:9464 on the compose network).
global:
  scrape_interval: 5s
  evaluation_interval: 5s
scrape_configs:
  - job_name: tcrl
    static_configs:
      - targets: ["server:9464"]
