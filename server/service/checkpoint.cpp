#include "service/checkpoint.h"

#include <sys/stat.h>

#include <chrono>
#include <ctime>
#include <set>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "service/sized_state.h"

namespace tcrl::service {
namespace {

std::filesystem::path temporary_path(const std::filesystem::path& state_dir, const std::string& session_id) {
  return state_dir / (session_id + ".ckpt.tmp");
}

void remove_if_there(const std::filesystem::path& file) {
  std::error_code ec;
  std::filesystem::remove(file, ec);
  if (ec) throw CheckpointError("cannot remove " + file.string() + ": " + ec.message());
}

void rename_or_throw(const std::filesystem::path& from, const std::filesystem::path& to) {
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  if (ec) throw CheckpointError("cannot rename " + from.string() + " to " + to.string() + ": " + ec.message());
}

std::chrono::system_clock::time_point modified_at(const std::filesystem::path& file) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return std::chrono::system_clock::now();
  return std::chrono::system_clock::time_point(std::chrono::seconds(st.st_mtim.tv_sec) +
                                                std::chrono::nanoseconds(st.st_mtim.tv_nsec));
}

std::string timestamp() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y%m%dT%H%M%SZ", &utc);
  return text;
}

// Restores one session from file into the registry. Throws CheckpointError when the file
// cannot be read or trusted; std::runtime_error (an unsupported format) or
// proto::ProtocolError (not admitted) otherwise.
void restore_one(const std::filesystem::path& file, const std::string& id, SessionRegistry& registry) {
  auto session = read_checkpoint(file, registry.learn_mode());
  if (session->info().id != id) throw CheckpointError(file.string() + " holds session " + session->info().id);
  registry.adopt(session);
  spdlog::info("restored session {} ({}, {} env steps) from {}", session->info().id, session->info().spec.algo,
               session->env_steps(), file.filename().string());
}

}  // namespace

std::filesystem::path checkpoint_path(const std::filesystem::path& state_dir, const std::string& session_id) {
  return state_dir / (session_id + ".ckpt");
}

std::filesystem::path previous_checkpoint_path(const std::filesystem::path& state_dir, const std::string& session_id) {
  return state_dir / (session_id + ".ckpt.prev");
}

std::filesystem::path closed_dir(const std::filesystem::path& state_dir) { return state_dir / "closed"; }

std::filesystem::path write_checkpoint(const std::filesystem::path& state_dir, const std::string& session_id,
                                       const SessionSnapshot& snapshot) {
  std::error_code ec;
  std::filesystem::create_directories(state_dir, ec);
  if (ec) throw CheckpointError("cannot create " + state_dir.string() + ": " + ec.message());
  const auto file = checkpoint_path(state_dir, session_id);
  const auto tmp = temporary_path(state_dir, session_id);
  try {
    write_checkpoint_file(tmp, kCheckpointFormat, snapshot.metadata_json, snapshot.state);
    if (std::filesystem::exists(file)) rename_or_throw(file, previous_checkpoint_path(state_dir, session_id));
    rename_or_throw(tmp, file);
  } catch (...) {
    std::filesystem::remove(tmp, ec);  // the old checkpoints stay as they were
    throw;
  }
  sync_directory(state_dir);
  return file;
}

std::filesystem::path save_session(const std::filesystem::path& state_dir, Session& session) {
  SessionSnapshot snapshot = session.snapshot();
  try {
    const auto file = write_checkpoint(state_dir, session.info().id, snapshot);
    session.record_checkpoint(snapshot, file.string());
    release_pages(snapshot.state);
    return file;
  } catch (const std::exception& e) {
    release_pages(snapshot.state);
    session.book().record_checkpoint_failure(e.what());
    throw;
  }
}

void remove_checkpoint(const std::filesystem::path& state_dir, const std::string& session_id) {
  remove_if_there(checkpoint_path(state_dir, session_id));
  remove_if_there(previous_checkpoint_path(state_dir, session_id));
  remove_if_there(temporary_path(state_dir, session_id));
  if (std::filesystem::exists(state_dir)) sync_directory(state_dir);
}

std::filesystem::path retire_session(const std::filesystem::path& state_dir, const std::string& session_id,
                                     const SessionSnapshot& snapshot) {
  const auto kept = write_checkpoint(closed_dir(state_dir), session_id, snapshot);
  remove_if_there(previous_checkpoint_path(closed_dir(state_dir), session_id));  // one kept state per closed session
  try {
    remove_checkpoint(state_dir, session_id);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(kept, ec);  // still live: nothing changed
    throw;
  }
  return kept;
}

