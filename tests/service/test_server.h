// An in-process tcrl-server bound to a free loopback port, for integration tests.
#pragma once

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <memory>
#include <thread>

#include <spdlog/spdlog.h>

#include "service/checkpoint.h"
#include "service/server.h"

namespace tcrl::testing {

// An empty directory in the temp dir for one test's state (tcrl-test-NAME-PID).
inline std::filesystem::path fresh_state_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("tcrl-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

// The options the integration tests share: small limits, a free port.
inline service::ServerOptions test_options(bool sync_learner, std::string state_dir = "") {
  service::ServerOptions options;
  options.state_dir = std::move(state_dir);
  options.endpoint = "tcp://127.0.0.1:*";
  options.sync_learner = sync_learner;
  options.max_actors_per_session = 4;
  options.max_message_bytes = 64 * 1024;
  options.max_total_mb = 200;
  options.max_sessions = 8;
  return options;
}

class TestServer {
 public:
  explicit TestServer(bool sync_learner, std::string state_dir = "")
      : TestServer(test_options(sync_learner, std::move(state_dir))) {}
  explicit TestServer(service::ServerOptions options) {
    spdlog::set_level(spdlog::level::off);
    server_ = std::make_unique<service::Server>(std::move(options));
    endpoint_ = server_->endpoint();
    thread_ = std::thread([this] { server_->run(stop_); });
    // The tests ask for restored sessions at once: they wait for the restore here (serving
    // while restoring is test_durability.cpp's and check_durability.py's).
    restored_ = server_->restored();
  }
  ~TestServer() { stop(); }
  // Stops serving (what SIGTERM does) and waits for the serve loop to end; the server
  // object, and its socket, stay until destruction.
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }
  service::Server& server() { return *server_; }
  // How many of the state dir's sessions came back.
  std::size_t restored() const { return restored_; }

 private:
  std::unique_ptr<service::Server> server_;
  std::string endpoint_;
  std::size_t restored_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace tcrl::testing
