#include "service/session_record.h"

#include <cmath>
#include <stdexcept>
#include <variant>

#include <nlohmann/json.hpp>

namespace tcrl::service {
namespace {

agents::SettingValue setting_from_json(const std::string& key, const nlohmann::json& v) {
  if (v.is_boolean()) return v.get<bool>();
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) return v.get<std::string>();
  if (v.is_array()) return v.get<std::vector<double>>();
  throw std::runtime_error("checkpoint's config." + key + " has an unsupported type");
}

// [return, length, env steps, time, actor]: compact, for 10 000 of them.
nlohmann::json episode_json(const EpisodeRecord& e) { return {e.episode_return, e.length, e.env_steps, e.time, e.actor}; }

EpisodeRecord episode_from_json(const nlohmann::json& e, std::int64_t env_steps) {
  EpisodeRecord record{e.at(0).get<double>(), e.at(1).get<std::int64_t>(), e.at(2).get<std::int64_t>(),
                       e.at(3).get<double>(), e.at(4).get<std::string>()};
  if (!std::isfinite(record.episode_return) || record.length < 0 || record.env_steps < -1 ||
      record.env_steps > env_steps || !std::isfinite(record.time) || record.time < 0) {
    throw std::runtime_error("the checkpoint's episode history holds an impossible entry");
  }
  return record;
}

// [time, env steps, client, [[name, from, to], ...]].
nlohmann::json config_change_json(const ConfigChange& c) {
  nlohmann::json changes = nlohmann::json::array();
  for (const SettingChange& change : c.changes) changes.push_back({change.name, change.from, change.to});
  return {c.time, c.env_steps, c.client, changes};
}

ConfigChange config_change_from_json(const nlohmann::json& c) {
  ConfigChange change{c.at(0).get<double>(), c.at(1).get<std::int64_t>(), c.at(2).get<std::string>(), {}};
  for (const auto& s : c.at(3)) {
    change.changes.push_back({s.at(0).get<std::string>(), s.at(1).get<std::string>(), s.at(2).get<std::string>()});
  }
  return change;
}

}  // namespace

std::string record_json(const SessionRecord& record) {
  const agents::AgentSpec& spec = record.info.spec;
  nlohmann::json settings = nlohmann::json::object();
  for (const auto& [key, value] : spec.settings) {
    std::visit([&, k = key](const auto& v) { settings[k] = v; }, value);
  }
  nlohmann::json effective = nlohmann::json::object();
  for (const auto& [name, value] : record.effective_config) effective[name] = value;
  nlohmann::json configured = nlohmann::json::array();
  for (const ConfigChange& c : record.configured) configured.push_back(config_change_json(c));
  nlohmann::json history = nlohmann::json::array();
  for (const EpisodeRecord& e : record.history) history.push_back(episode_json(e));
  nlohmann::json json{{"format", kCheckpointFormat},
                      {"session", record.info.id},
                      {"name", record.info.name},
                      {"owner", record.info.owner},
                      {"algo", spec.algo},
                      {"obs_dim", spec.obs_dim},
                      {"action", {{"n", spec.action.n}, {"low", spec.action.low}, {"high", spec.action.high}}},
                      {"seed", spec.seed},
                      {"config", settings},
                      {"effective_config", effective},
                      {"env_steps", record.env_steps},
                      {"episodes", record.episodes},
                      {"created_at", record.created_at},
                      {"last_active_at", record.last_active_at},
                      {"history", history},
                      {"configured", configured}};
  if (record.smoothed_losses) json["smoothed_losses"] = {record.smoothed_losses->first, record.smoothed_losses->second};
  if (!record.guards.empty()) json["guards"] = record.guards;
  if (!record.stream_steps.empty()) json["stream_steps"] = record.stream_steps;
  for (const auto& [name, source] : record.import_sources) {
    json["import_sources"][name] = {{"rows", source.rows}, {"verified_rows", source.verified_rows},
                                    {"digest", source.digest}, {"import", source.import_id},
                                    {"last_at", source.last_at}};
  }
  write_counters(json, record.counters);
  if (record.kept_best.round) {
    json["kept_best"] = {{"round", round_json(*record.kept_best.round)}, {"acting", record.kept_best.acting}};
  }
  return json.dump();
}

