# Loads the dashboards in /var/lib/grafana/dashboards (docker/grafana/dashboards).
apiVersion: 1
providers:
  - name: tcrl
    folder: tcrl
    type: file
    options:
      path: /var/lib/grafana/dashboards
