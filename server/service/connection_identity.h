// Who a message on the server's ROUTER came from, beyond its routing id.
//
// libzmq (4.3.4, as Debian 12 ships it, and every release since) numbers the connections
// that declare no routing id with a counter that starts at a rand() value, and aborts the
// process (an assertion in routing_socket_base_t::add_out_pipe) when that counter reaches an
// id a client declared for itself. Nothing in its API lets a server refuse a declared id
// before it is taken, or close one connection. So the server keeps the counter's start
// unguessable (seed_routing_ids), serves nothing to a connection that declared an id of
// libzmq's own form (a zero byte first: it can only be a claim on the counter's ids), and
// sends a reply that comes later only to the connection its request came on, so a routing
// id that passed to another connection gets nothing (docs/OPERATIONS.md, "Routing ids").
#pragma once

#include <sys/types.h>

#include <string>
#include <string_view>

#include <zmq.hpp>

namespace tcrl::service {

// Seeds the C library's rand(), which libzmq's ROUTER and REP sockets draw their first
// routing id from, with the kernel's random numbers (getrandom). Call it before any socket
// of the server's context exists. Throws std::system_error when the kernel has none to give.
void seed_routing_ids();

// A Server's first member: seeds before its context and sockets are made.
struct RoutingIdSeed {
  RoutingIdSeed() { seed_routing_ids(); }
};

// How a connection came by its routing id.
enum class RoutingIdOrigin {
  assigned,    // libzmq numbered it: the client declared none
  declared,    // the client set ZMQ_ROUTING_ID (not starting with a zero byte)
  reserved,    // the client declared an id starting with a zero byte, libzmq's own form
  in_process,  // an inproc peer: no handshake, no metadata
};

// Reads it from a message's connection metadata (its ZMTP Identity property, with its
// length) and its routing id, peer. Any frame of a message carries the metadata.
RoutingIdOrigin routing_id_origin(std::string_view peer, const zmq::message_t& frame);

// The TCP or IPC connection a message came on: its file descriptor in this process, and the
// socket's device and inode, which no other open file shares (both 0 when it had closed
// by the time the message was read). None for inproc.
struct Connection {
  int fd = -1;
  dev_t device = 0;
  ino_t inode = 0;
  bool known() const { return fd >= 0; }
};
Connection connection_of(const zmq::message_t& frame);
// Where a reply goes: the routing id, and the connection it must still be on.
struct ReplyAddress {
  std::string peer;
  Connection connection;
};

// Whether connection is still open: its descriptor still names the same socket. An unknown
// connection counts as open.
bool still_open(const Connection& connection);

}  // namespace tcrl::service
