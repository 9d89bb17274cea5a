#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <sstream>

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

namespace {

// A saved buffer of 5 transitions (obs_dim 2, discrete actions 0 and 1), then the byte
// offset of its per-transition table's values: capacity, next and size (3 x 8 bytes),
// obs, next_obs and the 0-column continuous actions (each an 8 + 8 byte shape and
// 5 x 2, 5 x 2, 5 x 0 floats), the table's own shape (16 bytes).
std::pair<std::string, std::size_t> saved_buffer() {
  agents::ReplayBuffer replay(10, 2, true, 0);
  for (int i = 0; i < 5; ++i) {
    const std::vector<float> obs = {0.1f * i, -0.1f * i};
    replay.add(obs, i % 2, {}, 1.0f, obs, false, false);
  }
  std::stringstream bytes;
  nn::StateWriter out(bytes);
  replay.save(out);
  return {bytes.str(), 24 + (16 + 40) + (16 + 40) + 16 + 16};
}

void set_float(std::string& bytes, std::size_t at, float v) { std::memcpy(bytes.data() + at, &v, sizeof v); }

std::string load_error(const std::string& bytes) {
  agents::ReplayBuffer replay(10, 2, true, 0);
  std::stringstream in(bytes);
  nn::StateReader reader(in);
  try {
    replay.load(reader, 2);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "loaded";
}

}  // namespace

TEST_CASE("a saved replay buffer holds only its filled rows and loads back exactly", "[replay][checkpoint]") {
  auto [bytes, table] = saved_buffer();
  CHECK(bytes.size() == table + 5 * 4 * 4);  // nothing of the 5 unfilled rows
  CHECK(load_error(bytes) == "loaded");
  agents::ReplayBuffer replay(10, 2, true, 0);
  std::stringstream in(bytes);
  nn::StateReader reader(in);
  replay.load(reader, 2);
  CHECK(replay.size() == 5);
  nn::Rng rng(1);
  agents::ReplayBatch batch;
  replay.sample(64, rng, batch);
  for (int i = 0; i < batch.size(); ++i) {
    CHECK(batch.discrete[i] == batch.index[i] % 2);
    CHECK(batch.states(i, 0) == Approx(0.1f * batch.index[i]));
  }
}

TEST_CASE("a replay buffer read from a checkpoint is checked as if it came from the network", "[replay][checkpoint]") {
  const auto [bytes, table] = saved_buffer();
  auto edited = [&, bytes = bytes](std::size_t at, float v) {
    std::string copy = bytes;
    set_float(copy, at, v);
    return load_error(copy);
  };
  // Row 3's discrete action (table column 0), reward (column 1), terminated flag (column 2).
  CHECK_THAT(edited(table + 3 * 16, 1000.0f), Catch::Matchers::Contains("discrete action 1000"));
  CHECK_THAT(edited(table + 3 * 16, -1.0f), Catch::Matchers::Contains("outside 0..1"));
  CHECK_THAT(edited(table + 3 * 16, 0.5f), Catch::Matchers::Contains("discrete action"));
  CHECK_THAT(edited(table + 3 * 16 + 4, std::nanf("")), Catch::Matchers::Contains("not finite"));
  CHECK_THAT(edited(table + 3 * 16 + 8, 7.0f), Catch::Matchers::Contains("end flag"));
  CHECK_THAT(edited(24 + 16, std::numeric_limits<float>::infinity()), Catch::Matchers::Contains("not finite"));
  std::string position = bytes;
  const std::int64_t next = 9;  // with 5 stored, the ring's next slot must be 5
  std::memcpy(position.data() + 8, &next, sizeof next);
  CHECK_THAT(load_error(position), Catch::Matchers::Contains("position"));
}
