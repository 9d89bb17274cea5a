// tcrl-server: the online learning daemon. Environment processes connect over ZeroMQ
// (DEALER or REQ to this ROUTER), stream observations and rewards, and get actions back
// while one agent per session learns. proto/PROTOCOL.md is the wire spec.
#include <csignal>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "service/checkpoint.h"
#include "service/learner.h"
#include "service/router_loop.h"

namespace {

std::atomic<bool> g_stop{false};

void on_signal(int) { g_stop.store(true); }

}  // namespace

int main(int argc, char** argv) {
  using namespace tcrl::service;
  CLI::App app{"tcrl-server: learns TC-DQN, DQN, TC-DDPG or DDPG agents online, one per session,\n"
               "for environment processes that connect over ZeroMQ (see proto/PROTOCOL.md).",
               "tcrl-server"};
  ServerOptions options;
  std::string learner = "async";
  std::string log_level = "info";
  app.add_option("--endpoint", options.endpoint, "ZeroMQ endpoint to bind (tcp://127.0.0.1:* picks a free port)")
      ->capture_default_str();
  app.add_option("--state-dir", options.state_dir,
                 "directory for session checkpoints: restored at start, written by save and at SIGINT/SIGTERM");
  app.add_option("--max-sessions", options.max_sessions, "sessions held at once")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--max-message-bytes", options.max_message_bytes,
                 "largest request accepted (ZMQ_MAXMSGSIZE and the decoder)")
      ->check(CLI::Range(256, 1 << 30))->capture_default_str();
  app.add_option("--max-actors-per-session", options.max_actors_per_session, "actor streams per session")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--max-batch", options.max_batch, "observations in one act request, transitions in one observe")
      ->check(CLI::Range(1, 1 << 20))->capture_default_str();
  app.add_option("--max-session-mb", options.max_session_mb,
                 "memory one session may take (nets and replay buffer, estimated before building it)")
      ->check(CLI::Range(1, 1 << 24))->capture_default_str();
  app.add_option("--max-total-mb", options.max_total_mb, "memory all sessions together may take")
      ->check(CLI::Range(1, 1 << 24))->capture_default_str();
  app.add_option("--learner", learner, "async: a learner thread trains while the network thread answers; "
                                       "sync: training inline, exactly repeatable")
      ->check(CLI::IsMember({"async", "sync"}))->capture_default_str();
  app.add_option("--max-learner-lag", options.max_learner_lag,
                 "async: transitions a session may queue for the learner before step replies wait, so the "
                 "update-to-data ratio holds and the policy stays fresh")
      ->check(CLI::Range(1, 1 << 24))->capture_default_str();
  app.add_option("--log-level", log_level, "log level")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))->capture_default_str();
  app.set_version_flag("--version", "tcrl-server " TCRL_VERSION " (protocol 1)");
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
  spdlog::set_default_logger(spdlog::stderr_color_mt("tcrl-server"));
  spdlog::set_level(spdlog::level::from_str(log_level));

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    zmq::context_t context(1);
    SessionRegistry registry(options.max_sessions);
    if (!options.state_dir.empty()) restore_sessions(options.state_dir, registry);
    std::unique_ptr<Learner> learner_thread;
    if (!options.sync_learner) learner_thread = std::make_unique<Learner>(registry);
    RequestHandler handler(options, registry, learner_thread.get());
    RouterLoop loop(context, options, handler);
    std::cout << "tcrl-server listening on " << loop.endpoint() << std::endl;
    spdlog::info("listening on {} ({} learner)", loop.endpoint(), learner);
    loop.run(g_stop);
    learner_thread.reset();  // joins: nothing trains while sessions are saved
    if (!options.state_dir.empty()) {
      for (const auto& session : registry.snapshot()) {
        try {
          write_checkpoint(options.state_dir, *session);
        } catch (const std::exception& e) {
          spdlog::error("cannot save session {}: {}", session->info().id, e.what());
        }
      }
    }
    spdlog::info("stopped: {} sessions{}", registry.snapshot().size(),
                 options.state_dir.empty() ? "" : " saved to " + options.state_dir);
  } catch (const zmq::error_t& e) {
    std::cerr << "tcrl-server: cannot serve on " << options.endpoint << ": " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "tcrl-server: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
