// tcrl-loadgen: concurrent request load on tcrl-server, beside a raw ZeroMQ echo measured
// in the same run, so the ratio to the transport's limit is visible. Server and echo are
// measured in alternating rounds so that both see the same machine load.
// Prints one JSON line: the medians over rounds of requests_per_s, p50_us and p99_us for
// the server and for the echo, the errors, and the median of the per-round ratios.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <iostream>
#include <optional>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <zmq_addon.hpp>

#include "proto/codec.h"
#include "proto/curve_certificate.h"
#include "median.h"

namespace {

using tcrl::bench::median;
using tcrl::proto::Map;
using tcrl::proto::Value;
using Clock = std::chrono::steady_clock;
using Curve = std::optional<tcrl::proto::CurveClientKeys>;

struct LoadResult {
  double requests_per_s = 0;
  std::int64_t errors = 0;
  double p50_us = 0;
  double p99_us = 0;
};

// K closed-loop DEALER clients for `seconds`, client c sending bodies[c % bodies.size()]
// (first_bodies[c % ...] first, when given), CURVE clients with curve.
LoadResult run_load(const std::string& endpoint, int clients, double seconds, const std::vector<std::string>& bodies,
                    const Curve& curve = std::nullopt, const std::vector<std::string>& first_bodies = {}) {
  zmq::context_t context(1);
  std::vector<std::vector<double>> latencies(clients);
  std::vector<std::int64_t> errors(clients, 0);
  std::vector<std::thread> threads;
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      zmq::socket_t socket(context, zmq::socket_type::dealer);
      socket.set(zmq::sockopt::linger, 0);
      socket.set(zmq::sockopt::rcvtimeo, 2000);
      if (curve) tcrl::proto::use_curve_client(socket, *curve);
      socket.connect(endpoint);
      const std::string& body = bodies[static_cast<std::size_t>(c) % bodies.size()];
      std::array<zmq::const_buffer, 2> frames = {zmq::const_buffer(), zmq::buffer(body)};
      std::array<zmq::const_buffer, 2> first = frames;
      if (!first_bodies.empty()) first[1] = zmq::buffer(first_bodies[static_cast<std::size_t>(c) % first_bodies.size()]);
      std::vector<zmq::message_t> reply;
      for (bool first_request = true; Clock::now() < end; first_request = false) {
        const auto t0 = Clock::now();
        zmq::send_multipart(socket, first_request ? first : frames);
        reply.clear();
        if (!zmq::recv_multipart(socket, std::back_inserter(reply))) {
          ++errors[c];
          continue;
        }
        latencies[c].push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
        if (reply.back().size() > 0 && reply.back().to_string_view().find("error") != std::string_view::npos) ++errors[c];
      }
    });
  }
  for (auto& t : threads) t.join();
  std::vector<double> all;
  LoadResult r;
  for (int c = 0; c < clients; ++c) {
    all.insert(all.end(), latencies[c].begin(), latencies[c].end());
    r.errors += errors[c];
  }
  if (all.empty()) return r;
  std::sort(all.begin(), all.end());
  r.requests_per_s = all.size() / seconds;
  r.p50_us = all[all.size() / 2];
  r.p99_us = all[std::min(all.size() - 1, all.size() * 99 / 100)];
  return r;
}

// A raw ROUTER echo on a free loopback port, on its own thread.
class EchoServer {
 public:
  EchoServer() : socket_(context_, zmq::socket_type::router) {
    socket_.bind("tcp://127.0.0.1:*");
    endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
    thread_ = std::thread([this] {
      std::vector<zmq::message_t> frames;
      while (!stop_) {
        zmq::pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0}};
        zmq::poll(items, 1, std::chrono::milliseconds(50));
        while (true) {
          frames.clear();
          if (!zmq::recv_multipart(socket_, std::back_inserter(frames), zmq::recv_flags::dontwait)) break;
          zmq::send_multipart(socket_, frames);
        }
      }
    });
  }
  ~EchoServer() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }

 private:
  zmq::context_t context_{1};
  zmq::socket_t socket_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

Value call(const std::string& endpoint, const Value& request, const Curve& curve) {
  zmq::context_t context(1);
  zmq::socket_t socket(context, zmq::socket_type::dealer);
  socket.set(zmq::sockopt::rcvtimeo, 5000);
  socket.set(zmq::sockopt::linger, 0);
  if (curve) tcrl::proto::use_curve_client(socket, *curve);
  socket.connect(endpoint);
  const std::string bytes = tcrl::proto::encode(request);
  std::array<zmq::const_buffer, 2> frames = {zmq::const_buffer(), zmq::buffer(bytes)};
  zmq::send_multipart(socket, frames);
  std::vector<zmq::message_t> reply;
  if (!zmq::recv_multipart(socket, std::back_inserter(reply))) throw std::runtime_error("no reply from " + endpoint);
  return tcrl::proto::decode(reply.back().to_string_view(), 1 << 24);
}

