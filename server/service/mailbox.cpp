#include "service/mailbox.h"

#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <system_error>
#include <utility>

namespace tcrl::service {

Mailbox::Mailbox() : fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "eventfd");
}

Mailbox::~Mailbox() { ::close(fd_); }

void Mailbox::post(ReplyAddress to, std::string body) {
  {
    std::lock_guard lock(mutex_);
    replies_.push_back({std::move(to), std::move(body)});
    has_replies_ = true;
  }
  wake();
}

void Mailbox::wake() {
  const std::uint64_t one = 1;
  // Only a counter at its maximum fails (EAGAIN), and then the fd is readable anyway.
  [[maybe_unused]] const auto n = ::write(fd_, &one, sizeof one);
}

void Mailbox::clear() {
  std::uint64_t count = 0;
  [[maybe_unused]] const auto n = ::read(fd_, &count, sizeof count);  // EAGAIN when nothing came
}

std::vector<OutgoingReply> Mailbox::take() {
  std::lock_guard lock(mutex_);
  has_replies_ = false;
  return std::exchange(replies_, {});
}

}  // namespace tcrl::service
