#include "service/durability.h"

#include <spdlog/spdlog.h>

#include "proto/error.h"

namespace tcrl::service {
namespace {

class OnDisk final : public Durability {
 public:
  OnDisk(CheckpointWriter& writer, SessionRegistry& registry) : writer_(writer), registry_(registry) {}

  bool on_disk() const override { return true; }

  std::optional<proto::Map> save(const Request& request) override {
    writer_.save(request.session, request.reply_address(), request.id);  // answered once the file is on disk
    return std::nullopt;
  }

  std::optional<proto::Map> close(Request& request, bool discard) override {
    // Out of reach meanwhile; answered once its final state is kept aside (or, with discard,
    // once it is gone), and back as it was if that fails. Its parked requests wait for that.
    const std::string id = request.session->info().id;
    registry_.begin_close(id);
    spdlog::info("session {} closing{}", id, discard ? ", its checkpoints to be discarded" : "");
    writer_.close(std::move(request.session), discard, request.reply_address(), request.id);
    return std::nullopt;
  }

  std::optional<proto::Map> change(const Request& request, std::function<proto::Map()> change) override {
    writer_.change_and_save(request.session, std::move(change), request.reply_address(), request.id);  // answered once on disk
    return std::nullopt;
  }

 private:
  CheckpointWriter& writer_;
  SessionRegistry& registry_;
};

class InMemory final : public Durability {
 public:
  InMemory(SessionRegistry& registry, ParkedRequests& parked, Learner* learner)
      : registry_(registry), parked_(parked), learner_(learner) {}

  bool on_disk() const override { return false; }

  std::optional<proto::Map> save(const Request&) override {
    throw proto::ProtocolError(proto::code::kUnavailable,
                               "this server has no --state-dir; start it with one to save sessions");
  }

  std::optional<proto::Map> close(Request& request, bool) override {
    const std::string id = request.session->info().id;
    registry_.close(id);
    spdlog::info("session {} closed", id);
    parked_.resume();  // the session's parked requests are answered unknown_session
    return proto::Map{{"session", id}};
  }

  std::optional<proto::Map> change(const Request&, std::function<proto::Map()> change) override {
    // The learner skipped the session meanwhile: woken whatever the outcome.
    try {
      proto::Map fields = change();
      wake_learner();
      return fields;
    } catch (...) {
      wake_learner();
      throw;
    }
  }

 private:
  void wake_learner() {
    if (learner_ != nullptr) learner_->notify();
  }

  SessionRegistry& registry_;
  ParkedRequests& parked_;
  Learner* learner_;
};

}  // namespace

std::unique_ptr<Durability> on_disk(CheckpointWriter& writer, SessionRegistry& registry) {
  return std::make_unique<OnDisk>(writer, registry);
}

std::unique_ptr<Durability> in_memory(SessionRegistry& registry, ParkedRequests& parked, Learner* learner) {
  return std::make_unique<InMemory>(registry, parked, learner);
}

}  // namespace tcrl::service
