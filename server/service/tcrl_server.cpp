// tcrl-server: the online learning daemon. Environment processes connect over ZeroMQ
// (DEALER or REQ to this ROUTER), stream observations and rewards, and get actions back
// while one agent per session learns. proto/PROTOCOL.md is the wire spec.
#include <malloc.h>

#include <csignal>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "proto/fields.h"
#include "service/log_format.h"
#include "service/learner.h"
#include "service/server.h"

namespace {

std::atomic<bool> g_stop{false};
std::atomic<bool> g_reload_keys{false};

void on_signal(int) { g_stop.store(true); }
void on_hangup(int) { g_reload_keys.store(true); }

// A large request (a batch act, an observe of many transitions) is decoded into many small
// allocations and freed at once. With glibc's defaults the heap shrinks back after each and
// grows again on the next, page-faulting every time: a 790 KB act took 14 ms instead of
// 3 ms (bench/RESULTS.md, "One connection's flood"). Keep that much freed memory for reuse.
void keep_freed_memory_for_requests() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // allocations below 32 MiB come from the heap
  mallopt(M_TRIM_THRESHOLD, 64 << 20);  // and up to 64 MiB freed at its top stays
}

}  // namespace

int main(int argc, char** argv) {
  using namespace tcrl::service;
  CLI::App app{"tcrl-server: learns TC-DQN, DQN, TC-DDPG or DDPG agents online, one per session,\n"
               "for environment processes that connect over ZeroMQ (see proto/PROTOCOL.md).",
               "tcrl-server"};
  ServerOptions options;
  std::string learner = "async";
  std::string log_level = "info";
  std::string log_format = "text";
  app.add_option("--endpoint", options.endpoint, "ZeroMQ endpoint to bind (tcp://127.0.0.1:* picks a free port)")
      ->capture_default_str();
  app.add_option("--state-dir", options.state_dir,
                 "directory for session checkpoints: restored at start, written by save, every --checkpoint-every seconds and at SIGINT/SIGTERM (the last two of each session are kept)");
  app.add_option("--checkpoint-every", options.checkpoint_every_seconds,
                 "with --state-dir: seconds between checkpoints of every session that learned anything since its "
                 "last one, so a crash loses at most this much; 0 = only at save and shutdown")
      ->check(CLI::Range(0.0, 1e9))->capture_default_str();
  auto* curve_key = app.add_option("--curve-secret-key", options.curve_secret_key_file,
                 "the server's CurveZMQ certificate, NAME.key_secret (tcrl-keygen DIR NAME makes one): encrypts "
                 "every connection and admits only the clients in --authorized-keys; each session then belongs to "
                 "the key that created it")
      ->check(CLI::ExistingFile);
  auto* authorized = app.add_option("--authorized-keys", options.authorized_keys_dir,
                 "with --curve-secret-key: directory of the clients' public certificates (NAME.key); re-read at "
                 "SIGHUP. Keys listed by NAME or Z85 key in STATE_DIR/admin-keys see every session")
      ->check(CLI::ExistingDirectory);
  curve_key->needs(authorized);
  authorized->needs(curve_key);
  app.add_option("--metrics-endpoint", options.metrics_endpoint,
                 "HOST:PORT to serve Prometheus metrics at /metrics (requests, sessions, each session's "
                 "learning, memory); port 0 picks a free one, printed at start");
  app.add_option("--metrics-token-file", options.metrics_token_file,
                 "with --metrics-endpoint: a file whose first line is a secret token; /metrics then answers only "
                 "requests with `Authorization: Bearer TOKEN` (Prometheus: authorization: {credentials_file: ...})")
      ->check(CLI::ExistingFile);
  app.add_option("--metrics-sessions", options.metrics_per_session,
                 "with --metrics-endpoint: each session's series, labelled with its id, algorithm and name; false: "
                 "the server's totals only (the endpoint then names no session)")
      ->capture_default_str();
  app.add_option("--max-sessions", options.max_sessions, "sessions held at once")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--max-message-bytes", options.max_message_bytes,
                 "largest request accepted (ZMQ_MAXMSGSIZE and the decoder)")
      ->check(CLI::Range(256, 1 << 30))->capture_default_str();
  app.add_option("--max-reply-bytes", options.max_reply_bytes,
                 "largest reply sent; a request whose reply would be larger is refused with limit")
      ->check(CLI::Range(256, 1 << 30))->capture_default_str();
  app.add_option("--max-unread-replies", options.max_unread_replies,
                 "per connection: replies queued while it does not read them (ZMQ_SNDHWM; later ones are dropped), "
                 "and requests waiting for their turn (later ones are refused with limit)")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--max-actors-per-session", options.max_actors_per_session,
                 "actor streams per session, and requests that may wait for one session's learner")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--actor-idle-seconds", options.actor_idle_seconds,
                 "an actor stream that sent no step for this long is dropped when a new stream needs room "
                 "(its next step starts an episode); raise it above the plant's slowest control period")
      ->check(CLI::Range(0.001, 1e9))->capture_default_str();
  app.add_option("--max-batch", options.max_batch, "observations in one act request, transitions in one observe")
      ->check(CLI::Range(1, 1 << 20))->capture_default_str();
  app.add_option("--max-session-mb", options.max_session_mb,
                 "memory one session may take (nets, replay buffer, actor and act streams; estimated before "
                 "building them)")
      ->check(CLI::Range(1, 1 << 24))->capture_default_str();
  app.add_option("--max-total-mb", options.max_total_mb, "memory all sessions together may take")
      ->check(CLI::Range(1, 1 << 24))->capture_default_str();
  app.add_option("--learner", learner, "async: a learner thread trains while the network thread answers; "
                                       "sync: training inline on the network thread, exactly repeatable")
      ->check(CLI::IsMember({"async", "sync"}))->capture_default_str();
  options.learner_threads = tcrl::service::Learner::default_threads();
  app.add_option("--learner-threads", options.learner_threads,
                 "async: threads that train sessions in parallel, each session on one thread at a time (default: "
                 "the cores less one for the network thread, at least 1); more threads than busy sessions idle")
      ->check(CLI::Range(1, 1024))->capture_default_str();
  app.add_option("--long-step-threads", options.long_step_threads,
                 "async: threads that train the sessions whose one gradient step takes over 5 ms (wide nets, big "
                 "batches), one step a turn at a lower CPU priority, so they never hold up the other sessions' "
                 "learning (default 0: half of --learner-threads, at least 1)")
      ->check(CLI::Range(0, 1024))->capture_default_str();
  app.add_option("--max-learner-lag", options.max_learner_lag,
                 "async: transitions a session's learner queue holds; a step or observe beyond it is answered "
                 "when the learner has taken one, so the update-to-data ratio holds and the policy stays fresh")
      ->check(CLI::Range(1, 1 << 24))->capture_default_str();
  app.add_option("--log-level", log_level, "log level")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))->capture_default_str();
  app.add_option("--log-format", log_format,
                 "text, or json: one {\"time\", \"level\", \"logger\", \"message\"} object per line, for log shippers")
      ->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  app.set_config("--config", "",
                 "read flags from this file (TOML or INI: one `name = value` per line, the flag names without "
                 "--, e.g. max-sessions = 16); flags on the command line win");
  app.allow_config_extras(CLI::config_extras_mode::error);  // a misspelt setting must not pass unnoticed
  app.set_version_flag("--version", std::string("tcrl-server ") + TCRL_VERSION + " (protocol " +
                                         std::to_string(tcrl::proto::kProtocolVersion) + ")");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "tcrl-server: " << e.what() << " (see --help)\n";
    return 2;
  }
  options.sync_learner = learner == "sync";
  keep_freed_memory_for_requests();
  spdlog::set_default_logger(spdlog::stderr_color_mt("tcrl-server"));
  spdlog::set_level(spdlog::level::from_str(log_level));
  use_log_format(log_format);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGHUP, on_hangup);
  try {
    Server server(options);
    std::cout << "tcrl-server listening on " << server.endpoint() << std::endl;
    if (!options.metrics_endpoint.empty()) std::cout << "tcrl-server metrics on " << server.metrics_url() << std::endl;
    spdlog::info("listening on {} ({} learner{}, {} sessions to restore)", server.endpoint(), learner,
                 options.sync_learner ? "" : " with " + std::to_string(options.learner_threads) + " threads",
                 server.to_restore());
    if (server.client_keys() != nullptr) {
      spdlog::info("CURVE on: server key {}, {} client keys authorized in {} (SIGHUP re-reads them)",
                   server.public_key(), server.client_keys()->size(), options.authorized_keys_dir);
    }
    const bool saved = server.run(g_stop, &g_reload_keys);
    spdlog::info("stopped");
    if (!saved) return 1;
  } catch (const zmq::error_t& e) {
    std::cerr << "tcrl-server: cannot serve on " << options.endpoint << ": " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "tcrl-server: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
