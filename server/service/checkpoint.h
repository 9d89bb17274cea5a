// Session checkpoints in a state dir. Per session: <id>.ckpt, the newest, and
// <id>.ckpt.prev, the one before it. A new checkpoint is written to <id>.ckpt.tmp, flushed,
// and only then takes the newest's place (the newest becoming the previous), so a crash or
// a full disk leaves the last two good checkpoints as they were. A closed session's last
// checkpoint is kept aside in <state dir>/closed/<id>.ckpt, which restores skip: moving it
// back into the state dir brings the session back at the next start. The file layout is
// checkpoint_file.h's.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "service/checkpoint_file.h"
#include "service/session_registry.h"

namespace tcrl::service {

std::filesystem::path checkpoint_path(const std::filesystem::path& state_dir, const std::string& session_id);
std::filesystem::path previous_checkpoint_path(const std::filesystem::path& state_dir, const std::string& session_id);
// Where closed sessions' checkpoints are kept.
std::filesystem::path closed_dir(const std::filesystem::path& state_dir);

// Writes a snapshot of the session with this id as its newest checkpoint; returns the file.
// Throws CheckpointError naming the file and the system's reason; the session's existing
// checkpoints are then untouched and no temporary is left.
std::filesystem::path write_checkpoint(const std::filesystem::path& state_dir, const std::string& session_id,
                                       const SessionSnapshot& snapshot);
// Snapshots the session, writes it and records it in the session's checkpoint status.
std::filesystem::path save_session(const std::filesystem::path& state_dir, Session& session);
// Removes the session's checkpoints (newest, previous and any temporary).
void remove_checkpoint(const std::filesystem::path& state_dir, const std::string& session_id);
// A closed session: writes its snapshot into closed_dir() and then removes its live
// checkpoints; returns the kept file. Throws CheckpointError, having changed nothing.
std::filesystem::path retire_session(const std::filesystem::path& state_dir, const std::string& session_id,
                                     const SessionSnapshot& snapshot);

// Rebuilds a session from its checkpoint. Throws CheckpointError on a truncated or corrupt
// file or one whose contents do not fit (every value is checked as if it came from the
// network), std::runtime_error on an unsupported format. The session learns as mode says.
std::shared_ptr<Session> read_checkpoint(const std::filesystem::path& file, LearnMode mode);

// The sessions state_dir holds checkpoints of (creating the dir if needed), after removing
// the temporaries of interrupted writes.
// Who a session in the state dir belongs to, from its newest readable checkpoint's
// metadata without verifying it: for showing a session still being restored to its owner
// only. Empty when unknown (or the session was made without CURVE).
std::string restoring_owner(const std::filesystem::path& state_dir, const std::string& session_id);

std::vector<std::string> sessions_to_restore(const std::filesystem::path& state_dir);
// Adopts one session from its newest readable checkpoint; false when none could be used. A
// newest one that cannot be read while a previous one exists is reported and renamed aside
// (<id>.ckpt.unreadable-<time>, never deleted), and the previous one is used; a checkpoint
// of a format this server does not read, or a session the memory limits do not admit, is
// reported and left in place.
bool restore_session(const std::filesystem::path& state_dir, const std::string& id, SessionRegistry& registry);

}  // namespace tcrl::service