std::shared_ptr<Session> read_checkpoint(const std::filesystem::path& file, LearnMode mode) {
  CheckpointFileReader reader(file);
  const std::uint64_t format = reader.format();
  if (format < kOldestCheckpointFormat || format > kCheckpointFormat) {
    throw std::runtime_error(file.string() + " has checkpoint format " + std::to_string(format) + ", this server reads " +
                             std::to_string(kOldestCheckpointFormat) + " to " + std::to_string(kCheckpointFormat) +
                             (format == 1 ? " (format 1 was written by tcrl 0.1, whose defaults and generators differ)" : ""));
  }
  try {
    const SessionRecord record = parse_record(reader.metadata());
    const std::string& id = record.info.id;
    if (id.size() != 16 || id.find_first_not_of("0123456789abcdef") != std::string::npos) {
      throw CheckpointError(file.string() + " names session \"" + id.substr(0, 64) +
                            "\", which is not a session id (16 hex digits)");
    }
    auto session = std::make_shared<Session>(record.info, mode);
    nn::StateReader state_reader(reader.state(), format);
    session->load_state(state_reader, record);
    reader.check_state_consumed();
    session->record_restore(modified_at(file), file.string());
    return session;
  } catch (const CheckpointError&) {
    throw;
  } catch (const std::exception& e) {
    throw CheckpointError(file.string() + " does not hold a session this server can rebuild: " + e.what());
  }
}

std::string restoring_owner(const std::filesystem::path& state_dir, const std::string& session_id) {
  for (const auto& file : {checkpoint_path(state_dir, session_id), previous_checkpoint_path(state_dir, session_id)}) {
    const std::string metadata = unverified_metadata(file);
    if (metadata.empty()) continue;
    try {
      const auto meta = nlohmann::json::parse(metadata);
      const auto owner = meta.find("owner");
      return owner != meta.end() && owner->is_string() ? owner->get<std::string>() : std::string();
    } catch (const std::exception&) {
      continue;
    }
  }
  return {};
}

std::vector<std::string> sessions_to_restore(const std::filesystem::path& state_dir) {
  std::filesystem::create_directories(state_dir);
  std::set<std::string> ids;  // each session once, whichever of its files there are
  for (const auto& entry : std::filesystem::directory_iterator(state_dir)) {
    const std::string name = entry.path().filename().string();
    const auto ends_with = [&](const std::string& suffix) {
      return name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
    };
    if (ends_with(".ckpt.tmp")) {
      spdlog::warn("removing {}: a checkpoint write that was interrupted (the checkpoints before it are intact)",
                   entry.path().string());
      std::error_code ec;
      std::filesystem::remove(entry.path(), ec);
    } else if (ends_with(".ckpt")) {
      ids.insert(name.substr(0, name.size() - 5));
    } else if (ends_with(".ckpt.prev")) {
      ids.insert(name.substr(0, name.size() - 10));
    }
  }
  return {ids.begin(), ids.end()};
}

bool restore_session(const std::filesystem::path& state_dir, const std::string& id, SessionRegistry& registry) {
  const auto newest = checkpoint_path(state_dir, id);
  const auto previous = previous_checkpoint_path(state_dir, id);
  auto skip = [&](const std::filesystem::path& file, const std::exception& e) {
    spdlog::error("skipping checkpoint {}: {}; it is left in place", file.string(), e.what());
    return false;
  };
  if (std::filesystem::exists(newest)) {
    try {
      restore_one(newest, id, registry);
      return true;
    } catch (const CheckpointError& e) {
      if (!std::filesystem::exists(previous)) return skip(newest, e);
      // Set aside, or the next checkpoint would make it the previous one in place of a good one.
      const auto aside = state_dir / (id + ".ckpt.unreadable-" + timestamp());
      spdlog::error("checkpoint {} cannot be used ({}); it is kept as {} and the previous checkpoint is used",
                    newest.string(), e.what(), aside.filename().string());
      std::error_code ec;
      std::filesystem::rename(newest, aside, ec);
      if (ec) {
        spdlog::error("cannot rename {}: {}; session {} is not restored", newest.string(), ec.message(), id);
        return false;
      }
    } catch (const std::exception& e) {  // not admitted, or a format this server does not read
      return skip(newest, e);
    }
  }
  try {
    restore_one(previous, id, registry);
    return true;
  } catch (const std::exception& e) {
    return skip(previous, e);
  }
}

}  // namespace tcrl::service
