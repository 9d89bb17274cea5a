#include "envs/environment.h"

#include <stdexcept>

#include "envs/cartpole.h"
#include "envs/pendulum.h"

namespace tcrl::envs {
namespace {

template <class Array>
std::vector<double> to_vector(const Array& a) {
  return {a.begin(), a.end()};
}

template <class State>
State to_state(const std::vector<double>& values, const std::string& env) {
  State state{};
  if (values.size() != state.size()) {
    throw std::invalid_argument(env + " initial_state has " + std::to_string(values.size()) +
                                " values, expected " + std::to_string(state.size()));
  }
  std::copy(values.begin(), values.end(), state.begin());
  return state;
}

class CartPoleEnvironment final : public Environment {
 public:
  const EnvSpec& spec() const override {
    static const EnvSpec spec{"cartpole", CartPole::kObsDim, CartPole::kNumActions, {}, {},
                              CartPole::kMaxEpisodeSteps, CartPole::kObsDim};
    return spec;
  }
  std::vector<double> reset(std::optional<std::uint64_t> seed) override {
    return to_vector(env_.reset(seed));
  }
  std::vector<double> set_state(const std::vector<double>& state) override {
    env_.set_state(to_state<CartPole::State>(state, "cartpole"));
    return to_vector(env_.state());
  }
  EnvStep step(const EnvAction& action) override {
    if (!action.continuous.empty()) {
      throw std::invalid_argument("cartpole takes a discrete action 0 or 1, got a vector");
    }
    const auto r = env_.step(action.discrete);
    return {to_vector(r.obs), r.reward, r.terminated, r.truncated};
  }
  std::vector<double> state() const override { return to_vector(env_.state()); }
  int elapsed_steps() const override { return env_.elapsed_steps(); }

 private:
  CartPole env_;
};

class PendulumEnvironment final : public Environment {
 public:
  const EnvSpec& spec() const override {
    static const EnvSpec spec{"pendulum", Pendulum::kObsDim, 0, {-Pendulum::kMaxTorque},
                              {Pendulum::kMaxTorque}, Pendulum::kMaxEpisodeSteps, 2};
    return spec;
  }
  std::vector<double> reset(std::optional<std::uint64_t> seed) override {
    return to_vector(env_.reset(seed));
  }
  std::vector<double> set_state(const std::vector<double>& state) override {
    env_.set_state(to_state<Pendulum::State>(state, "pendulum"));
    return to_vector(env_.observation());
  }
  EnvStep step(const EnvAction& action) override {
    if (action.continuous.size() != 1) {
      throw std::invalid_argument("pendulum takes one torque value, got " +
                                  std::to_string(action.continuous.size()));
    }
    const auto r = env_.step(action.continuous[0]);
    return {to_vector(r.obs), r.reward, r.terminated, r.truncated};
  }
  std::vector<double> state() const override { return to_vector(env_.state()); }
  int elapsed_steps() const override { return env_.elapsed_steps(); }

 private:
  Pendulum env_;
};

}  // namespace

const std::vector<std::string>& environment_names() {
  static const std::vector<std::string> names = {"cartpole", "pendulum"};
  return names;
}

std::unique_ptr<Environment> make_environment(const std::string& name) {
  if (name == "cartpole") return std::make_unique<CartPoleEnvironment>();
  if (name == "pendulum") return std::make_unique<PendulumEnvironment>();
  throw std::invalid_argument("unknown environment \"" + name + "\": expected cartpole or pendulum");
}

}  // namespace tcrl::envs
