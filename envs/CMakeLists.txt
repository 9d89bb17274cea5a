add_library(tcrl_envs cartpole.cpp pendulum.cpp cooling.cpp cooling_rule.cpp heating.cpp heating_rule.cpp environment.cpp incumbent.cpp)
target_include_directories(tcrl_envs PUBLIC ${PROJECT_SOURCE_DIR})

add_executable(tcrl-env-replay tcrl_env_replay.cpp)
target_link_libraries(tcrl-env-replay PRIVATE tcrl_envs CLI11::CLI11 nlohmann_json::nlohmann_json)

# The cooling plant as an FMI 2.0 co-simulation FMU, zipped at build time into
# build/fmu/cooling_plant.fmu: tcrl-fmu's test FMU and the demo's.
set(TCRL_FMU_DIR ${CMAKE_BINARY_DIR}/fmu)
add_library(cooling_plant_fmu MODULE fmu/cooling_fmu.cpp fmu/fmi2_common.cpp cooling.cpp)
target_include_directories(cooling_plant_fmu PRIVATE ${PROJECT_SOURCE_DIR})
set_target_properties(cooling_plant_fmu PROPERTIES PREFIX "" OUTPUT_NAME cooling_plant CXX_VISIBILITY_PRESET hidden
                      LIBRARY_OUTPUT_DIRECTORY ${TCRL_FMU_DIR}/cooling_plant/binaries/linux64)
add_custom_command(OUTPUT ${TCRL_FMU_DIR}/cooling_plant.fmu
                   COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/fmu/modelDescription.xml ${TCRL_FMU_DIR}/cooling_plant/
                   COMMAND ${CMAKE_COMMAND} -E chdir ${TCRL_FMU_DIR}/cooling_plant
                           ${CMAKE_COMMAND} -E tar cf ${TCRL_FMU_DIR}/cooling_plant.fmu --format=zip modelDescription.xml binaries
                   DEPENDS cooling_plant_fmu ${CMAKE_CURRENT_SOURCE_DIR}/fmu/modelDescription.xml
                   COMMENT "Packing cooling_plant.fmu")
add_custom_target(cooling_plant_fmu_package ALL DEPENDS ${TCRL_FMU_DIR}/cooling_plant.fmu)
