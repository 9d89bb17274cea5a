#include "service/metrics_http.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <map>
#include <stdexcept>
#include <vector>

#include <spdlog/spdlog.h>

namespace tcrl::service {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kMaxRequestBytes = 16 * 1024;

struct Connection {
  int fd = -1;
  std::string address;  // the peer's, as text
  std::string in;       // the request so far
  std::string out;      // the response, once there is one
  std::size_t written = 0;
  Clock::time_point deadline;
};

std::string response(int status, const char* reason, const std::string& body, const std::string& headers = {},
                     const char* type = "text/plain; charset=utf-8") {
  return "HTTP/1.1 " + std::to_string(status) + " " + reason + "\r\nContent-Type: " + type +
         "\r\nContent-Length: " + std::to_string(body.size()) + "\r\nConnection: close\r\n" + headers + "\r\n" + body;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Compares in time that does not depend on where the two differ.
bool same_secret(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

std::string peer_text(const sockaddr_storage& peer) {
  char text[INET6_ADDRSTRLEN] = "?";
  if (peer.ss_family == AF_INET) {
    ::inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in&>(peer).sin_addr, text, sizeof text);
  } else if (peer.ss_family == AF_INET6) {
    ::inet_ntop(AF_INET6, &reinterpret_cast<const sockaddr_in6&>(peer).sin6_addr, text, sizeof text);
  }
  return text;
}

int listen_on(const std::string& bind_address, int& port) {
  const auto colon = bind_address.rfind(':');
  if (colon == std::string::npos) throw std::runtime_error("expected HOST:PORT");
  std::string host = bind_address.substr(0, colon);
  const std::string service = bind_address.substr(colon + 1);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (const int rc = ::getaddrinfo(host.empty() || host == "*" ? nullptr : host.c_str(), service.c_str(), &hints, &found);
      rc != 0) {
    throw std::runtime_error(::gai_strerror(rc));
  }
  std::string error = "no address to listen on";
  int fd = -1;
  for (const addrinfo* a = found; a != nullptr && fd < 0; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) continue;
    const int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) != 0 || ::listen(fd, 128) != 0) {
      error = std::strerror(errno);
      ::close(fd);
      fd = -1;
    }
  }
  ::freeaddrinfo(found);
  if (fd < 0) throw std::runtime_error(error);
  sockaddr_storage bound{};
  socklen_t length = sizeof bound;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &length);
  port = ntohs(bound.ss_family == AF_INET6 ? reinterpret_cast<sockaddr_in6&>(bound).sin6_port
                                           : reinterpret_cast<sockaddr_in&>(bound).sin_port);
  return fd;
}

}  // namespace

MetricsHttp::MetricsHttp(const std::string& bind_address, Body body, std::string token)
    : body_(std::move(body)), token_(std::move(token)) {
  listener_ = listen_on(bind_address, port_);
  wake_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_ < 0) {
    ::close(listener_);
    throw std::runtime_error(std::string("eventfd: ") + std::strerror(errno));
  }
  thread_ = std::thread([this] { run(); });
}

MetricsHttp::~MetricsHttp() {
  stop_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const auto n = ::write(wake_, &one, sizeof one);
  thread_.join();
  ::close(wake_);
  ::close(listener_);
}

