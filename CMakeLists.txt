cmake_minimum_required(VERSION 3.25)
project(mao VERSION 0.1.0 LANGUAGES C CXX)

# mao: control system for millimetre-wave adaptive optics (MAO).
# Layout: one library target per folder under common/, the command-line
# tools under tools/, tests and benchmarks under tests/.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(MAO_WERROR "Treat compiler warnings as errors" OFF)
set(MAO_SANITIZE "" CACHE STRING "Sanitizers: empty, 'address,undefined' or 'thread'")
option(MAO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MAO_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# Warnings for the project's C++; the C sources are idlc's generated code.
add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:-Wall;-Wextra;-Wpedantic;-Wshadow;-Wconversion;-Wno-sign-conversion>")
if(MAO_WERROR)
  add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:-Werror>")
endif()
if(MAO_SANITIZE)
  add_compile_options(-fsanitize=${MAO_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${MAO_SANITIZE})
  if(MAO_SANITIZE MATCHES "thread")
    # libstdc++'s atomic_thread_fence (used by Asio) is not modelled by TSan:
    # GCC warns on every use; the warning says nothing about mao's code.
    add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:-Wno-tsan>")
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(CycloneDDS 0.10 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(spdlog REQUIRED)

add_subdirectory(idl)
add_subdirectory(common/control)
add_subdirectory(common/safety)
add_subdirectory(common/scenario)
add_subdirectory(common/sim)
add_subdirectory(common/analysis)
add_subdirectory(common/config)
add_subdirectory(common/report)
add_subdirectory(common/cli)
add_subdirectory(common/stats)
add_subdirectory(common/dds_layer)
add_subdirectory(common/service)
add_subdirectory(common/cosmos)
add_subdirectory(common/cosmos_net)
add_subdirectory(common/correlator)
add_subdirectory(common/correlator_net)
add_subdirectory(services/mao_controller)
add_subdirectory(services/mao_actuator)
add_subdirectory(services/mao_sensor_bridge)
add_subdirectory(services/mao_homology)
add_subdirectory(services/mao_scenario_player)
add_subdirectory(tools/mao_sim)
add_subdirectory(tools/mao_analyze)
add_subdirectory(tools/maoctl)
add_subdirectory(tools/mao_monitor)
add_subdirectory(tools/mao_record)
add_subdirectory(tools/mao_cosmos_emulator)
add_subdirectory(tools/mao_vdif)
add_subdirectory(tools/mao_correlator_emulator)
add_subdirectory(tools/mao_site)

# Folders being brought up (developers' builds): -DMAO_EXTRA_SUBDIRS="a;b".
set(MAO_EXTRA_SUBDIRS "" CACHE STRING "Extra source folders to add")
foreach(dir IN LISTS MAO_EXTRA_SUBDIRS)
  add_subdirectory(${dir})
endforeach()

include(cmake/install.cmake)

if(MAO_BUILD_TESTS OR MAO_BUILD_BENCHMARKS)
  enable_testing()
  add_subdirectory(tests)
endif()
