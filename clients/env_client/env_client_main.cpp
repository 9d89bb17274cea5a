#include "clients/env_client/env_client_main.h"

#include <iostream>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include "agents/agent_factory.h"
#include "clients/env_client/server_controller.h"
#include "clients/progress_line.h"
#include "clients/residual.h"
#include "clients/shadow.h"

namespace tcrl::clients {

int env_client_main(int argc, char** argv, const EnvClient& client_spec) {
  const std::string& env = client_spec.env;
  const std::vector<std::string>& variants = client_spec.variants;
  const std::string name = "tcrl-" + env;
  CLI::App app{client_spec.about.empty()
                   ? "Runs " + env + " as an environment process of tcrl-server: each step sends the\n"
                     "observation and reward and gets the next action while the server learns.\n"
                     "Progress goes to stderr; with --json, one line per episode and a summary line\n"
                     "go to stdout."
                   : client_spec.about,
               name};
  if (!client_spec.footer.empty()) app.footer(client_spec.footer);
  RunOptions options;
  options.env = env;
  options.env_given = true;  // the client is its env: --show-config lists its settings
  std::string endpoint = "tcp://127.0.0.1:5555";
  std::string session;
  std::string actor;
  bool create_only = false;
  int timeout_ms = 3000;
  int retries = 20;
  std::string server_key;
  std::string client_key;
  app.add_option("--endpoint", endpoint, "tcrl-server endpoint")->capture_default_str();
  auto* server_key_option = app.add_option("--server-key", server_key,
                 "a CURVE server's public certificate (its NAME.key): encrypts the connection and checks the server")
      ->check(CLI::ExistingFile);
  auto* client_key_option = app.add_option("--client-key", client_key,
                 "with --server-key: this client's certificate, NAME.key_secret (tcrl-keygen makes the pair; the "
                 "server must have its NAME.key in --authorized-keys)")
      ->check(CLI::ExistingFile);
  server_key_option->needs(client_key_option);
  client_key_option->needs(server_key_option);
  if (!variants.empty()) {
    app.add_option("--env", options.env, "variant of the environment")->check(CLI::IsMember(variants))->capture_default_str();
  }
  add_run_flags(app, options, false);
  app.add_option("--session", session, "join this existing session as one more actor stream");
  app.add_flag("--create-only", create_only, "create a session, print its id and exit");
  app.add_option("--guards", options.guards_file,
                 "a JSON file of guard rails for the new session (action limits, safe observation ranges; "
                 "proto/PROTOCOL.md): on a fallback the client applies the plant's incumbent controller")
      ->check(CLI::ExistingFile);
  app.add_flag("--shadow", options.shadow,
               "shadow mode: the plant's incumbent controller (the rule of --rule, else the env's simple baseline) "
               "drives the plant, and the session learns from its actions (sent as applied_action) with behaviour "
               "cloning (a new session gets bc_weight 100, a hybrid dqn_bc_weight and ddpg_bc_weight 100, unless "
               "--set says otherwise; configure them to 0 once the session acts); the greedy evaluation acts with "
               "what the session learned (cooling and heating envs)");
  app.add_option("--actor", actor, "actor stream name (default: a name unique to this process)");
  app.add_option("--timeout-ms", timeout_ms, "reply timeout per attempt")->check(CLI::Range(1, 3600000))->capture_default_str();
  app.add_option("--retries", retries, "reconnects before giving up on a request")->check(CLI::Range(0, 1000000))->capture_default_str();
  if (client_spec.add_flags) client_spec.add_flags(app);
  try {
    app.parse(argc, argv);
    if (client_spec.prepare) {
      if (const std::optional<int> done = client_spec.prepare(options)) return *done;
    }
    finish_run_options(options);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << name << ": " << e.what() << " (see --help)\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << name << ": " << e.what() << '\n';
    return 2;
  }
  if (actor.empty()) actor = options.env + "-" + std::to_string(::getpid());

  try {
    const auto settings = load_settings(options);
    if (options.show_config) {
      std::cout << config_listing(options, settings);
      return 0;
    }
    if (options.baseline) {  // no server: the rule-based controller on the evaluation seeds
      const auto summary = run_baseline(options);
      std::cerr << name << ": baseline greedy eval mean " << summary["eval_mean_return"].dump() << " over "
                << options.eval_episodes << " episodes\n";
      if (options.json) std::cout << nlohmann::json{{"summary", summary}}.dump() << std::endl;
      return 0;
    }
    if (session.empty()) agents::describe_config(options.algo, settings);  // refuses bad settings before connecting
    std::optional<proto::CurveClientKeys> curve;
    if (!server_key.empty()) curve = proto::read_client_keys(server_key, client_key);
    LazyPirateClient client(endpoint, timeout_ms, retries, std::move(curve));
    if (session.empty()) session = create_session(client, options, settings);
    if (client_spec.on_session) client_spec.on_session(session);
    if (create_only) {
      std::cout << session << std::endl;
      return 0;
    }
    std::optional<envs::Incumbent> fallback;  // the plant's incumbent, for a guard rail's fallback
    if (options.residual) {  // the incumbent alone is the residual that corrects nothing
      fallback = [space = ResidualSpace(make_environment(options)->spec())](const std::vector<double>&) {
        return space.no_correction();
      };
    } else {
      try {
        fallback = incumbent_of(options);
      } catch (const std::invalid_argument&) {  // an env without one: a fallback reply stops the run
      }
    }
    auto server_controller = std::make_unique<ServerController>(client, session, actor, std::move(fallback));
    // A planning session reads the env's forecast and the episode's steps left (the settings
    // say its shape; an attached session was created with the same ones).
    const envs::EnvSpec spec = make_environment(options)->spec();
    ForecastShape shape = forecast_shape_of(options.algo, settings);
    if (spec.exogenous.empty()) shape.width = 0;
    server_controller->send_lookahead(shape);
    const auto controller = with_shadow(options, spec, with_residual(options, std::move(server_controller)));
    ProgressLine progress(std::cerr, !options.quiet);
    const auto summary = run_episodes(options, *controller, [&](const nlohmann::json& episode, double steps_per_s) {
      if (options.json) std::cout << episode.dump() << '\n';
      progress.episode(episode["episode"].get<std::int64_t>(), episode["return"].get<double>(),
                       episode["mean_10"].get<double>(), episode["step"].get<std::int64_t>(), steps_per_s);
    });
    progress.finish("done: " + summary["episodes"].dump() + " episodes, " + summary["steps"].dump() +
                    " steps, solved " + summary["solved"].dump() + ", last-10 mean " +
                    summary["final_mean_return"].dump() + ", greedy eval mean " +
                    summary["eval_mean_return"].dump() + " (session " + session + ")");
    if (options.json) std::cout << nlohmann::json{{"summary", summary}}.dump() << std::endl;
  } catch (const agents::ConfigError& e) {
    std::cerr << name << ": " << e.what() << '\n';
    return 2;
  } catch (const ServerError& e) {
    std::cerr << name << ": server refused: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << name << ": " << e.what() << '\n';
    return 1;
  }
  return 0;
}

}  // namespace tcrl::clients
