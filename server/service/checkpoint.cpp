#include "service/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <zlib.h>

namespace tcrl::service {
namespace {

constexpr char kMagic[] = "TCRLCKPT";
// Format 2: one generator per random stream, the owed target copy, and the effective
// config. Format 1 (tcrl 0.1) had one training generator and only the explicit settings.
// kCheckpointFormat (session.h): 3 added the input scaling state; 4 dropped the generator
// of the agents' own policy copy. 2 and 3 are still read.
constexpr std::uint64_t kFormat = kCheckpointFormat;
constexpr std::uint64_t kOldestReadFormat = 2;

std::uint32_t crc_of(const std::string& bytes) {
  return static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

void fsync_path(const std::filesystem::path& p, int flags) {
  const int fd = ::open(p.c_str(), flags);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

agents::SettingValue setting_from_json(const std::string& key, const nlohmann::json& v) {
  if (v.is_boolean()) return v.get<bool>();
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) return v.get<std::string>();
  if (v.is_array()) return v.get<std::vector<double>>();
  throw std::runtime_error("checkpoint's config." + key + " has an unsupported type");
}

}  // namespace

std::filesystem::path write_checkpoint(const std::filesystem::path& state_dir, const std::string& session_id,
                                       const SessionSnapshot& snapshot) {
  std::ostringstream body;
  nn::StateWriter writer(body);
  body.write(kMagic, 8);
  writer.u64(kFormat);
  writer.bytes(snapshot.metadata_json);
  writer.bytes(snapshot.state);
  std::string bytes = body.str();
  const std::uint32_t crc = crc_of(bytes);
  bytes.append(reinterpret_cast<const char*>(&crc), sizeof crc);

  std::filesystem::create_directories(state_dir);
  const auto file = state_dir / (session_id + ".ckpt");
  const auto tmp = state_dir / (session_id + ".ckpt.tmp");
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fsync_path(tmp, O_RDONLY);
  std::filesystem::rename(tmp, file);
  fsync_path(state_dir, O_RDONLY | O_DIRECTORY);
  return file;
}

std::filesystem::path save_session(const std::filesystem::path& state_dir, Session& session) {
  return write_checkpoint(state_dir, session.info().id, session.snapshot());
}

void remove_checkpoint(const std::filesystem::path& state_dir, const std::string& session_id) {
  std::filesystem::remove(state_dir / (session_id + ".ckpt"));
}

std::filesystem::path closed_dir(const std::filesystem::path& state_dir) { return state_dir / "closed"; }

std::filesystem::path retire_session(const std::filesystem::path& state_dir, const std::string& session_id,
                                     const SessionSnapshot& snapshot) {
  const auto kept = write_checkpoint(closed_dir(state_dir), session_id, snapshot);
  remove_checkpoint(state_dir, session_id);
  fsync_path(state_dir, O_RDONLY | O_DIRECTORY);
  return kept;
}

std::shared_ptr<Session> read_checkpoint(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (bytes.size() < 8 + 8 + 4 || bytes.compare(0, 8, kMagic) != 0) {
    throw std::runtime_error(file.string() + " is not a tcrl checkpoint");
  }
  std::uint32_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 4, 4);
  if (crc_of(bytes.substr(0, bytes.size() - 4)) != stored) {
    throw std::runtime_error(file.string() + " is corrupt (CRC mismatch)");
  }
  std::istringstream body(bytes.substr(8, bytes.size() - 12));
  nn::StateReader reader(body);
  const std::uint64_t format = reader.u64();
  if (format < kOldestReadFormat || format > kFormat) {
    throw std::runtime_error(file.string() + " has checkpoint format " + std::to_string(format) + ", this server reads " +
                             std::to_string(kOldestReadFormat) + " to " + std::to_string(kFormat) +
                             (format == 1 ? " (format 1 was written by tcrl 0.1, whose defaults and generators differ)" : ""));
  }
  const std::string metadata = reader.bytes(std::size_t{1} << 28);
  const auto meta = nlohmann::json::parse(metadata);

  SessionInfo info;
  info.id = meta.at("session").get<std::string>();
  info.name = meta.at("name").get<std::string>();
  info.spec.algo = meta.at("algo").get<std::string>();
  info.spec.obs_dim = meta.at("obs_dim").get<int>();
  info.spec.action.n = meta.at("action").at("n").get<int>();
  info.spec.action.low = meta.at("action").at("low").get<std::vector<float>>();
  info.spec.action.high = meta.at("action").at("high").get<std::vector<float>>();
  info.spec.seed = meta.at("seed").get<std::uint64_t>();
  // The agent is rebuilt from every setting it had, not from today's defaults.
  for (const auto& [key, value] : meta.at("effective_config").items()) {
    info.spec.settings[key] = setting_from_json(key, value);
  }

  auto session = std::make_shared<Session>(std::move(info));
  std::istringstream state(reader.bytes());
  nn::StateReader state_reader(state, format);
  session->load_state(state_reader, metadata);
  return session;
}

std::size_t restore_sessions(const std::filesystem::path& state_dir, SessionRegistry& registry) {
  std::filesystem::create_directories(state_dir);
  std::size_t restored = 0;
  for (const auto& entry : std::filesystem::directory_iterator(state_dir)) {
    if (entry.path().extension() != ".ckpt") continue;
    try {
      auto session = read_checkpoint(entry.path());
      registry.adopt(session);
      ++restored;
      spdlog::info("restored session {} ({}, {} env steps)", session->info().id, session->info().spec.algo,
                   session->env_steps());
    } catch (const std::exception& e) {
      spdlog::error("skipping checkpoint {}: {}", entry.path().string(), e.what());
    }
  }
  return restored;
}

}  // namespace tcrl::service
