// An in-process tcrl-server bound to a free loopback port, for integration tests.
#pragma once

#include <atomic>
#include <memory>
#include <thread>

#include <spdlog/spdlog.h>

#include "service/checkpoint.h"
#include "service/learner.h"
#include "service/router_loop.h"

namespace tcrl::testing {

class TestServer {
 public:
  explicit TestServer(bool sync_learner, std::string state_dir = "") {
    spdlog::set_level(spdlog::level::off);
    options_.state_dir = std::move(state_dir);
    if (!options_.state_dir.empty()) restored_ = service::restore_sessions(options_.state_dir, registry_);
    options_.endpoint = "tcp://127.0.0.1:*";
    options_.sync_learner = sync_learner;
    options_.max_actors_per_session = 4;
    options_.max_message_bytes = 64 * 1024;
    options_.max_total_mb = 200;
    if (!sync_learner) learner_ = std::make_unique<service::Learner>(registry_);
    handler_ = std::make_unique<service::RequestHandler>(options_, registry_, learner_.get());
    loop_ = std::make_unique<service::RouterLoop>(context_, options_, *handler_);
    endpoint_ = loop_->endpoint();
    thread_ = std::thread([this] { loop_->run(stop_); });
  }
  ~TestServer() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }
  std::size_t restored() const { return restored_; }

 private:
  service::ServerOptions options_;
  zmq::context_t context_{1};
  service::SessionRegistry registry_{8};
  std::unique_ptr<service::Learner> learner_;
  std::unique_ptr<service::RequestHandler> handler_;
  std::unique_ptr<service::RouterLoop> loop_;
  std::string endpoint_;
  std::size_t restored_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace tcrl::testing
