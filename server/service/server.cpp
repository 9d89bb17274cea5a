#include "service/server.h"

#include <filesystem>
#include <fstream>

#include <spdlog/spdlog.h>

#include "service/checkpoint.h"

namespace tcrl::service {
namespace {

proto::CurveCertificate server_certificate(const ServerOptions& options) {
  if (options.curve_secret_key_file.empty() != options.authorized_keys_dir.empty()) {
    throw std::runtime_error("CURVE needs both --curve-secret-key and --authorized-keys");
  }
  if (options.curve_secret_key_file.empty()) return {};
  return proto::read_certificate(options.curve_secret_key_file, true);
}

// The bearer token in path's first line; none without a path. Throws std::runtime_error
// when the file is not a small regular file, or its first line is empty.
std::string metrics_token(const std::string& path) {
  if (path.empty()) return {};
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error) || std::filesystem::file_size(path, error) > 4096) {
    throw std::runtime_error("--metrics-token-file " + path + " must be a regular file of at most 4 KiB");
  }
  std::ifstream in(path);
  std::string token;
  std::getline(in, token);
  while (!token.empty() && (token.back() == '\r' || token.back() == ' ' || token.back() == '\t')) token.pop_back();
  if (token.empty()) throw std::runtime_error("--metrics-token-file " + path + ": its first line (the token) is empty");
  return token;
}

std::unique_ptr<ClientKeys> load_client_keys(const ServerOptions& options) {
  if (options.authorized_keys_dir.empty()) return nullptr;
  const std::filesystem::path admins =
      options.state_dir.empty() ? std::filesystem::path() : std::filesystem::path(options.state_dir) / "admin-keys";
  return std::make_unique<ClientKeys>(options.authorized_keys_dir, admins);
}

}  // namespace

Server::Server(ServerOptions options)
    : options_(std::move(options)),
      certificate_(server_certificate(options_)),
      keys_(load_client_keys(options_)),
      zap_(keys_ ? std::make_unique<ZapAuthenticator>(context_, *keys_) : nullptr),
      registry_(options_, [this] { mailbox_.wake(); }),
      metrics_(options_.metrics_endpoint.empty()
                   ? nullptr
                   : std::make_unique<Metrics>(options_.metrics_endpoint, registry_, options_.metrics_per_session,
                                               metrics_token(options_.metrics_token_file))),
      learner_(options_.sync_learner
                   ? nullptr
                   : std::make_unique<Learner>(registry_, options_.learner_threads,
                                               options_.long_step_threads > 0
                                                   ? options_.long_step_threads
                                                   : Learner::default_long_step_threads(options_.learner_threads))),
      writer_(options_.state_dir.empty()
                  ? nullptr
                  : std::make_unique<CheckpointWriter>(
                        options_.state_dir, registry_, mailbox_,
                        [this] {
                          if (learner_) learner_->notify();
                        },
                        options_.checkpoint_every_seconds)),
      handler_(options_, registry_, learner_.get(), writer_.get(), mailbox_, keys_.get(), metrics_.get()),
      loop_(context_, options_, handler_, mailbox_, certificate_.secret_key, metrics_.get()),
      restorer_(options_.state_dir.empty() ? nullptr : std::make_unique<Restorer>(options_.state_dir, registry_)) {
  if (!keys_ && reachable_from_other_hosts(endpoint())) {
    spdlog::warn("{} is reachable from other machines without CURVE: anyone who reaches it can create, read and close "
                 "every session. Give --curve-secret-key and --authorized-keys (tcrl-keygen makes the keys)",
                 endpoint());
  }
}

std::size_t Server::restored() { return restorer_ ? restorer_->wait() : 0; }

std::size_t Server::to_restore() const { return restorer_ ? restorer_->to_restore() : 0; }

bool Server::pay_offline_steps(const std::atomic<bool>& stop) {
  if (!options_.sync_learner) return false;
  const auto deadline = std::chrono::steady_clock::now() + kOfflineSlice;
  bool more = false;
  for (const auto& session : registry_.snapshot()) {
    if (!session->owes_offline_steps()) continue;
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0 || stop) return true;
    session->learn_pending(left, stop);
    more = more || session->owes_offline_steps();
  }
  return more;
}

bool Server::run(const std::atomic<bool>& stop, std::atomic<bool>* reload_keys) {
  auto next_rate_sample = std::chrono::steady_clock::now();
  loop_.run(stop, [&] {
    if (const auto now = std::chrono::steady_clock::now(); now >= next_rate_sample) {  // for stats' steps per second
      next_rate_sample = now + std::chrono::seconds(1);
      const double unix_time = unix_now();
      for (const auto& session : registry_.snapshot()) {
        session->book().sample_rates(unix_time, session->env_steps(), session->published_stats().agent.gradient_steps);
      }
    }
    if (reload_keys != nullptr && reload_keys->load()) {
      if (!keys_) {
        reload_keys->store(false);
        spdlog::info("SIGHUP: this server has no CURVE keys to reload");
      } else if (!reloading_.valid() || reloading_.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
        // Off the network thread: a slow disk delays the new keys, not the clients.
        reload_keys->store(false);
        reloading_ = std::async(std::launch::async, [this] { keys_->reload(); });
      }  // else one is running: this SIGHUP is taken once it is done
    }
    return pay_offline_steps(stop);
  });
  if (reloading_.valid()) reloading_.wait();
  restorer_.reset();  // after the session it is reading: the others stay on disk as they are
  writer_.reset();   // the saves asked for are written (the learner gives way to each snapshot)
  learner_.reset();  // at its next gradient step: nothing trains while sessions are saved
  if (options_.state_dir.empty()) return true;
  const auto sessions = registry_.snapshot();
  std::size_t failed = 0;
  for (const auto& session : sessions) {
    try {
      save_session(options_.state_dir, *session);
    } catch (const std::exception& e) {
      ++failed;
      spdlog::error("cannot save session {}: {}", session->info().id, e.what());
    }
  }
  if (failed > 0) {
    spdlog::error("{} of {} sessions could not be saved to {}; their previous checkpoints are kept", failed,
                  sessions.size(), options_.state_dir);
    return false;
  }
  spdlog::info("{} sessions saved to {}", sessions.size(), options_.state_dir);
  return true;
}

}  // namespace tcrl::service
