#include <catch2/catch.hpp>

#include <set>

#include "agents/replay_buffer.h"

using namespace tcrl;

namespace {

void add(agents::ReplayBuffer& buffer, float value, bool terminated = false, bool truncated = false) {
  const std::vector<float> obs = {value, -value};
  const std::vector<float> next = {value + 0.5f, -value};
  const std::vector<float> action = {value / 10};
  buffer.add(obs, static_cast<int>(value), action, value * 2, next, terminated, truncated);
}

}  // namespace

TEST_CASE("the replay buffer grows to its capacity and no further", "[replay]") {
  agents::ReplayBuffer buffer(3, 2, true, 1);
  CHECK(buffer.size() == 0);
  add(buffer, 1);
  add(buffer, 2);
  CHECK(buffer.size() == 2);
  add(buffer, 3);
  add(buffer, 4);
  CHECK(buffer.size() == 3);
  CHECK(buffer.capacity() == 3);
}

TEST_CASE("the replay buffer overwrites the oldest", "[replay]") {
  agents::ReplayBuffer buffer(3, 2, true, 1);
  for (int v = 1; v <= 5; ++v) add(buffer, float(v));
  nn::Rng rng(1);
  agents::ReplayBatch batch;
  buffer.sample(300, rng, batch);
  std::set<int> seen;
  for (int i = 0; i < batch.size(); ++i) {
    seen.insert(batch.discrete[i]);
    // every field of a sampled row belongs to the same transition
    const float v = batch.discrete[i];
    CHECK(batch.obs()(i, 0) == v);
    CHECK(batch.next_obs()(i, 0) == v + 0.5f);
    CHECK(batch.continuous(i, 0) == v / 10);
    CHECK(batch.reward[i] == v * 2);
  }
  CHECK(seen == std::set<int>{3, 4, 5});
}

TEST_CASE("replay sampling is uniform over the stored transitions", "[replay]") {
  agents::ReplayBuffer buffer(10, 2, true, 0);
  for (int v = 0; v < 10; ++v) buffer.add(std::vector<float>{float(v), 0}, v, {}, 0, std::vector<float>{0, 0}, false, false);
  nn::Rng rng(2);
  agents::ReplayBatch batch;
  std::vector<int> counts(10, 0);
  const int draws = 20000;
  buffer.sample(draws, rng, batch);
  for (int i = 0; i < draws; ++i) ++counts[batch.discrete[i]];
  // chi-square with 9 degrees of freedom: 27.9 is its 0.999 quantile
  double chi2 = 0;
  for (int c : counts) chi2 += std::pow(c - draws / 10.0, 2) / (draws / 10.0);
  CHECK(chi2 < 27.9);
}

TEST_CASE("replay sampling with the same seed draws the same batch", "[replay]") {
  agents::ReplayBuffer buffer(50, 2, true, 1);
  for (int v = 0; v < 50; ++v) add(buffer, float(v));
  nn::Rng a(9), b(9), c(10);
  agents::ReplayBatch ba, bb, bc;
  buffer.sample(16, a, ba);
  buffer.sample(16, b, bb);
  buffer.sample(16, c, bc);
  CHECK(ba.discrete == bb.discrete);
  CHECK(ba.discrete != bc.discrete);
}

TEST_CASE("replay keeps terminated and truncated apart: only termination stops bootstrapping",
          "[replay]") {
  agents::ReplayBuffer buffer(2, 2, true, 1);
  add(buffer, 1, /*terminated=*/true, false);
  add(buffer, 2, false, /*truncated=*/true);
  CHECK(buffer.terminated_at(0));
  CHECK_FALSE(buffer.truncated_at(0));
  CHECK(buffer.truncated_at(1));
  CHECK_FALSE(buffer.terminated_at(1));
  nn::Rng rng(3);
  agents::ReplayBatch batch;
  buffer.sample(100, rng, batch);
  for (int i = 0; i < batch.size(); ++i) {
    CHECK(batch.not_terminal[i] == (batch.discrete[i] == 1 ? 0.0f : 1.0f));
  }
}

TEST_CASE("the replay buffer rejects transitions of the wrong size", "[replay]") {
  agents::ReplayBuffer buffer(4, 2, true, 1);
  const std::vector<float> two = {1, 2}, three = {1, 2, 3}, one = {0.5f};
  CHECK_THROWS_AS(buffer.add(three, 0, one, 0, two, false, false), std::invalid_argument);
  CHECK_THROWS_AS(buffer.add(two, 0, one, 0, three, false, false), std::invalid_argument);
  CHECK_THROWS_AS(buffer.add(two, 0, two, 0, two, false, false), std::invalid_argument);
  CHECK(buffer.size() == 0);
  nn::Rng rng(1);
  agents::ReplayBatch batch;
  CHECK_THROWS_AS(buffer.sample(1, rng, batch), std::logic_error);
}
