include(Catch)

# The tests' own code needs no -O3: at -O1 a test file compiles in about two thirds of the
# time, and the libraries it exercises keep the build's optimisation.
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O1)
endif()

add_library(tcrl_catch_main OBJECT catch_main.cpp)
target_link_libraries(tcrl_catch_main PUBLIC Catch2::Catch2)

add_executable(tests_nn nn/test_gemm.cpp nn/test_dense_layer.cpp nn/test_mlp.cpp nn/test_adam.cpp nn/test_loss.cpp)
target_link_libraries(tests_nn PRIVATE tcrl_catch_main tcrl_nn)
target_include_directories(tests_nn PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/nn)
catch_discover_tests(tests_nn)

add_executable(tests_agents agents/test_losses.cpp agents/test_replay_buffer.cpp
               agents/test_config.cpp agents/test_input_scaler.cpp agents/test_hybrid.cpp agents/test_agents.cpp
               agents/test_random_streams.cpp agents/test_target_update.cpp agents/test_policy.cpp
               agents/test_live_settings.cpp agents/test_plant_model.cpp
               agents/test_planner.cpp agents/test_mpc_agent.cpp agents/test_model_horizon_error.cpp)
target_link_libraries(tests_agents PRIVATE tcrl_catch_main tcrl_agents)
target_include_directories(tests_agents PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/nn)
catch_discover_tests(tests_agents)

