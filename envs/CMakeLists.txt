add_library(tcrl_envs cartpole.cpp pendulum.cpp cooling.cpp cooling_rule.cpp heating.cpp heating_rule.cpp environment.cpp incumbent.cpp)
target_include_directories(tcrl_envs PUBLIC ${PROJECT_SOURCE_DIR})

add_executable(tcrl-env-replay tcrl_env_replay.cpp)
target_link_libraries(tcrl-env-replay PRIVATE tcrl_envs CLI11::CLI11 nlohmann_json::nlohmann_json)

# The bundled FMUs, zipped at build time into build/fmu/NAME.fmu: the cooling plant (tcrl-fmu's
# test FMU and the demo's) and a heat-pump zone driven by a weather file (envs/fmu/ZONE.md).
set(TCRL_FMU_DIR ${CMAKE_BINARY_DIR}/fmu)
function(tcrl_add_fmu name description)
  add_library(${name}_fmu MODULE ${ARGN} fmu/fmi2_common.cpp)
  target_include_directories(${name}_fmu PRIVATE ${PROJECT_SOURCE_DIR})
  set_target_properties(${name}_fmu PROPERTIES PREFIX "" OUTPUT_NAME ${name} CXX_VISIBILITY_PRESET hidden
                        LIBRARY_OUTPUT_DIRECTORY ${TCRL_FMU_DIR}/${name}/binaries/linux64)
  add_custom_command(OUTPUT ${TCRL_FMU_DIR}/${name}.fmu
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/fmu/${description}
                             ${TCRL_FMU_DIR}/${name}/modelDescription.xml
                     COMMAND ${CMAKE_COMMAND} -E chdir ${TCRL_FMU_DIR}/${name}
                             ${CMAKE_COMMAND} -E tar cf ${TCRL_FMU_DIR}/${name}.fmu --format=zip modelDescription.xml binaries
                     DEPENDS ${name}_fmu ${CMAKE_CURRENT_SOURCE_DIR}/fmu/${description}
                     COMMENT "Packing ${name}.fmu")
  add_custom_target(${name}_fmu_package ALL DEPENDS ${TCRL_FMU_DIR}/${name}.fmu)
endfunction()
tcrl_add_fmu(cooling_plant modelDescription.xml fmu/cooling_fmu.cpp cooling.cpp)
tcrl_add_fmu(zone_heat_pump zone_modelDescription.xml fmu/zone_fmu.cpp)
