#include "service/sized_state.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <ostream>
#include <stdexcept>
#include <streambuf>

namespace tcrl::service {
namespace {

// Counts what is written and keeps none of it.
class CountingBuffer : public std::streambuf {
 public:
  std::size_t size() const { return size_; }

 protected:
  std::streamsize xsputn(const char*, std::streamsize n) override {
    size_ += static_cast<std::size_t>(n);
    return n;
  }
  int_type overflow(int_type c) override {
    if (!traits_type::eq_int_type(c, traits_type::eof())) ++size_;
    return traits_type::not_eof(c);
  }

 private:
  std::size_t size_ = 0;
};

// Writes into a fixed span; a write past its end fails the stream.
class SpanBuffer : public std::streambuf {
 public:
  SpanBuffer(char* data, std::size_t size) { setp(data, data + size); }
  std::size_t written() const { return static_cast<std::size_t>(pptr() - pbase()); }
};

}  // namespace

std::string sized_state(const std::function<void(nn::StateWriter&)>& write) {
  CountingBuffer counter;
  std::ostream count_out(&counter);
  nn::StateWriter counting(count_out);
  write(counting);

  std::string state(counter.size(), '\0');
  SpanBuffer span(state.data(), state.size());
  std::ostream out(&span);
  nn::StateWriter writer(out);
  write(writer);
  if (!out || span.written() != state.size()) {
    throw std::logic_error("a session's state came out " + std::to_string(span.written()) + " bytes long, counted " +
                           std::to_string(state.size()));
  }
  return state;
}

void release_pages(std::string& s) {
  constexpr std::size_t kWorthIt = std::size_t{64} << 20;  // smaller blocks unmap quickly
  constexpr std::size_t kChunk = std::size_t{16} << 20;
  if (s.size() < kWorthIt) return;
  const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  // Only whole pages inside the string's own bytes: the allocator's bookkeeping before and
  // after them stays untouched.
  const auto begin = (reinterpret_cast<std::uintptr_t>(s.data()) + page - 1) / page * page;
  const auto end = (reinterpret_cast<std::uintptr_t>(s.data()) + s.size()) / page * page;
  for (std::uintptr_t at = begin; at < end; at += kChunk) {
    const std::size_t length = std::min<std::uintptr_t>(kChunk, end - at);
    ::madvise(reinterpret_cast<void*>(at), length, MADV_DONTNEED);  // advice: a failure only costs time
  }
}

}  // namespace tcrl::service
