#include "service/connection_identity.h"

#include <sys/random.h>
#include <sys/stat.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <system_error>

#include <spdlog/spdlog.h>

namespace tcrl::service {
namespace {

// The length of a metadata value, from the c_str() that zmq_msg_gets returns: libzmq keeps
// each property as a std::string and has no call that gives its length, so a value whose
// first byte is zero reads as empty. libstdc++'s std::string (the ABI Debian's libzmq5 is
// built with) holds a value of up to 15 bytes in the object itself: the pointer to the
// characters, the length, then the 16-byte buffer that pointer points at. The length is read
// only when the word 16 bytes before the characters points at them; otherwise (a longer
// value, or another library's layout) it is unknown. tests/service/test_connection_identity.cpp
// checks this against the libzmq the build links.
std::optional<std::size_t> short_value_length(const char* chars) {
  const char* self = nullptr;
  std::memcpy(&self, chars - 16, sizeof self);
  if (self != chars) return std::nullopt;
  std::size_t length = 0;
  std::memcpy(&length, chars - 8, sizeof length);
  if (length > 15) return std::nullopt;
  return length;
}

// libzmq's own routing ids: a zero byte, then its counter's 4 bytes.
bool assigned_form(std::string_view peer) { return peer.size() == 5 && peer[0] == '\0'; }

std::atomic<bool> layout_warned{false};

}  // namespace

void seed_routing_ids() {
  unsigned int seed = 0;
  if (::getrandom(&seed, sizeof seed, 0) != static_cast<ssize_t>(sizeof seed)) {
    throw std::system_error(errno, std::generic_category(), "getrandom: no random numbers for the routing ids");
  }
  std::srand(seed);
}

RoutingIdOrigin routing_id_origin(std::string_view peer, const zmq::message_t& frame) {
  const char* identity = zmq_msg_gets(frame.handle(), "Identity");
  if (identity == nullptr) return RoutingIdOrigin::in_process;
  if (identity[0] != '\0') return RoutingIdOrigin::declared;
  // It reads as empty: none was declared, or one that starts with a zero byte. A connection
  // that declared none always gets an id of libzmq's form, so any other id was declared.
  if (!assigned_form(peer)) return RoutingIdOrigin::reserved;
  if (const auto length = short_value_length(identity)) {
    return *length == 0 ? RoutingIdOrigin::assigned : RoutingIdOrigin::reserved;
  }
  if (!layout_warned.exchange(true)) {
    spdlog::error("cannot read the length of a connection's declared routing id with this build of libzmq: "
                  "declared ids of libzmq's own form (a zero byte first) are not refused (docs/OPERATIONS.md, "
                  "\"Routing ids\")");
  }
  return RoutingIdOrigin::assigned;
}

Connection connection_of(const zmq::message_t& frame) {
  // ZMQ_SRCFD: the descriptor of the connection the message was read from (none for inproc).
  const int fd = zmq_msg_get(frame.handle(), ZMQ_SRCFD);
  if (fd < 0) return {};
  struct stat st {};
  // Closed already (or its descriptor reused for something else): no later reply goes to it.
  if (::fstat(fd, &st) != 0 || !S_ISSOCK(st.st_mode)) return {fd, 0, 0};
  return {fd, st.st_dev, st.st_ino};
}

bool still_open(const Connection& connection) {
  if (!connection.known()) return true;
  struct stat st {};
  return ::fstat(connection.fd, &st) == 0 && S_ISSOCK(st.st_mode) && st.st_dev == connection.device &&
         st.st_ino == connection.inode;
}

}  // namespace tcrl::service
