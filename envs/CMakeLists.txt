add_library(tcrl_envs cartpole.cpp pendulum.cpp cooling.cpp cooling_rule.cpp heating.cpp heating_rule.cpp environment.cpp incumbent.cpp)
target_include_directories(tcrl_envs PUBLIC ${PROJECT_SOURCE_DIR})

add_executable(tcrl-env-replay tcrl_env_replay.cpp)
target_link_libraries(tcrl-env-replay PRIVATE tcrl_envs CLI11::CLI11 nlohmann_json::nlohmann_json)
