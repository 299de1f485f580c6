# mao_config: profiles, scenarios and offset schedules from TOML files
# (toml++), one source per format (loader.hpp lists them), with the deploy/
# files embedded at build time; sites (site.hpp).
set(MAO_PROFILE_FILES
  ${PROJECT_SOURCE_DIR}/deploy/profiles/nobeyama45m-paper.toml
  ${PROJECT_SOURCE_DIR}/deploy/profiles/nobeyama45m-2024.toml
  ${PROJECT_SOURCE_DIR}/deploy/profiles/nobeyama45m-paper-fast.toml
  ${PROJECT_SOURCE_DIR}/deploy/profiles/nobeyama45m-paper-mm.toml
)
set(MAO_SCENARIO_FILES
  ${PROJECT_SOURCE_DIR}/deploy/scenarios/paper.toml
  ${PROJECT_SOURCE_DIR}/deploy/scenarios/paper-fast.toml
  ${PROJECT_SOURCE_DIR}/deploy/scenarios/paper-correlator.toml
  ${PROJECT_SOURCE_DIR}/deploy/scenarios/paper-faults.toml
  ${PROJECT_SOURCE_DIR}/deploy/scenarios/steps-ramps-sines.toml
  ${PROJECT_SOURCE_DIR}/deploy/scenarios/wind-2024.toml
)
foreach(kind profile scenario)
  string(TOUPPER ${kind} upper)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embedded_${kind}s.cpp)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${out} -DKIND=${kind}
            "-DFILES=${MAO_${upper}_FILES}" -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    DEPENDS ${MAO_${upper}_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    COMMENT "Embedding ${kind} files"
    VERBATIM)
  list(APPEND MAO_EMBEDDED_SOURCES ${out})
endforeach()

add_library(mao_config
  config_error.cpp
  disturbance_entry.cpp
  fault_entry.cpp
  loader.cpp
  offset_schedule_file.cpp
  parse_common.cpp
  profile_file.cpp
  scenario_file.cpp
  site.cpp
  toml_reader.cpp
  ${MAO_EMBEDDED_SOURCES}
)
target_include_directories(mao_config PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_config PUBLIC mao_control mao_scenario PRIVATE tomlplusplus::tomlplusplus)
