include(Catch)

add_library(tcrl_catch_main OBJECT catch_main.cpp)
target_link_libraries(tcrl_catch_main PUBLIC Catch2::Catch2)

add_executable(tests_nn nn/test_dense_layer.cpp nn/test_mlp.cpp nn/test_adam.cpp nn/test_loss.cpp)
target_link_libraries(tests_nn PRIVATE tcrl_catch_main tcrl_nn)
target_include_directories(tests_nn PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/nn)
catch_discover_tests(tests_nn)

add_executable(tests_agents agents/test_losses.cpp agents/test_replay_buffer.cpp
               agents/test_config.cpp agents/test_agents.cpp)
target_link_libraries(tests_agents PRIVATE tcrl_catch_main tcrl_agents)
target_include_directories(tests_agents PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/nn)
catch_discover_tests(tests_agents)
