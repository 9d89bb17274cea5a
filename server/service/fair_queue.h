// Requests read from the socket that wait for their turn on the network thread: one queue
// per connection, taken round-robin, one request per connection per turn. A client that
// sends bursts (or heavy requests) then delays another client by at most one request of
// each busy connection, not by all it sent. Each connection's own order is kept.
#pragma once

#include <cstddef>
#include <deque>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>

namespace tcrl::service {

template <class Item>
class FairQueue {
 public:
  // A connection may have at most max_per_connection items waiting.
  explicit FairQueue(std::size_t max_per_connection) : max_per_connection_(max_per_connection) {}

  // How many of connection's items wait.
  std::size_t waiting(const std::string& connection) const {
    const auto it = waiting_.find(connection);
    return it == waiting_.end() ? 0 : it->second.size();
  }
  bool full(const std::string& connection) const { return waiting(connection) >= max_per_connection_; }

  // Keeps item as connection's newest; the connection must not be full().
  void push(const std::string& connection, Item item) {
    auto [it, first] = waiting_.try_emplace(connection);
    if (first) turns_.push_back(connection);
    it->second.push_back(std::move(item));
    ++size_;
  }

  // The next connection in turn and its oldest item; none when nothing waits.
  std::optional<std::pair<std::string, Item>> pop() {
    if (turns_.empty()) return std::nullopt;
    std::string connection = std::move(turns_.front());
    turns_.pop_front();
    auto it = waiting_.find(connection);
    Item item = std::move(it->second.front());
    it->second.pop_front();
    --size_;
    if (it->second.empty()) {
      waiting_.erase(it);
    } else {
      turns_.push_back(connection);
    }
    return std::make_pair(std::move(connection), std::move(item));
  }

  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }
  // Connections with something waiting: one turn serves each of them once.
  std::size_t connections() const { return turns_.size(); }

 private:
  std::size_t max_per_connection_;
  std::unordered_map<std::string, std::deque<Item>> waiting_;  // none empty
  std::deque<std::string> turns_;                              // each connection of waiting_ once
  std::size_t size_ = 0;
};

}  // namespace tcrl::service