void MetricsHttp::run() {
  std::vector<Connection> connections;
  std::map<std::string, int> per_address;
  const auto request_time = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(kRequestSeconds));
  const auto drop = [&](std::size_t i) {
    ::close(connections[i].fd);
    if (--per_address[connections[i].address] == 0) per_address.erase(connections[i].address);
    connections[i] = std::move(connections.back());
    connections.pop_back();
  };
  // What a complete request gets.
  const auto answer = [&](Connection& c) {
    const std::string head = c.in.substr(0, c.in.find("\r\n"));
    const auto first_space = head.find(' '), second_space = head.find(' ', first_space + 1);
    if (first_space == std::string::npos || second_space == std::string::npos) {
      return response(400, "Bad Request", "a request line is METHOD PATH HTTP/1.1\n");
    }
    const std::string method = head.substr(0, first_space);
    std::string path = head.substr(first_space + 1, second_space - first_space - 1);
    path = path.substr(0, path.find('?'));
    if (method != "GET" && method != "HEAD") return response(405, "Method Not Allowed", "GET /metrics\n", "Allow: GET\r\n");
    if (path != "/metrics") return response(404, "Not Found", "tcrl-server serves /metrics only\n");
    if (!token_.empty()) {
      std::string given;
      for (std::size_t at = c.in.find("\r\n"); at != std::string::npos && at + 2 < c.in.size();) {
        const std::size_t end = c.in.find("\r\n", at + 2);
        const std::string line = c.in.substr(at + 2, end - at - 2);
        if (lower(line.substr(0, 14)) == "authorization:") {
          given = line.substr(14);
          given.erase(0, given.find_first_not_of(" \t"));
        }
        at = end;
      }
      if (!same_secret(given, "Bearer " + token_)) {
        return response(401, "Unauthorized", "this endpoint needs its bearer token (--metrics-token-file)\n",
                        "WWW-Authenticate: Bearer\r\n");
      }
    }
    std::string text;
    try {
      text = body_(refused_.load());
    } catch (const std::exception& e) {
      spdlog::error("metrics: {}", e.what());
      return response(500, "Internal Server Error", "the metrics could not be collected\n");
    }
    if (method == "HEAD") text.clear();
    return response(200, "OK", text, {}, "text/plain; version=0.0.4; charset=utf-8");
  };

  std::vector<pollfd> polled;
  while (!stop_) {
    const auto now = Clock::now();
    for (std::size_t i = connections.size(); i-- > 0;) {
      if (now >= connections[i].deadline) drop(i);  // too slow to ask, or to read the answer
    }
    polled.assign({{wake_, POLLIN, 0}, {listener_, POLLIN, 0}});
    auto next = now + std::chrono::seconds(1);
    for (const Connection& c : connections) {
      polled.push_back({c.fd, static_cast<short>(c.out.empty() ? POLLIN : POLLOUT), 0});
      next = std::min(next, c.deadline);
    }
    const int wait_ms = static_cast<int>(std::max<Clock::rep>(
        0, std::chrono::duration_cast<std::chrono::milliseconds>(next - now).count() + 1));
    if (::poll(polled.data(), polled.size(), wait_ms) < 0) {
      if (errno == EINTR) continue;
      spdlog::error("metrics: poll: {}", std::strerror(errno));
      return;
    }
    if (polled[0].revents != 0) break;  // stop
    // Readiness of each connection first, while the indices still match polled.
    for (std::size_t k = polled.size(); k-- > 2;) {
      const std::size_t i = k - 2;
      Connection& c = connections[i];
      const short events = polled[k].revents;
      if (events == 0) continue;
      if ((events & (POLLERR | POLLNVAL)) != 0) {
        drop(i);
        continue;
      }
      if (c.out.empty()) {
        char buffer[4096];
        bool closed = false;
        for (;;) {
          const ssize_t n = ::recv(c.fd, buffer, sizeof buffer, 0);
          if (n > 0) {
            c.in.append(buffer, static_cast<std::size_t>(n));
            if (c.in.size() > kMaxRequestBytes) break;
            continue;
          }
          closed = n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR);
          break;
        }
        if (c.in.size() > kMaxRequestBytes) {
          c.out = response(431, "Request Header Fields Too Large", "a request is at most 16 KiB\n");
        } else if (c.in.find("\r\n\r\n") != std::string::npos) {
          c.out = answer(c);
        } else if (closed) {
          drop(i);
          continue;
        }
        if (!c.out.empty()) c.deadline = Clock::now() + request_time;  // as long again to read it
      }
      if (!c.out.empty()) {
        const ssize_t n = ::send(c.fd, c.out.data() + c.written, c.out.size() - c.written, MSG_NOSIGNAL);
        if (n > 0) c.written += static_cast<std::size_t>(n);
        if (c.written == c.out.size() || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) drop(i);
      }
    }
    if ((polled[1].revents & POLLIN) != 0) {
      for (;;) {
        sockaddr_storage peer{};
        socklen_t length = sizeof peer;
        const int fd = ::accept4(listener_, reinterpret_cast<sockaddr*>(&peer), &length, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0) break;
        const std::string address = peer_text(peer);
        const auto held = per_address.find(address);
        const bool address_full = held != per_address.end() && held->second >= kConnectionsPerAddress;
        if (address_full || static_cast<int>(connections.size()) >= kConnections) {
          // Room is made by closing the oldest connection that has asked nothing yet (of this
          // address, when it is the address that is full), so idle connections never keep a
          // scraper out; when every one has asked, the new one waits its turn: it is closed.
          std::size_t oldest = connections.size();
          for (std::size_t i = 0; i < connections.size(); ++i) {
            const Connection& c = connections[i];
            if (!c.in.empty() || !c.out.empty() || (address_full && c.address != address)) continue;
            if (oldest == connections.size() || c.deadline < connections[oldest].deadline) oldest = i;
          }
          if (refused_.fetch_add(1) % 1000 == 0) {
            spdlog::warn("metrics: {} connections in all ({} at most), {} from {} ({} at most): the oldest idle one is "
                         "closed; {} closed so far", connections.size(), kConnections,
                         held == per_address.end() ? 0 : held->second, address, kConnectionsPerAddress, refused_.load());
          }
          if (oldest == connections.size()) {
            ::close(fd);
            continue;
          }
          drop(oldest);
        }
        ++per_address[address];
        connections.push_back({fd, address, {}, {}, 0, Clock::now() + request_time});
      }
    }
  }
  for (const Connection& c : connections) ::close(c.fd);
}

}  // namespace tcrl::service
