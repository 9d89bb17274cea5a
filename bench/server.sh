# Sourced by the bench suites: start_server [FLAGS...] starts build/bin/tcrl-server on a
# free loopback port, sets $endpoint and $server_pid; stop_server stops it with SIGTERM.
start_server() {
  coproc SERVER { exec build/bin/tcrl-server --endpoint 'tcp://127.0.0.1:*' --log-level warn "$@"; }
  server_pid=$SERVER_PID
  read -r line <&"${SERVER[0]}"
  endpoint=${line##* }
}
stop_server() { kill -TERM "$server_pid"; wait "$server_pid" 2>/dev/null || true; }
