// Requests read from the socket that wait for their turn on the network thread: one queue
// per connection, taken round-robin, one request per connection per turn. A client that
// sends bursts (or heavy requests) then delays another client by at most one request of
// each busy connection, not by all it sent. Each connection's own order is kept; a held
// connection (one whose last request is still being decoded) is passed over until released.
#pragma once

#include <cstddef>
#include <deque>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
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

  // The next connection in turn that is not held, and its oldest item; none when nothing
  // but held connections' items waits.
  std::optional<std::pair<std::string, Item>> pop() {
    std::size_t looked = 0;
    while (looked < turns_.size() && held_.count(turns_.front()) > 0) {  // its turn waits
      turns_.push_back(std::move(turns_.front()));
      turns_.pop_front();
      ++looked;
    }
    if (looked == turns_.size()) return std::nullopt;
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

  // A held connection's items wait until it is released; items may still be pushed.
  void hold(const std::string& connection) { held_.insert(connection); }
  void release(const std::string& connection) { held_.erase(connection); }
  bool held(const std::string& connection) const { return held_.count(connection) > 0; }
  // Items of connections that are not held wait.
  bool servable() const {
    for (const auto& [connection, items] : waiting_) {
      if (held_.count(connection) == 0) return true;
    }
    return false;
  }

 private:
  std::size_t max_per_connection_;
  std::unordered_map<std::string, std::deque<Item>> waiting_;  // none empty
  std::deque<std::string> turns_;                              // each connection of waiting_ once
  std::unordered_set<std::string> held_;
  std::size_t size_ = 0;
};

}  // namespace tcrl::service