SessionRecord parse_record(const std::string& metadata) {
  const auto meta = nlohmann::json::parse(metadata);
  SessionRecord record;
  SessionInfo& info = record.info;
  info.id = meta.at("session").get<std::string>();
  info.name = meta.at("name").get<std::string>();
  info.owner = meta.value("owner", std::string());  // formats before 5 have none
  info.spec.algo = meta.at("algo").get<std::string>();
  info.spec.obs_dim = meta.at("obs_dim").get<int>();
  info.spec.action.n = meta.at("action").at("n").get<int>();
  info.spec.action.low = meta.at("action").at("low").get<std::vector<float>>();
  info.spec.action.high = meta.at("action").at("high").get<std::vector<float>>();
  info.spec.seed = meta.at("seed").get<std::uint64_t>();
  for (const auto& [key, value] : meta.at("effective_config").items()) {
    info.spec.settings[key] = setting_from_json(key, value);
  }
  // An mpc session written before model_order existed learned the order-2 model.
  if (info.spec.algo == "mpc" && !meta.at("effective_config").contains("model_order")) {
    info.spec.settings["model_order"] = std::string("2");
  }

  record.env_steps = meta.at("env_steps").get<std::int64_t>();
  record.episodes = meta.at("episodes").get<std::int64_t>();
  if (meta.contains("history")) {  // format 5
    for (const auto& e : meta.at("history")) record.history.push_back(episode_from_json(e, record.env_steps));
    record.created_at = meta.at("created_at").get<double>();
    record.last_active_at = meta.at("last_active_at").get<double>();
  } else {  // returns only; when the session was made is not known either
    for (double r : meta.at("returns").get<std::vector<double>>()) record.history.push_back({r, 0, -1, 0.0, ""});
  }
  for (const auto& c : meta.value("configured", nlohmann::json::array())) {  // format 6
    record.configured.push_back(config_change_from_json(c));
  }
  if (const auto losses = meta.find("smoothed_losses"); losses != meta.end()) {
    const double td = losses->at(0).get<double>(), tc = losses->at(1).get<double>();
    if (!std::isfinite(td) || !std::isfinite(tc) || td < 0 || tc < 0) {
      throw std::runtime_error("the checkpoint's smoothed losses are not finite non-negative numbers");
    }
    record.smoothed_losses = std::pair{td, tc};
  }
  record.counters = read_counters(meta, record.env_steps);
  if (const auto guards = meta.find("guards"); guards != meta.end()) {
    try {
      parse_guards(*guards, info.spec.obs_dim, info.spec.action);  // checked here; the session reads them again
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("the checkpoint's guard rails do not fit the session: ") + e.what());
    }
    record.guards = *guards;
  }
  if (const auto streams = meta.find("stream_steps"); streams != meta.end()) {
    record.stream_steps = streams->get<std::map<std::string, std::int64_t>>();
    std::int64_t total = 0;
    for (const auto& [actor, n] : record.stream_steps) {
      if (n < 0 || actor.size() > 128) throw std::runtime_error("the checkpoint's stream counts are impossible");
      total += n;
    }
    if (record.stream_steps.size() > kMaxKeptStreamCounts || total > record.env_steps) {
      throw std::runtime_error("the checkpoint's stream counts are impossible");
    }
  }
  if (const auto sources = meta.find("import_sources"); sources != meta.end()) {
    std::int64_t total = 0;
    for (const auto& [name, s] : sources->items()) {
      ImportSource source{s.at("rows").get<std::int64_t>(), s.at("verified_rows").get<std::int64_t>(),
                          s.at("digest").get<std::string>(), s.at("import").get<std::string>(),
                          s.at("last_at").get<double>()};
      if (name.empty() || name.size() > 256 || source.verified_rows < 0 || source.verified_rows > source.rows ||
          source.digest.size() > 128 || source.import_id.size() > 64 || !std::isfinite(source.last_at)) {
        throw std::runtime_error("the checkpoint's import sources are impossible");
      }
      total += source.rows;
      record.import_sources[name] = std::move(source);
    }
    if (record.import_sources.size() > kMaxImportSources || total > record.env_steps) {
      throw std::runtime_error("the checkpoint's import sources are impossible");
    }
  }
  if (const auto kept = meta.find("kept_best"); kept != meta.end()) {
    record.kept_best = {round_from_json(kept->at("round"), record.env_steps), kept->at("acting").get<bool>()};
    if (record.counters.evaluation.rounds == 0) throw std::runtime_error("the checkpoint keeps a best policy of no evaluation round");
  }
  if (record.configured.size() > kMaxKeptConfigChanges) {
    throw std::runtime_error("the checkpoint holds too many configure records");
  }
  if (record.history.size() > kMaxKeptEpisodes || static_cast<std::int64_t>(record.history.size()) > record.episodes) {
    throw std::runtime_error("the checkpoint holds " + std::to_string(record.history.size()) +
                             " episodes of history for " + std::to_string(record.episodes) + " episodes");
  }
  return record;
}

}  // namespace tcrl::service
