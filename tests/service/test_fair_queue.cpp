// FairQueue: connections take turns, each keeps its own order, and one that already has
// its limit waiting is full.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "service/fair_queue.h"

using tcrl::service::FairQueue;

namespace {

// Everything, in the order pop() gives it, as "connection:item".
std::vector<std::string> drain(FairQueue<int>& queue) {
  std::vector<std::string> order;
  while (auto next = queue.pop()) order.push_back(next->first + ":" + std::to_string(next->second));
  return order;
}

}  // namespace

TEST_CASE("a burst from one connection waits behind one request of each other connection", "[fair_queue]") {
  FairQueue<int> queue(100);
  for (int i = 0; i < 20; ++i) queue.push("flood", i);
  queue.push("light", 0);
  queue.push("other", 0);
  queue.push("other", 1);
  CHECK(queue.size() == 23);
  CHECK(queue.connections() == 3);
  const auto order = drain(queue);
  REQUIRE(order.size() == 23);
  CHECK(order[0] == "flood:0");
  CHECK(order[1] == "light:0");  // second, not twenty-first
  CHECK(order[2] == "other:0");
  CHECK(order[3] == "flood:1");
  CHECK(order[4] == "other:1");
  for (int i = 5; i < 23; ++i) CHECK(order[i] == "flood:" + std::to_string(i - 3));  // its own order kept
  CHECK(queue.empty());
  CHECK(!queue.pop());
}

TEST_CASE("a connection that comes back after its queue emptied takes its turn at the end", "[fair_queue]") {
  FairQueue<int> queue(100);
  queue.push("a", 1);
  queue.push("b", 1);
  CHECK(queue.pop()->first == "a");
  queue.push("a", 2);  // a's turn passed: it queues behind b
  CHECK(queue.pop()->first == "b");
  const auto last = queue.pop();
  CHECK((last->first == "a" && last->second == 2));
  CHECK(queue.connections() == 0);
}

TEST_CASE("a connection with its limit waiting is full until one is taken", "[fair_queue]") {
  FairQueue<int> queue(3);
  for (int i = 0; i < 3; ++i) {
    CHECK(!queue.full("a"));
    queue.push("a", i);
  }
  CHECK(queue.full("a"));
  CHECK(queue.waiting("a") == 3);
  CHECK(!queue.full("b"));  // the limit is per connection
  CHECK(queue.waiting("b") == 0);
  queue.pop();
  CHECK(!queue.full("a"));
}

TEST_CASE("a held connection's items wait, in order, while the others are served", "[fair_queue]") {
  FairQueue<int> queue(100);
  queue.push("big", 1);
  queue.push("big", 2);
  queue.push("small", 1);
  queue.hold("big");
  CHECK(queue.servable());
  const auto first = queue.pop();
  CHECK((first->first == "small" && first->second == 1));
  CHECK_FALSE(queue.servable());
  CHECK_FALSE(queue.pop());  // only the held one's wait
  CHECK(queue.size() == 2);
  queue.release("big");
  CHECK(queue.pop()->second == 1);
  CHECK(queue.pop()->second == 2);
  CHECK(queue.empty());
}
