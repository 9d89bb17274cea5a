// What a checkpoint's metadata says of a session, as plain data, and its JSON form. The
// learning state (nets, replay, generators, input statistics) is the checkpoint's bytes
// (service/checkpoint_file.h); this is everything else: who the session is, its counters,
// episode history and configure log.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "agents/agent_factory.h"
#include "service/guards.h"
#include "service/session_counters.h"
#include "agents/state_formats.h"

namespace tcrl::service {

// The checkpoint format this server writes, and the oldest it reads (what each added:
// agents/state_formats.h).
constexpr std::uint64_t kCheckpointFormat = agents::kFormatNewest;
constexpr std::uint64_t kOldestCheckpointFormat = agents::kFormatOldestRead;

// Kept episodes; older ones are still counted.
constexpr std::size_t kMaxKeptEpisodes = 10000;
// Kept configure ops, the latest.
constexpr std::size_t kMaxKeptConfigChanges = 100;

// Actor streams whose transition counts are kept; the longest idle are forgotten first.
constexpr std::size_t kMaxKeptStreamCounts = 256;

// What imports of a plant's history (observe with a source: tcrl import) brought from one
// source, so that a rerun, a retry or a restart goes on from what the session holds and
// sends nothing twice. The importer's digest covers the source's first verified_rows rows
// (a whole batch's end); rows past them came from a batch a checkpoint caught part way.
struct ImportSource {
  std::int64_t rows = 0;           // the source's first rows the session holds
  std::int64_t verified_rows = 0;  // of those, the ones digest covers
  std::string digest;              // the importer's, of rows [0, verified_rows); empty for none
  std::string import_id;           // the import run that sent its last batch
  double last_at = 0.0;            // Unix seconds of that batch
};
// Sources a session keeps; a new one beyond is refused.
constexpr std::size_t kMaxImportSources = 256;

struct SessionInfo {
  std::string id;
  std::string name;
  agents::AgentSpec spec;  // algo, obs_dim, action space, settings, seed
  std::string owner;       // the Z85 public key of the CURVE client that created it; empty without CURVE
};

// One finished episode, as stats' history reports it.
struct EpisodeRecord {
  double episode_return = 0.0;
  std::int64_t length = 0;      // its transitions
  std::int64_t env_steps = -1;  // the session's env steps when it ended; -1: unknown (restored from format < 5)
  double time = 0.0;            // Unix seconds when it ended; 0: unknown
  std::string actor;            // the actor stream it ran on
};

// One setting a configure changed, as text (the effective config's, before and after).
struct SettingChange {
  std::string name;
  std::string from;
  std::string to;
};

// One configure op, as stats and the checkpoint keep it.
struct ConfigChange {
  double time = 0.0;           // Unix seconds
  std::int64_t env_steps = 0;  // the session's env steps then
  std::string client;          // the name of the CURVE key that asked (its certificate's); empty without CURVE
  std::vector<SettingChange> changes;
};

using EffectiveConfig = std::vector<std::pair<std::string, std::string>>;

// The kept best policy's round, and whether the session acts with it (configure's
// rollback "acting") instead of with what it learns.
struct KeptBest {
  std::optional<EvaluationRound> round;
  bool acting = false;
};

struct SessionRecord {
  // Written: the settings it was created with. Read: its effective config (every setting,
  // defaults included), so the agent is rebuilt as it was even after a release changes a
  // default.
  SessionInfo info;
  EffectiveConfig effective_config;  // written only
  std::int64_t env_steps = 0;
  std::int64_t episodes = 0;
  // Unix seconds it was created and last fed or asked for actions; 0: unknown (format < 5).
  double created_at = 0.0;
  double last_active_at = 0.0;
  std::deque<EpisodeRecord> history;  // the last kMaxKeptEpisodes, oldest first
  std::deque<ConfigChange> configured;  // the last kMaxKeptConfigChanges, oldest first
  // The TD and TC losses averaged over the last ~100 gradient steps (stats' summary), so a
  // restart goes on with them; none before the first gradient step, or in a checkpoint
  // written before tcrl 1.0.
  std::optional<std::pair<double, double>> smoothed_losses;
  SessionCounters counters;
  nlohmann::json guards = nlohmann::json::object();  // the guard rails (service/guards.h); none before 1.0
  // The transitions each actor stream sent (the last kMaxKeptStreamCounts streams to step),
  // so that after a restart a client can be told how many of its steps were lost.
  std::map<std::string, std::int64_t> stream_steps;
  std::map<std::string, ImportSource> import_sources;  // by source name; none before 0.12
  KeptBest kept_best;           // the policy itself is in the learning state
};

// The metadata of format kCheckpointFormat.
std::string record_json(const SessionRecord& record);
// Reads the metadata of any format from kOldestCheckpointFormat on, and checks it as if it
// came from the network: throws std::runtime_error (or nlohmann::json's exceptions, which
// derive from std::exception) when a field is missing, of the wrong type or impossible.
SessionRecord parse_record(const std::string& metadata);

}  // namespace tcrl::service
