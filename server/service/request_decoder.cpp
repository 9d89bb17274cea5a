#include "service/request_decoder.h"

#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <system_error>

#include "proto/codec.h"

namespace tcrl::service {

RequestDecoder::RequestDecoder(std::size_t max_message_bytes)
    : max_message_bytes_(max_message_bytes), fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "eventfd");
  thread_ = std::thread([this] { run(); });
}

RequestDecoder::~RequestDecoder() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
  ::close(fd_);
}

void RequestDecoder::submit(std::vector<zmq::message_t> frames) {
  ++in_flight_;
  {
    std::lock_guard lock(mutex_);
    submitted_.push_back(std::move(frames));
  }
  wake_.notify_one();
}

std::vector<DecodedRequest> RequestDecoder::take() {
  std::uint64_t count = 0;
  [[maybe_unused]] const auto n = ::read(fd_, &count, sizeof count);  // EAGAIN when none came
  std::vector<DecodedRequest> ready;
  {
    std::lock_guard lock(mutex_);
    ready.swap(decoded_);
  }
  in_flight_ -= ready.size();
  return ready;
}

void RequestDecoder::drain() {
  std::unique_lock lock(mutex_);
  idle_.wait(lock, [this] { return submitted_.empty() && !busy_; });
}

void RequestDecoder::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || !submitted_.empty(); });
    if (submitted_.empty()) return;  // stop, with every body decoded
    DecodedRequest request{std::move(submitted_.front()), {}, {}};
    submitted_.pop_front();
    busy_ = true;
    lock.unlock();
    try {
      request.body = proto::decode(request.frames.back().to_string_view(), max_message_bytes_);
    } catch (...) {
      request.error = std::current_exception();
    }
    lock.lock();
    decoded_.push_back(std::move(request));
    busy_ = false;
    const std::uint64_t one = 1;
    [[maybe_unused]] const auto n = ::write(fd_, &one, sizeof one);
    idle_.notify_all();
  }
}

}  // namespace tcrl::service
