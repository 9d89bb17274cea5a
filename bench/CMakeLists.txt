add_executable(tcrl-bench-gradient-steps gradient_steps.cpp)
target_link_libraries(tcrl-bench-gradient-steps PRIVATE tcrl_agents tcrl_envs CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(tcrl-loadgen loadgen.cpp)
target_link_libraries(tcrl-loadgen PRIVATE tcrl_proto tcrl_curve cppzmq CLI11::CLI11 nlohmann_json::nlohmann_json)

add_library(tcrl_plant_oracles plants/cooling_oracle.cpp plants/heating_oracle.cpp plants/cooling_identification.cpp)
target_link_libraries(tcrl_plant_oracles PUBLIC tcrl_envs Eigen3::Eigen)
add_executable(tcrl-bench-plant-reference plants/plant_reference.cpp)
target_link_libraries(tcrl-bench-plant-reference PRIVATE tcrl_plant_oracles CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(tcrl-bench-fmu-step fmu_step.cpp)
target_link_libraries(tcrl-bench-fmu-step PRIVATE tcrl_fmu CLI11::CLI11 nlohmann_json::nlohmann_json)
add_executable(tcrl-bench-zone-oracle zone_oracle.cpp)
target_link_libraries(tcrl-bench-zone-oracle PRIVATE tcrl_fmu CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(tcrl-bench-plan-cost plan_cost.cpp)
target_link_libraries(tcrl-bench-plan-cost PRIVATE tcrl_nn CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(tcrl-bench-plant-model plant_model_fit.cpp)
target_link_libraries(tcrl-bench-plant-model PRIVATE tcrl_agents tcrl_plant_oracles CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(tcrl-bench-heating-planner heating_planner.cpp)
target_link_libraries(tcrl-bench-heating-planner PRIVATE tcrl_agents tcrl_plant_oracles CLI11::CLI11 nlohmann_json::nlohmann_json)
add_executable(tcrl-bench-plant-planner plant_planner.cpp)
target_link_libraries(tcrl-bench-plant-planner PRIVATE tcrl_agents tcrl_plant_oracles CLI11::CLI11 nlohmann_json::nlohmann_json)
