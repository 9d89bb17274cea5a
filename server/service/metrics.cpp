#include "service/metrics.h"

#include <unistd.h>

#include <chrono>
#include <fstream>

#include <prometheus/collectable.h>
#include <prometheus/metric_family.h>
#include <prometheus/text_serializer.h>

namespace tcrl::service {
namespace {

using prometheus::ClientMetric;
using prometheus::MetricFamily;
using prometheus::MetricType;

// Request handling times: 5 µs to 10 s.
const prometheus::Histogram::BucketBoundaries kRequestBuckets = {5e-6, 1e-5, 2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3,
                                                                 1e-2, 2e-2, 5e-2, 0.1,  0.2,  0.5,  1.0,  10.0};

// One family, filled metric by metric.
struct FamilyBuilder {
  MetricFamily family;
  FamilyBuilder(std::string name, std::string help, MetricType type) { family = {std::move(name), std::move(help), type, {}}; }
  void add(double value, std::vector<ClientMetric::Label> labels = {}) {
    ClientMetric m;
    m.label = std::move(labels);
    if (family.type == MetricType::Counter) {
      m.counter.value = value;
    } else {
      m.gauge.value = value;
    }
    family.metric.push_back(std::move(m));
  }
};

// Resident and virtual memory of this process, from /proc/self/statm (in pages).
std::pair<double, double> process_memory_bytes() {
  std::ifstream statm("/proc/self/statm");
  double size_pages = 0, resident_pages = 0;
  statm >> size_pages >> resident_pages;
  const double page = static_cast<double>(::sysconf(_SC_PAGESIZE));
  return {resident_pages * page, size_pages * page};
}

// The per-session and server-wide gauges, read from the registry at each scrape.
class SessionCollector : public prometheus::Collectable {
 public:
  SessionCollector(const SessionRegistry& registry, bool per_session) : registry_(registry), per_session_(per_session) {}

