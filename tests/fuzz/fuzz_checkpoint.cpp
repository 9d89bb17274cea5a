// libFuzzer target: any bytes as a checkpoint file, given a valid CRC (so mutations reach
// the parser rather than stop at the checksum). Restoring must either refuse the file with
// an exception or give a session that acts and learns without crashing, reading out of
// bounds or leaking.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <spdlog/spdlog.h>
#include <zlib.h>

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
  const std::vector<double> obs(static_cast<std::size_t>(spec.obs_dim), 0.1);
  const agents::Action action = session->act_batch(obs, 1, true, false).front();
  // One transition, learned inline (a sync session): the owed gradient steps sample the
  // restored replay.
  session->learn({obs, action, 0.5, obs, false, false});
  session->act_batch(obs, 1, false, false);
  return 0;
}
