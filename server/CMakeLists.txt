# The learning core: no sockets, no msgpack.
add_library(tcrl_nn nn/gemm.cpp nn/dense_layer.cpp nn/mlp.cpp nn/adam.cpp nn/loss.cpp nn/state_io.cpp)
target_include_directories(tcrl_nn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tcrl_nn PUBLIC Eigen3::Eigen)
if(TCRL_LIBXSMM)
  target_compile_definitions(tcrl_nn PRIVATE TCRL_WITH_LIBXSMM)
  target_link_libraries(tcrl_nn PRIVATE tcrl_libxsmm)
endif()

add_library(tcrl_agents
  agents/action.cpp
  agents/settings.cpp
  agents/settings_schema.cpp
  agents/config_fields.cpp
  agents/input_scaler.cpp
  agents/scaled_feed.cpp
  agents/frozen_policy.cpp
  agents/online_learner.cpp
  agents/replay_buffer.cpp
  agents/action_box.cpp
  agents/exploration.cpp
  agents/policy.cpp
  agents/dqn_loss.cpp
  agents/ddpg_loss.cpp
  agents/dqn_agent.cpp
  agents/hybrid_agent.cpp
  agents/ddpg_agent.cpp
  agents/agent_factory.cpp
  agents/session_presets.cpp
  agents/live_settings.cpp
  agents/plant_model.cpp
  agents/planner.cpp
  agents/value_sequence.cpp
  agents/model_horizon_error.cpp
  agents/planning_policy.cpp
  agents/mpc_agent.cpp
  agents/mpc_config.cpp)
target_link_libraries(tcrl_agents PUBLIC tcrl_nn)

# The service: sockets and sessions; no arithmetic on weights.
add_library(tcrl_service
  service/session.cpp
  service/session_counters.cpp
  service/session_record.cpp
  service/session_book.cpp
  service/guards.cpp
  service/session_learning.cpp
  service/sized_state.cpp
  service/actor_streams.cpp
  service/policy_export.cpp
  service/session_registry.cpp
  service/restorer.cpp
  service/learner.cpp
  service/request_handler.cpp
  service/create_tokens.cpp
  service/access.cpp
  service/durability.cpp
  service/parked_requests.cpp
  service/wire_views.cpp
  service/ops/feed_ops.cpp
  service/ops/session_ops.cpp
  service/ops/status_ops.cpp
  service/router_loop.cpp
  service/request_decoder.cpp
  service/connection_identity.cpp
  service/checkpoint_file.cpp
  service/checkpoint.cpp
  service/checkpoint_writer.cpp
  service/mailbox.cpp
  service/reply.cpp
  service/client_keys.cpp
  service/zap_authenticator.cpp
  service/metrics.cpp
  service/metrics_http.cpp
  service/log_format.cpp
  service/server.cpp)
target_link_libraries(tcrl_service PUBLIC tcrl_agents tcrl_proto tcrl_curve cppzmq spdlog::spdlog prometheus-cpp::core
                      PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB)
# The one place the server's version comes from: the project's.
target_compile_definitions(tcrl_service PUBLIC TCRL_VERSION="${PROJECT_VERSION}")

add_executable(tcrl-server service/tcrl_server.cpp)
target_link_libraries(tcrl-server PRIVATE tcrl_service CLI11::CLI11)
