add_library(tcrl_run run_report.cpp run_options.cpp presets.cpp progress_line.cpp episode_runner.cpp forecast.cpp residual.cpp residual_space.cpp
            shadow.cpp)
target_include_directories(tcrl_run PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcrl_run PUBLIC tcrl_agents tcrl_envs CLI11::CLI11 nlohmann_json::nlohmann_json)

add_library(tcrl_train_loop train/train_loop.cpp)
target_link_libraries(tcrl_train_loop PUBLIC tcrl_run)

add_executable(tcrl-train train/tcrl_train.cpp)
target_link_libraries(tcrl-train PRIVATE tcrl_train_loop)

# Environment processes of tcrl-server.
add_library(tcrl_env_client net/lazy_pirate_client.cpp net/handshake_monitor.cpp env_client/server_controller.cpp env_client/env_client_main.cpp)
target_link_libraries(tcrl_env_client PUBLIC tcrl_run tcrl_proto tcrl_curve cppzmq)
add_executable(tcrl-cartpole env_client/tcrl_cartpole.cpp)
target_link_libraries(tcrl-cartpole PRIVATE tcrl_env_client)
add_executable(tcrl-pendulum env_client/tcrl_pendulum.cpp)
target_link_libraries(tcrl-pendulum PRIVATE tcrl_env_client)
add_executable(tcrl-cooling env_client/tcrl_cooling.cpp)
target_link_libraries(tcrl-cooling PRIVATE tcrl_env_client)
add_executable(tcrl-heating env_client/tcrl_heating.cpp)
target_link_libraries(tcrl-heating PRIVATE tcrl_env_client)

# tcrl-fmu: FMI 2.0 co-simulation FMUs as environment processes.
add_library(tcrl_fmu fmu/fmu_archive.cpp fmu/model_description.cpp fmu/fmu_library.cpp fmu/fmu_instance.cpp
            fmu/fmu_package.cpp fmu/signal_expression.cpp fmu/fmu_map.cpp fmu/fmu_environment.cpp fmu/fmu_simulate.cpp fmu/input_series.cpp
            fmu/fmu_describe.cpp fmu/fmu_call_watch.cpp fmu/fmu_process_guard.cpp)
target_link_libraries(tcrl_fmu PUBLIC tcrl_run PRIVATE PkgConfig::LIBZIP pugixml::pugixml muparser::muparser
                      tomlplusplus::tomlplusplus ${CMAKE_DL_LIBS})
add_executable(tcrl-fmu fmu/tcrl_fmu.cpp)
target_link_libraries(tcrl-fmu PRIVATE tcrl_env_client tcrl_fmu)
