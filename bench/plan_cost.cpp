// tcrl-bench-plan-cost: what one planning decision costs on one core, before any planner
// is built: a cross-entropy-method plan over a learned plant model of a building plant's
// size (an ensemble of small MLPs on the observation, the action and the exogenous
// forecast, predicting the next observation and the reward), receding horizon, as issue 39
// asks of a planning agent. The model's weights are random: the cost does not depend on
// them. Prints one JSON line per ensemble size with the median and p99 milliseconds per
// decision over --decisions, and the FLOPs of one decision.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numeric>
#include <random>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "median.h"
#include "nn/mlp.h"
#include "nn/rng.h"

namespace {

using namespace tcrl;

struct Shape {
  int obs_dim = 9;      // the heat-pump office's observation
  int choices = 4;      // a discrete choice (its stages), sampled per step
  int continuous = 2;   // continuous settings
  int exogenous = 3;    // forecast signals per step (outdoor temperature, price, occupancy)
  int horizon = 32;     // steps planned (8 hours of 15-minute steps)
  int samples = 256;    // candidate sequences per iteration
  int iterations = 4;   // CEM refits
  int elites = 32;
  std::vector<int> hidden{64, 64};
};

// One decision: CEM over `iterations` refits of `samples` action sequences, each rolled out
// through every member of the ensemble (their mean is the next state); returns the first
// action's first continuous value so the work cannot be optimised away.
float plan_once(const Shape& s, std::vector<nn::Mlp>& ensemble, nn::Rng& rng, std::vector<float>& mean,
                std::vector<float>& stddev) {
  const int in = s.obs_dim + s.choices + s.continuous + s.exogenous;
  const int act = s.continuous;
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  std::uniform_int_distribution<int> choice(0, s.choices - 1);
  nn::Matrix input(s.samples, in), state(s.samples, s.obs_dim), next(s.samples, s.obs_dim);
  std::vector<float> sequences(static_cast<std::size_t>(s.samples) * s.horizon * act);
  std::vector<int> choices(static_cast<std::size_t>(s.samples) * s.horizon);
  std::vector<float> returns(s.samples);
  std::vector<int> order(s.samples);
  for (int it = 0; it < s.iterations; ++it) {
    for (int n = 0; n < s.samples; ++n) {
      for (int t = 0; t < s.horizon; ++t) {
        choices[n * s.horizon + t] = choice(rng);
        for (int k = 0; k < act; ++k) {
          const std::size_t at = (static_cast<std::size_t>(n) * s.horizon + t) * act + k;
          sequences[at] = std::clamp(mean[t * act + k] + stddev[t * act + k] * gauss(rng), -1.0f, 1.0f);
        }
      }
    }
    state.setZero();
    std::fill(returns.begin(), returns.end(), 0.0f);
    for (int t = 0; t < s.horizon; ++t) {
      input.setZero();
      input.leftCols(s.obs_dim) = state;
      for (int n = 0; n < s.samples; ++n) {
        input(n, s.obs_dim + choices[n * s.horizon + t]) = 1.0f;
        for (int k = 0; k < act; ++k) {
          input(n, s.obs_dim + s.choices + k) = sequences[(static_cast<std::size_t>(n) * s.horizon + t) * act + k];
        }
        for (int k = 0; k < s.exogenous; ++k) input(n, s.obs_dim + s.choices + act + k) = 0.1f * static_cast<float>(t);
      }
      next.setZero();
      for (nn::Mlp& member : ensemble) {
        const nn::ConstMatrixMap out = member.forward(input);
        next += out.leftCols(s.obs_dim);
        for (int n = 0; n < s.samples; ++n) returns[n] += out(n, s.obs_dim);
      }
      state = state + next / static_cast<float>(ensemble.size());
    }
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(order.begin(), order.begin() + s.elites, order.end(),
                      [&](int a, int b) { return returns[a] > returns[b]; });
    for (int t = 0; t < s.horizon; ++t) {
      for (int k = 0; k < act; ++k) {
        double m = 0, v = 0;
        for (int e = 0; e < s.elites; ++e) m += sequences[(static_cast<std::size_t>(order[e]) * s.horizon + t) * act + k];
        m /= s.elites;
        for (int e = 0; e < s.elites; ++e) {
          const double d = sequences[(static_cast<std::size_t>(order[e]) * s.horizon + t) * act + k] - m;
          v += d * d;
        }
        mean[t * act + k] = static_cast<float>(m);
        stddev[t * act + k] = std::max(0.05f, static_cast<float>(std::sqrt(v / s.elites)));
      }
    }
  }
  return mean[0];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Times one planning decision (CEM over an ensemble of small MLP plant models) on one core.",
               "tcrl-bench-plan-cost"};
  Shape s;
  int decisions = 200;
  std::vector<int> ensembles{1, 5};
  app.add_option("--decisions", decisions, "timed decisions; the median and p99 are reported")
      ->check(CLI::Range(10, 100000))->capture_default_str();
  app.add_option("--ensembles", ensembles, "ensemble sizes to time, one JSON line each")->check(CLI::Range(1, 64));
  app.add_option("--horizon", s.horizon, "steps planned")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--samples", s.samples, "candidate sequences per refit")->check(CLI::Range(8, 4096))->capture_default_str();
  app.add_option("--iterations", s.iterations, "CEM refits per decision")->check(CLI::Range(1, 100))->capture_default_str();
  app.add_option("--hidden", s.hidden, "the model's hidden widths")->check(CLI::Range(1, 4096));
  app.add_option("--obs-dim", s.obs_dim, "observation size")->check(CLI::Range(1, 1000))->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  s.elites = std::max(2, s.samples / 8);
  const int in = s.obs_dim + s.choices + s.continuous + s.exogenous;
  const nn::MlpSpec spec{in, s.hidden, s.obs_dim + 1};
  for (const int members : ensembles) {
    nn::Rng rng(7);
    std::vector<nn::Mlp> ensemble;
    for (int e = 0; e < members; ++e) ensemble.emplace_back(spec, s.samples, rng);
    std::vector<float> mean(static_cast<std::size_t>(s.horizon) * s.continuous, 0.0f);
    std::vector<float> stddev(mean.size(), 0.5f);
    std::vector<double> ms;
    float sink = 0;
    for (int d = 0; d < decisions + 5; ++d) {
      const auto t0 = std::chrono::steady_clock::now();
      sink += plan_once(s, ensemble, rng, mean, stddev);
      const double took = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (d >= 5) ms.push_back(took);  // the first few warm the caches
      std::rotate(mean.begin(), mean.begin() + s.continuous, mean.end());  // the last plan, shifted by a step
    }
    std::vector<double> sorted = ms;
    std::sort(sorted.begin(), sorted.end());  // for the p99
    const double flops = 2.0 * nn::Mlp::row_multiply_adds(spec) * s.samples * s.horizon * s.iterations * members;
    const double median_ms = bench::median(ms);
    nlohmann::json line{{"ensemble", members},        {"horizon", s.horizon},
                        {"samples", s.samples},        {"iterations", s.iterations},
                        {"hidden", s.hidden},          {"obs_dim", s.obs_dim},
                        {"decisions", decisions},      {"median_ms", median_ms},
                        {"p99_ms", sorted[std::min(sorted.size() - 1, sorted.size() * 99 / 100)]},
                        {"model_gflop_per_decision", flops / 1e9}, {"gflops", flops / 1e6 / median_ms},
                        {"check", std::isfinite(sink)}};
    std::cout << line.dump() << std::endl;
  }
  return 0;
}