add_executable(tests_envs envs/test_envs.cpp envs/test_cooling_controllers.cpp envs/test_heating.cpp)
target_link_libraries(tests_envs PRIVATE tcrl_catch_main tcrl_envs tcrl_plant_oracles nlohmann_json::nlohmann_json)
target_compile_definitions(tests_envs PRIVATE TCRL_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/envs/golden")
catch_discover_tests(tests_envs)

find_program(TCRL_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
foreach(env cartpole pendulum)
  add_test(NAME "env replay tool matches ${env} golden trajectories"
           COMMAND ${TCRL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/envs/compare_replay.py
                   $<TARGET_FILE:tcrl-env-replay> ${env} ${CMAKE_CURRENT_SOURCE_DIR}/envs/golden/${env}.jsonl)
endforeach()

add_executable(tests_clients clients/test_run_report.cpp clients/test_train_loop.cpp clients/test_presets.cpp
               clients/test_lazy_pirate.cpp clients/test_residual.cpp clients/test_keep_best.cpp clients/test_shadow.cpp
               clients/test_forecast.cpp)
target_link_libraries(tests_clients PRIVATE tcrl_catch_main tcrl_train_loop tcrl_env_client)
catch_discover_tests(tests_clients)

# The service suites that race clients, threads and checkpoints; the ThreadSanitizer run
# (scripts/sanitize.sh thread) builds these alone, as tests_service_races.
set(TCRL_SERVICE_RACE_TESTS service/test_races.cpp service/test_robustness.cpp service/test_step_model.cpp
    service/test_durability.cpp service/test_evaluation.cpp service/test_curve.cpp service/test_configure.cpp
    service/test_learner_pool.cpp service/test_offline.cpp service/test_mpc_session.cpp)
function(tcrl_service_tests name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE tcrl_catch_main tcrl_service tcrl_env_client tcrl_train_loop
                        nlohmann_json::nlohmann_json ZLIB::ZLIB)
  target_compile_definitions(${name} PRIVATE TCRL_VECTOR_DIR="${PROJECT_SOURCE_DIR}/proto/vectors"
                             TCRL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/service/data")
endfunction()
tcrl_service_tests(tests_service ${TCRL_SERVICE_RACE_TESTS}
                   service/test_integration.cpp service/test_checkpoint.cpp service/test_sized_state.cpp
                   service/test_hostile_requests.cpp service/test_input_scaling.cpp service/test_ops.cpp
                   service/test_actor_streams.cpp service/test_session_record.cpp service/test_fair_queue.cpp
                   service/test_guards.cpp service/test_introspection.cpp service/test_connection_identity.cpp)
catch_discover_tests(tests_service)
if(TCRL_SANITIZE MATCHES "thread")
  tcrl_service_tests(tests_service_races ${TCRL_SERVICE_RACE_TESTS})
endif()

add_executable(tests_proto proto/test_codec.cpp proto/test_curve_certificate.cpp)
target_link_libraries(tests_proto PRIVATE tcrl_catch_main tcrl_proto tcrl_curve nlohmann_json::nlohmann_json)
target_compile_definitions(tests_proto PRIVATE TCRL_VECTOR_DIR="${PROJECT_SOURCE_DIR}/proto/vectors")
catch_discover_tests(tests_proto)

add_test(NAME "executables work end to end through tcrl-server"
         COMMAND ${TCRL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/service/check_executables.py ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})

add_test(NAME "kill -9 while training or checkpointing loses at most the checkpoint interval"
         COMMAND ${TCRL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/service/check_durability.py ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})

add_test(NAME "no client can crash the server or get another's replies by claiming routing ids"
         COMMAND ${TCRL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/service/check_routing_ids.py ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})

add_test(NAME "a heavy session, an unread client and an oversize reply stall or flood nothing"
         COMMAND ${TCRL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/service/check_robustness.py ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
# It loads both cores with the heavy session's learner; its latency bounds need them.
set_tests_properties("a heavy session, an unread client and an oversize reply stall or flood nothing"
                     PROPERTIES RUN_SERIAL TRUE)

# The Python package's tests (pytest), against the executables of this build.
foreach(name ops errors vectors run_loop residual cartpole mixed_clients examples command_line restart install export curve metrics watch history)
  add_test(NAME "python package: test_${name}.py"
           COMMAND ${TCRL_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/clients/python/test_${name}.py)
  set_tests_properties("python package: test_${name}.py" PROPERTIES
                       ENVIRONMENT "TCRL_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};PYTHONDONTWRITEBYTECODE=1")
endforeach()

add_test(NAME "docker: compose, Prometheus and Grafana files agree with each other and with the server"
         COMMAND ${TCRL_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/docker/test_docker_files.py)
set_tests_properties("docker: compose, Prometheus and Grafana files agree with each other and with the server"
                     PROPERTIES ENVIRONMENT "TCRL_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};PYTHONDONTWRITEBYTECODE=1")

# The bench drivers' tests (pytest): statistics, the paper experiment's --quick mode, the plants' controllers, keeping the best,
# the zone FMU's thermostat search and oracle.
foreach(name stats paper plant_controllers keep_best zone_fmu)
  add_test(NAME "bench: test_${name}.py"
           COMMAND ${TCRL_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/bench/test_${name}.py)
  set_tests_properties("bench: test_${name}.py" PROPERTIES
                       ENVIRONMENT "TCRL_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};PYTHONDONTWRITEBYTECODE=1")
endforeach()

# The include graph: the service layer keeps no cycle between its rooms, and the script that
# measures it finds one when there is one.
add_test(NAME "the service layer's rooms include each other without a cycle"
         COMMAND ${TCRL_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/include_graph.py --check server/service)
add_test(NAME "scripts: test_include_graph.py"
         COMMAND ${TCRL_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_include_graph.py)
set_tests_properties("scripts: test_include_graph.py" PROPERTIES ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")

# tcrl-fmu's importer, against the in-tree cooling FMU and FMUs that fail on purpose.
add_library(faulty_fmu MODULE fmu/faulty_fmu.cpp)
add_library(faulty_fmu_null_instance MODULE fmu/faulty_fmu.cpp)
target_compile_definitions(faulty_fmu_null_instance PRIVATE TCRL_FAULTY_NULL_INSTANCE)
add_library(faulty_fmu_no_do_step MODULE fmu/faulty_fmu.cpp)
target_compile_definitions(faulty_fmu_no_do_step PRIVATE TCRL_FAULTY_NO_DO_STEP)
foreach(module faulty_fmu faulty_fmu_null_instance faulty_fmu_no_do_step)
  target_include_directories(${module} PRIVATE ${PROJECT_SOURCE_DIR})
  set_target_properties(${module} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden)
endforeach()
add_executable(tests_fmu fmu/test_fmu_files.cpp fmu/test_fmu_loading.cpp fmu/test_fmu_map.cpp fmu/test_fmu_environment.cpp
                         fmu/test_fmu_boundary.cpp fmu/test_zone_fmu.cpp)
target_link_libraries(tests_fmu PRIVATE tcrl_catch_main tcrl_fmu tcrl_envs PkgConfig::LIBZIP)
add_dependencies(tests_fmu cooling_plant_fmu_package zone_heat_pump_fmu_package faulty_fmu faulty_fmu_null_instance faulty_fmu_no_do_step)
target_compile_definitions(tests_fmu PRIVATE
  TCRL_COOLING_FMU="${CMAKE_BINARY_DIR}/fmu/cooling_plant.fmu"
  TCRL_COOLING_MAP="${PROJECT_SOURCE_DIR}/envs/fmu/cooling_plant.toml"
  TCRL_ZONE_FMU="${CMAKE_BINARY_DIR}/fmu/zone_heat_pump.fmu"
  TCRL_ZONE_MAP="${PROJECT_SOURCE_DIR}/envs/fmu/zone_heat_pump.toml"
  TCRL_FAULTY_FMU="$<TARGET_FILE:faulty_fmu>"
  TCRL_FAULTY_NULL_INSTANCE_FMU="$<TARGET_FILE:faulty_fmu_null_instance>"
  TCRL_FAULTY_NO_DO_STEP_FMU="$<TARGET_FILE:faulty_fmu_no_do_step>")
catch_discover_tests(tests_fmu)

add_test(NAME "tcrl-fmu learns through tcrl-server, and an FMU that crashes harms no session"
         COMMAND ${TCRL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/fmu/check_fmu_client.py ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${CMAKE_BINARY_DIR}/fmu/cooling_plant.fmu ${PROJECT_SOURCE_DIR}/envs/fmu/cooling_plant.toml
                 $<TARGET_FILE:faulty_fmu>)
