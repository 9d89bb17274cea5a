// tcrl-server's Prometheus metrics, served at http://HOST:PORT/metrics (--metrics-endpoint,
// service/metrics_http.h): requests by op and code with their handling time, sessions and
// actor streams, each session's learning (label session, with algo and name; left out with
// per_session off), and the process's memory.
// Session values are read at each scrape from what the sessions publish, never waiting for
// a learner's turn; request counts are updated by the network thread.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <utility>

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include "service/metrics_http.h"
#include "service/session_registry.h"

namespace tcrl::service {

class Metrics {
 public:
  // Serves /metrics at bind_address (HOST:PORT; port 0 picks a free one); with token, only
  // to requests that bring it (Authorization: Bearer). Throws std::runtime_error when it
  // cannot listen there.
  Metrics(const std::string& bind_address, const SessionRegistry& registry, bool per_session = true,
          std::string token = {});
  ~Metrics();
  Metrics(const Metrics&) = delete;
  Metrics& operator=(const Metrics&) = delete;

  // The address scrapers use: http://HOST:PORT/metrics, the port resolved.
  std::string url() const;

  // Network thread: one request handled in seconds; code is "ok", an error code, or
  // "deferred" (its reply comes later through the mailbox: a step waiting for the learner,
  // a save or close being written).
  void count_request(const std::string& op, const std::string& code, double seconds);
  // Network thread: a request answered with nothing (reason "reserved_routing_id": its
  // connection declared a routing id of libzmq's own form), and a reply not sent (reason
  // "unread": its peer had --max-unread-replies unread, or was gone; "connection_changed":
  // a reply that came later found its routing id on another connection than its request's).
  void count_unanswered(const std::string& reason);
  void count_dropped_reply(const std::string& reason);

 private:
  std::string host_;
  std::shared_ptr<prometheus::Registry> requests_;
  prometheus::Family<prometheus::Counter>& requests_total_;
  prometheus::Family<prometheus::Histogram>& request_seconds_;
  prometheus::Family<prometheus::Counter>& unanswered_total_;
  prometheus::Family<prometheus::Counter>& dropped_replies_total_;
  std::map<std::pair<std::string, std::string>, prometheus::Counter*> counters_;
  std::map<std::string, prometheus::Histogram*> histograms_;
  std::shared_ptr<prometheus::Collectable> sessions_;
  std::unique_ptr<MetricsHttp> http_;  // last: stops serving before the rest goes
};

}  // namespace tcrl::service
