cmake_minimum_required(VERSION 3.22)
project(spinner VERSION 0.2.0 LANGUAGES CXX)

# Spinner is C++17 on purpose: Simbody.h does not compile as C++20.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# "spinner/<folder>/..." resolves to the source tree (see cmake/SpinnerTargets.cmake).
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/include)
file(CREATE_LINK ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/include/spinner SYMBOLIC)

include(cmake/SpinnerTargets.cmake)
include(cmake/SpinnerDependencies.cmake)

enable_testing()

add_subdirectory(common)
add_subdirectory(systems/framework)
add_subdirectory(vehicle)
add_subdirectory(study)
add_subdirectory(diagrams)
add_subdirectory(diagrams/simulator)
add_subdirectory(diagrams/realtime)
add_subdirectory(systems/primitives)
add_subdirectory(systems/controllers)
add_subdirectory(physics)
add_subdirectory(optimization)
add_subdirectory(systems/sensors)
add_subdirectory(systems/planning)
add_subdirectory(systems/estimators)
add_subdirectory(systems/hardware)
add_subdirectory(diagrams/spinner)
add_subdirectory(examples/support)
add_subdirectory(examples)
add_subdirectory(benchmarks)
add_subdirectory(tests)

include(cmake/SpinnerInstall.cmake)
