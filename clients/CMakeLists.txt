add_library(tcrl_run run_report.cpp run_options.cpp progress_line.cpp)
target_include_directories(tcrl_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tcrl_run PUBLIC tcrl_agents tcrl_envs CLI11::CLI11 nlohmann_json::nlohmann_json)

add_library(tcrl_train_loop train/train_loop.cpp)
target_link_libraries(tcrl_train_loop PUBLIC tcrl_run)

add_executable(tcrl-train train/tcrl_train.cpp)
target_link_libraries(tcrl-train PRIVATE tcrl_train_loop)
