#include "agents/online_learner.h"

#include "agents/random_streams.h"

namespace tcrl::agents {

OnlineLearner::OnlineLearner(std::unique_ptr<Agent> agent, std::uint64_t seed)
    : agent_(std::move(agent)),
      feed_(agent_->input_config(), agent_->obs_dim(), agent_->learning_starts()),
      policy_(agent_->make_policy(stream_seed(seed, RandomStream::exploration))) {
  policy_->set_input_scaler(&feed_.scaler());
}

void OnlineLearner::begin_episode(std::span<const double> obs, ActorSlot& stream) {
  feed_.begin_episode(obs);
  policy_->begin_episode(stream);
}

OnlineLearner::Learned OnlineLearner::learn(const RawTransition& raw) {
  Learned learned;
  const std::vector<ScaledTransition> ready = feed_.add(raw);
  for (const ScaledTransition& t : ready) observe(t);
  learned.observed = ready.size();
  if (learned.observed > 0) learned.trained = agent_->train_due();
  if (learned.trained > 0) publish();
  return learned;
}

void OnlineLearner::observe(const ScaledTransition& t) {
  agent_->observe({t.obs, t.action, t.reward, t.next_obs, t.terminated, t.truncated, t.stream});
}

}  // namespace tcrl::agents