  std::vector<MetricFamily> Collect() const override {
    FamilyBuilder sessions("tcrl_sessions", "Sessions open on the server", MetricType::Gauge);
    FamilyBuilder streams("tcrl_actor_streams", "Actor streams of all sessions", MetricType::Gauge);
    FamilyBuilder env_steps("tcrl_env_steps_total", "Transitions the session learned from", MetricType::Counter);
    FamilyBuilder gradient_steps("tcrl_gradient_steps_total", "Gradient steps the session's learner took",
                                 MetricType::Counter);
    FamilyBuilder applied("tcrl_applied_action_steps_total",
                          "Transitions learned with the action the plant received (a step's applied_action)",
                          MetricType::Counter);
    FamilyBuilder agreed("tcrl_applied_action_agreed_total",
                         "Of those, the ones the session's own proposal agreed with", MetricType::Counter);
    FamilyBuilder clipped("tcrl_guard_clipped_total", "Steps whose continuous action the guard rails brought inside a limit",
                          MetricType::Counter);
    FamilyBuilder held("tcrl_guard_held_total", "Discrete changes the guard rails held back or limited",
                       MetricType::Counter);
    FamilyBuilder fallback_steps("tcrl_fallback_steps_total",
                                 "Steps answered fallback: the plant's own controller acted", MetricType::Counter);
    FamilyBuilder evaluation_rounds("tcrl_evaluation_rounds_total", "Evaluation rounds the session's actors ended",
                                    MetricType::Counter);
    FamilyBuilder evaluation_last("tcrl_evaluation_return_mean", "Mean return of the session's last evaluation round",
                                  MetricType::Gauge);
    FamilyBuilder kept_best("tcrl_kept_best_return_mean", "Evaluation mean return of the session's kept best policy",
                            MetricType::Gauge);
    FamilyBuilder episodes("tcrl_episodes_total", "Episodes the session's actors finished", MetricType::Counter);
    FamilyBuilder last_return("tcrl_episode_return", "Return of the session's last finished episode",
                              MetricType::Gauge);
    FamilyBuilder mean_return("tcrl_episode_return_mean100", "Mean return of the session's last 100 episodes",
                              MetricType::Gauge);
    FamilyBuilder td_loss("tcrl_td_loss", "TD (critic) loss, averaged over the last ~100 gradient steps",
                          MetricType::Gauge);
    FamilyBuilder tc_loss("tcrl_tc_loss", "TC loss, averaged over the last ~100 gradient steps (0 without TC)",
                          MetricType::Gauge);
    FamilyBuilder target_updates("tcrl_target_updates_total", "Target network updates performed",
                                 MetricType::Counter);
    FamilyBuilder skipped("tcrl_target_updates_skipped_total", "Target updates the TC gate refused",
                          MetricType::Counter);
    FamilyBuilder replay("tcrl_replay_size", "Transitions in the session's replay buffer", MetricType::Gauge);
    FamilyBuilder learning("tcrl_learning", "1 while the session learns, 0 once configure turned learning off",
                           MetricType::Gauge);
    FamilyBuilder lag("tcrl_learner_lag", "Transitions received that the session's learner has not taken yet",
                      MetricType::Gauge);
    FamilyBuilder act_ms("tcrl_act_milliseconds",
                         "Time of the session's last 1024 acts, by quantile (0.5, 0.99): a planning session's decisions",
                         MetricType::Gauge);
    FamilyBuilder checkpoint_age("tcrl_checkpoint_age_seconds", "Seconds since the session's last good checkpoint",
                                 MetricType::Gauge);
    FamilyBuilder resident("process_resident_memory_bytes", "Resident memory of tcrl-server", MetricType::Gauge);
    FamilyBuilder virtual_memory("process_virtual_memory_bytes", "Virtual memory of tcrl-server", MetricType::Gauge);

    const auto open = registry_.snapshot();
    double total_streams = 0;
    const auto now = std::chrono::system_clock::now();
    for (const auto& session : open) {
      if (!per_session_) {
        total_streams += static_cast<double>(session->streams().size());
        continue;
      }
      const SessionInfo& info = session->info();
      const std::vector<ClientMetric::Label> labels = {{"session", info.id}, {"algo", info.spec.algo}, {"name", info.name}};
      const SessionStatus status = session->status();
      const agents::AgentStats& agent = status.learner.agent;
      total_streams += static_cast<double>(status.actors);
      env_steps.add(static_cast<double>(status.env_steps), labels);
      gradient_steps.add(static_cast<double>(agent.gradient_steps), labels);
      episodes.add(static_cast<double>(status.episodes.episodes), labels);
      applied.add(static_cast<double>(status.counters.applied_actions.steps), labels);
      agreed.add(static_cast<double>(status.counters.applied_actions.agreed), labels);
      clipped.add(static_cast<double>(status.counters.guards.clipped), labels);
      held.add(static_cast<double>(status.counters.guards.held), labels);
      fallback_steps.add(static_cast<double>(status.counters.guards.fallback_steps), labels);
      evaluation_rounds.add(static_cast<double>(status.counters.evaluation.rounds), labels);
      if (status.counters.evaluation.last) evaluation_last.add(status.counters.evaluation.last->mean_return, labels);
      if (status.kept_best.round) kept_best.add(status.kept_best.round->mean_return, labels);
      if (status.episodes.last_return) last_return.add(*status.episodes.last_return, labels);
      if (status.episodes.mean_return_100) mean_return.add(*status.episodes.mean_return_100, labels);
      td_loss.add(status.learner.smoothed_td_loss, labels);
      tc_loss.add(status.learner.smoothed_tc_loss, labels);
      target_updates.add(static_cast<double>(agent.target_updates), labels);
      skipped.add(static_cast<double>(agent.skipped_target_updates), labels);
      replay.add(static_cast<double>(agent.replay_size), labels);
      learning.add(agent.learning ? 1.0 : 0.0, labels);
      lag.add(static_cast<double>(status.pending), labels);
      if (status.act_times.acts > 0) {
        for (const auto& [quantile, value] : {std::pair{"0.5", status.act_times.median_ms},
                                             std::pair{"0.99", status.act_times.p99_ms}}) {
          std::vector<ClientMetric::Label> with_quantile = labels;
          with_quantile.push_back({"quantile", quantile});
          act_ms.add(value, with_quantile);
        }
      }
      if (const auto written = status.checkpoint.written_at) {
        checkpoint_age.add(std::max(0.0, std::chrono::duration<double>(now - *written).count()), labels);
      }
    }
    sessions.add(static_cast<double>(open.size()));
    streams.add(total_streams);
    const auto [resident_bytes, virtual_bytes] = process_memory_bytes();
    resident.add(resident_bytes);
    virtual_memory.add(virtual_bytes);

    std::vector<MetricFamily> families;
    for (FamilyBuilder* f : {&sessions, &streams, &env_steps, &gradient_steps, &episodes, &applied, &agreed, &clipped, &held, &fallback_steps,
                             &evaluation_rounds, &evaluation_last, &kept_best, &last_return, &mean_return,
                             &td_loss, &tc_loss, &target_updates, &skipped, &replay, &learning, &lag, &act_ms, &checkpoint_age,
                             &resident, &virtual_memory}) {
      if (!f->family.metric.empty()) families.push_back(std::move(f->family));  // a family with no series says nothing
    }
    return families;
  }

