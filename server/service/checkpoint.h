// Session checkpoints in a state dir: one file per session, <id>.ckpt, written to a
// temporary file, flushed and renamed, so a crash leaves the old checkpoint or the new
// one, never half of one. Layout: "TCRLCKPT" magic, the format number, the metadata JSON,
// the binary learning state, then a CRC-32 of everything before it. A closed session's
// last checkpoint is kept aside in <state dir>/closed/<id>.ckpt, which restores skip:
// moving it back into the state dir brings the session back at the next start.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "service/session_registry.h"

namespace tcrl::service {

// Writes a snapshot of the session with this id; returns the file written. Throws
// std::runtime_error when the dir cannot be written.
std::filesystem::path write_checkpoint(const std::filesystem::path& state_dir, const std::string& session_id,
                                       const SessionSnapshot& snapshot);
// Snapshots the session, then writes it.
std::filesystem::path save_session(const std::filesystem::path& state_dir, Session& session);
// Removes the session's checkpoint, if it has one.
void remove_checkpoint(const std::filesystem::path& state_dir, const std::string& session_id);
// Where closed sessions' checkpoints are kept.
std::filesystem::path closed_dir(const std::filesystem::path& state_dir);
// A closed session: writes its snapshot into closed_dir() and then removes its live
// checkpoint; returns the kept file.
std::filesystem::path retire_session(const std::filesystem::path& state_dir, const std::string& session_id,
                                     const SessionSnapshot& snapshot);

// Rebuilds a session from its checkpoint. Throws std::runtime_error on a truncated or
// corrupt file (CRC), another format, or state that does not fit its own config.
std::shared_ptr<Session> read_checkpoint(const std::filesystem::path& file);

// Adopts every readable checkpoint in state_dir (creating the dir if needed); a bad one is
// logged and left where it is. Returns how many sessions came back.
std::size_t restore_sessions(const std::filesystem::path& state_dir, SessionRegistry& registry);

}  // namespace tcrl::service
