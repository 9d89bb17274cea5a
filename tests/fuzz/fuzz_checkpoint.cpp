// libFuzzer target: any bytes as a checkpoint file, given a valid CRC (so mutations reach
// the parser rather than stop at the checksum). Restoring must either refuse the file with
// an exception or give a session that acts and learns without crashing, reading out of
// bounds or leaking.
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <spdlog/spdlog.h>
#include <zlib.h>

#include "agents/agent_factory.h"
#include "service/checkpoint.h"

using namespace tcrl;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("tcrl-fuzz-checkpoint-" + std::to_string(::getpid()) + ".ckpt");
  spdlog::set_level(spdlog::level::off);
  std::string bytes(reinterpret_cast<const char*>(data), size >= 4 ? size - 4 : size);
  const auto crc = static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
  bytes.append(reinterpret_cast<const char*>(&crc), sizeof crc);
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
  std::shared_ptr<service::Session> session;
  try {
    session = service::read_checkpoint(file, service::LearnMode::sync);
  } catch (const std::exception&) {
    return 0;  // refused: what a bad file should get
  }
  const agents::AgentSpec& spec = session->info().spec;
  // A mutated file may hold counters that owe millions of gradient steps, or nets near the
  // settings' largest: learning them would take minutes an input does not have (libFuzzer
  // then reports a timeout). Such a session acts and stores its transition without learning.
  constexpr double kMaxOwedSteps = 2000, kMaxBatch = 1024;
  constexpr std::size_t kMaxLearningBytes = std::size_t{16} << 20;
  double updates_per_step = 0, batch = 0;  // the largest of a hybrid's heads
  for (const auto& [name, value] : session->effective_config()) {
    if (name.ends_with("updates_per_step")) updates_per_step = std::max(updates_per_step, std::stod(value));
    if (name.ends_with("batch")) batch = std::max(batch, std::stod(value));
  }
  const agents::AgentStats restored = session->published_stats().agent;
  const double owed = static_cast<double>(restored.env_steps + 1) * updates_per_step - static_cast<double>(restored.gradient_steps);
  if (owed > kMaxOwedSteps || batch > kMaxBatch || agents::estimated_memory_bytes(spec) > kMaxLearningBytes) {
    session->configure({{"learning", false}}, "fuzz");
  }
  const std::vector<double> obs(static_cast<std::size_t>(spec.obs_dim), 0.1);
  const agents::Action action = session->act_batch(obs, 1, true, false).front();
  // One transition, learned inline (a sync session): the owed gradient steps sample the
  // restored replay.
  session->learn({obs, action, 0.5, obs, false, false});
  session->act_batch(obs, 1, false, false);
  return 0;
}