 private:
  const SessionRegistry& registry_;
  const bool per_session_;
};

}  // namespace

Metrics::Metrics(const std::string& bind_address, const SessionRegistry& registry, bool per_session, std::string token)
    : host_(bind_address.substr(0, bind_address.rfind(':'))),
      requests_(std::make_shared<prometheus::Registry>()),
      requests_total_(prometheus::BuildCounter()
                          .Name("tcrl_requests_total")
                          .Help("Requests handled, by op and by reply code (ok, an error code, or deferred)")
                          .Register(*requests_)),
      request_seconds_(prometheus::BuildHistogram()
                           .Name("tcrl_request_duration_seconds")
                           .Help("Time the network thread took to handle a request, by op")
                           .Register(*requests_)),
      unanswered_total_(prometheus::BuildCounter()
                            .Name("tcrl_unanswered_requests_total")
                            .Help("Requests answered with nothing, by reason (reserved_routing_id: the connection "
                                  "declared a routing id of libzmq's own form)")
                            .Register(*requests_)),
      dropped_replies_total_(prometheus::BuildCounter()
                                 .Name("tcrl_dropped_replies_total")
                                 .Help("Replies not sent, by reason (unread: the client was not reading, or gone; "
                                       "connection_changed: the routing id had passed to another connection)")
                                 .Register(*requests_)),
      sessions_(std::make_shared<SessionCollector>(registry, per_session)) {
  auto body = [this](std::size_t refused_connections) {
    std::vector<prometheus::MetricFamily> families = requests_->Collect();
    for (auto& family : sessions_->Collect()) families.push_back(std::move(family));
    FamilyBuilder refused("tcrl_metrics_connections_closed_total",
                          "Connections to this endpoint closed to make room: their address, or all, held too many",
                          MetricType::Counter);
    refused.add(static_cast<double>(refused_connections));
    families.push_back(std::move(refused.family));
    return prometheus::TextSerializer().Serialize(families);
  };
  try {
    http_ = std::make_unique<MetricsHttp>(bind_address, std::move(body), std::move(token));
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot serve metrics on " + bind_address + ": " + e.what());
  }
}

Metrics::~Metrics() { http_.reset(); }

std::string Metrics::url() const { return "http://" + host_ + ":" + std::to_string(http_->port()) + "/metrics"; }

void Metrics::count_request(const std::string& op, const std::string& code, double seconds) {
  auto counter = counters_.find({op, code});
  if (counter == counters_.end()) {
    counter = counters_.emplace(std::make_pair(op, code), &requests_total_.Add({{"op", op}, {"code", code}})).first;
  }
  counter->second->Increment();
  auto histogram = histograms_.find(op);
  if (histogram == histograms_.end()) {
    histogram = histograms_.emplace(op, &request_seconds_.Add({{"op", op}}, kRequestBuckets)).first;
  }
  histogram->second->Observe(seconds);
}

void Metrics::count_unanswered(const std::string& reason) { unanswered_total_.Add({{"reason", reason}}).Increment(); }

void Metrics::count_dropped_reply(const std::string& reason) {
  dropped_replies_total_.Add({{"reason", reason}}).Increment();
}

}  // namespace tcrl::service