// Medians over rounds, errors summed.
nlohmann::json summary(const std::vector<LoadResult>& rounds) {
  std::vector<double> rps, p50, p99;
  std::int64_t errors = 0;
  for (const auto& r : rounds) {
    rps.push_back(r.requests_per_s);
    p50.push_back(r.p50_us);
    p99.push_back(r.p99_us);
    errors += r.errors;
  }
  return {{"requests_per_s", median(rps)}, {"errors", errors}, {"p50_us", median(p50)}, {"p99_us", median(p99)}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Puts concurrent act or step load on tcrl-server and on a raw ZeroMQ echo in the same run.",
               "tcrl-loadgen"};
  std::string endpoint = "tcp://127.0.0.1:5555";
  int clients = 1;
  double seconds = 1;
  int rounds = 5;
  std::string op = "act";
  app.add_option("--endpoint", endpoint, "tcrl-server endpoint")->capture_default_str();
  app.add_option("--clients", clients, "concurrent clients")->check(CLI::Range(1, 1024))->capture_default_str();
  app.add_option("--seconds", seconds, "duration of each measurement")->check(CLI::Range(0.1, 600.0))->capture_default_str();
  app.add_option("--rounds", rounds, "rounds of server then echo measurement")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--op", op, "request to send")->check(CLI::IsMember({"act", "step"}))->capture_default_str();
  std::string server_key;
  std::string client_key;
  auto* server_key_option = app.add_option("--server-key", server_key,
                 "a CURVE server's NAME.key: the server's clients use CURVE (the echo stays plaintext)")
      ->check(CLI::ExistingFile);
  auto* client_key_option = app.add_option("--client-key", client_key, "with --server-key: the clients' NAME.key_secret")
      ->check(CLI::ExistingFile);
  server_key_option->needs(client_key_option);
  client_key_option->needs(server_key_option);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "tcrl-loadgen: " << e.what() << " (see --help)\n";
    return 2;
  }
  try {
    Curve curve;
    if (!server_key.empty()) curve = tcrl::proto::read_client_keys(server_key, client_key);
    const Value created = call(endpoint, Value(Map{{"v", 1}, {"op", "create"}, {"algo", "tc-dqn"}, {"obs_dim", 4},
                                                   {"action", Map{{"n", 2}}}, {"name", "loadgen"}}), curve);
    const Value* session = created.find("session");
    if (session == nullptr) throw std::runtime_error("create failed: " + tcrl::proto::encode(created));
    // step without reset: every request after a stream's first is a transition the session
    // learns. Each client steps its own actor stream; a round's clients connect anew, so
    // each one's first step starts an episode (reset), which takes its stream over from
    // the previous round's connection.
    std::vector<std::string> bodies, first_bodies;
    for (int c = 0; c < (op == "step" ? clients : 1); ++c) {
      Map request = {{"v", 1}, {"op", op}, {"session", *session},
                     {"obs", tcrl::proto::float32_bin({0.01f, 0.02f, -0.03f, 0.04f})}};
      if (op == "step") {
        request.emplace_back("actor", "loadgen-" + std::to_string(c));
        Map reset = request;
        reset.emplace_back("reset", true);
        first_bodies.push_back(tcrl::proto::encode(Value(std::move(reset))));
        request.emplace_back("reward", 1.0);
      }
      bodies.push_back(tcrl::proto::encode(Value(std::move(request))));
    }
    EchoServer echo;
    std::vector<LoadResult> server_rounds, echo_rounds;
    std::vector<double> p50_ratios, throughput_ratios;
    for (int r = 0; r < rounds; ++r) {
      server_rounds.push_back(run_load(endpoint, clients, seconds, bodies, curve, first_bodies));
      echo_rounds.push_back(run_load(echo.endpoint(), clients, seconds, bodies));
      const LoadResult& a = server_rounds.back();
      const LoadResult& b = echo_rounds.back();
      p50_ratios.push_back(b.p50_us > 0 ? a.p50_us / b.p50_us : 0.0);
      throughput_ratios.push_back(b.requests_per_s > 0 ? a.requests_per_s / b.requests_per_s : 0.0);
      std::cerr << "round " << r + 1 << "/" << rounds << ": p50 " << a.p50_us << " us vs echo " << b.p50_us
                << " us, " << a.requests_per_s << " vs " << b.requests_per_s << " requests/s\n";
    }
    call(endpoint, Value(Map{{"v", 1}, {"op", "close"}, {"session", *session}}), curve);
    nlohmann::json out = summary(server_rounds);
    out["op"] = op;
    out["clients"] = clients;
    out["seconds"] = seconds;
    out["rounds"] = rounds;
    out["curve"] = curve.has_value();
    out["echo"] = summary(echo_rounds);
    out["p50_ratio_to_echo"] = median(p50_ratios);
    out["throughput_ratio_to_echo"] = median(throughput_ratios);
    std::cout << out.dump() << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "tcrl-loadgen: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
