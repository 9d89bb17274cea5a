// Decoding of large request bodies off the network thread. A 790 KB act of 1 365 rows of
// numbers takes milliseconds to decode, and while the network thread decoded it every other
// client waited; here a thread of its own decodes it, and the network thread serves the
// others meanwhile and handles the decoded request when it is ready (RouterLoop keeps the
// connection's later requests back until then, so its order holds).
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <zmq.hpp>

#include "proto/value.h"

namespace tcrl::service {

// A request's frames ([peer, "", body]) and its body decoded, or why it could not be.
struct DecodedRequest {
  std::vector<zmq::message_t> frames;
  proto::Value body;
  std::exception_ptr error;  // what proto::decode threw
};

class RequestDecoder {
 public:
  // Bodies from this size up are worth a thread's hand-off (a few µs).
  static constexpr std::size_t kLargeBodyBytes = 64 * 1024;

  // max_message_bytes: what proto::decode accepts. Throws std::system_error when no eventfd
  // can be made.
  explicit RequestDecoder(std::size_t max_message_bytes);
  ~RequestDecoder();  // finishes the bodies submitted, then joins
  RequestDecoder(const RequestDecoder&) = delete;
  RequestDecoder& operator=(const RequestDecoder&) = delete;

  // Network thread: hands a request over.
  void submit(std::vector<zmq::message_t> frames);
  // Readable when decoded requests wait; take() clears it and returns them, oldest first.
  int fd() const { return fd_; }
  std::vector<DecodedRequest> take();
  // Requests submitted and not yet taken.
  std::size_t in_flight() const { return in_flight_; }
  // Waits until every request submitted is decoded (at shutdown).
  void drain();

 private:
  void run();

  const std::size_t max_message_bytes_;
  int fd_;
  std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::deque<std::vector<zmq::message_t>> submitted_;
  std::vector<DecodedRequest> decoded_;
  bool busy_ = false;  // the thread is decoding one (under mutex_)
  bool stop_ = false;
  std::size_t in_flight_ = 0;  // network thread only
  std::thread thread_;
};

}  // namespace tcrl::service
