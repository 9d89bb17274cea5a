// What tcrl-server is told on its command line.
#pragma once

#include <cstddef>
#include <string>

namespace tcrl::service {

struct ServerOptions {
  std::string endpoint = "tcp://127.0.0.1:5555";
  std::size_t max_message_bytes = 1 << 20;  // decoder refuses more; ZMQ_MAXMSGSIZE drops past 2x
  std::size_t max_reply_bytes = 4 << 20;    // a larger reply is refused with limit
  int max_unread_replies = 64;              // per connection (ZMQ_SNDHWM); more are dropped
  std::size_t max_sessions = 64;
  std::size_t max_actors_per_session = 256;
  double actor_idle_seconds = 3600;         // an actor stream without a step for this long is dropped
  std::size_t max_batch = 4096;             // observations in one act request
  std::size_t max_session_mb = 2048;        // memory one session may take (nets, replay)
  std::size_t max_total_mb = 16384;         // memory all sessions together may take
  bool sync_learner = false;                // train inline, exactly repeatable
  int learner_threads = 1;                  // async: threads that train sessions in parallel
  int long_step_threads = 0;                // async: threads for sessions whose steps are long; 0 = half the above
  std::size_t max_learner_lag = 64;         // async: transitions a session's learner queue holds; steps beyond wait
  std::string state_dir;                    // checkpoints; empty = sessions live in memory only
  double checkpoint_every_seconds = 300;    // with a state dir: changed sessions are checkpointed this often; 0 = never
  // CURVE: both set, or neither (plaintext, every client may reach every session).
  std::string curve_secret_key_file;        // the server's NAME.key_secret
  std::string authorized_keys_dir;          // the clients' NAME.key certificates
  std::string metrics_endpoint;             // HOST:PORT serving Prometheus /metrics; empty = none
  std::string metrics_token_file;           // a file whose first line is the bearer token /metrics wants; empty = none
  bool metrics_per_session = true;          // each session's series (labels session, algo, name); off: totals only
};

}  // namespace tcrl::service
