// The HTTP side of /metrics: one thread that polls its listening socket and every
// connection, so a connection that sends nothing, or sends slowly, costs a file descriptor
// and no worker (a pool that waits on each connection in turn is blinded by a few dozen
// idle ones). Each connection may take kRequestSeconds to send one GET and is closed once
// answered; an address may hold kConnectionsPerAddress connections at once and all together
// kConnections: past that a new connection takes the place of the oldest one that has sent
// nothing yet. With a token, a request without `Authorization: Bearer TOKEN` is answered 401.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <thread>

namespace tcrl::service {

class MetricsHttp {
 public:
  static constexpr int kConnectionsPerAddress = 8;
  static constexpr int kConnections = 256;
  static constexpr double kRequestSeconds = 5.0;

  // Listens on HOST:PORT (port 0: a free one) and serves GET /metrics with the text body
  // returns, on its own thread; body is given how many connections were refused so far.
  // Throws std::runtime_error when it cannot listen there.
  using Body = std::function<std::string(std::size_t refused_connections)>;
  MetricsHttp(const std::string& bind_address, Body body, std::string token = {});
  ~MetricsHttp();  // stops the thread and closes every connection
  MetricsHttp(const MetricsHttp&) = delete;
  MetricsHttp& operator=(const MetricsHttp&) = delete;

  int port() const { return port_; }
  // Connections closed to make room: an address, or the server, had too many.
  std::size_t refused_connections() const { return refused_.load(); }

 private:
  void run();

  Body body_;
  const std::string token_;
  int listener_ = -1;
  int wake_ = -1;  // an eventfd: the destructor's stop
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<std::size_t> refused_{0};
  std::thread thread_;
};

}  // namespace tcrl::service
