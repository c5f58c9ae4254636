# Helpers that give every Spinner target the same flags.
#
#   spinner_library(NAME <target> SOURCES <...> [DEPS <...>] [PRIVATE_DEPS <...>]
#                   [EXPORT_NAME <name>] [INTERNAL])
#   spinner_test(NAME <target> SOURCES <...> [DEPS <...>])
#   spinner_executable(NAME <target> SOURCES <...> [DEPS <...>])
#
# Spinner's own code is compiled with warnings as errors; dependencies come in
# through imported targets, whose include directories are SYSTEM includes.

set(SPINNER_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
    -Wold-style-cast -Wcast-align -Woverloaded-virtual -Werror)

# Headers are included as "spinner/<folder>/<file>.h", in the tree and installed alike, so that
# Spinner's systems/ or physics/ never collide with another project's. In the build tree,
# ${PROJECT_BINARY_DIR}/include/spinner is a link to the source root (made in CMakeLists.txt);
# installed, the headers are in <prefix>/include/spinner/<folder>/.
set(SPINNER_BUILD_INCLUDE_DIR ${PROJECT_BINARY_DIR}/include)
include(GNUInstallDirs)

function(spinner_apply_flags target)
  target_compile_options(${target} PRIVATE ${SPINNER_WARNINGS})
endfunction()

# A library of Spinner. Its export name is its target's name without "spinner_" and
# "systems_" (spinner_systems_framework -> spinner::framework), unless EXPORT_NAME says;
# INTERNAL libraries (the studies' own support) are neither installed nor exported.
function(spinner_library)
  cmake_parse_arguments(ARG "INTERNAL" "NAME;EXPORT_NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${ARG_NAME} STATIC ${ARG_SOURCES})
  spinner_apply_flags(${ARG_NAME})
  target_link_libraries(${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_include_directories(${ARG_NAME} PUBLIC
    $<BUILD_INTERFACE:${SPINNER_BUILD_INCLUDE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  if(ARG_INTERNAL)
    target_include_directories(${ARG_NAME} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
    return()
  endif()
  set(export_name ${ARG_EXPORT_NAME})
  if(NOT export_name)
    string(REGEX REPLACE "^spinner_(systems_)?" "" export_name ${ARG_NAME})
  endif()
  set_target_properties(${ARG_NAME} PROPERTIES EXPORT_NAME ${export_name}
                                               OUTPUT_NAME ${ARG_NAME})
  add_library(spinner::${export_name} ALIAS ${ARG_NAME})
  set_property(GLOBAL APPEND PROPERTY SPINNER_EXPORTED_LIBRARIES ${ARG_NAME})
endfunction()

# Interface targets for dependencies that need flags or link order of their own; installed
# with the libraries because the static libraries name them.
function(spinner_dependency_target name)
  set_target_properties(${name} PROPERTIES EXPORT_NAME ${name})
  set_property(GLOBAL APPEND PROPERTY SPINNER_EXPORTED_LIBRARIES ${name})
endfunction()

function(spinner_executable)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  spinner_apply_flags(${ARG_NAME})
  target_include_directories(${ARG_NAME} PRIVATE ${SPINNER_BUILD_INCLUDE_DIR} ${PROJECT_SOURCE_DIR})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS})
endfunction()

# One GoogleTest binary, registered with ctest as one test per TEST(). RUN_SERIAL: its tests
# run alone (real-time tests that need the machine's cores).
function(spinner_test)
  cmake_parse_arguments(ARG "RUN_SERIAL" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  spinner_apply_flags(${ARG_NAME})
  target_include_directories(${ARG_NAME} PRIVATE ${SPINNER_BUILD_INCLUDE_DIR} ${PROJECT_SOURCE_DIR})
  set_target_properties(${ARG_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  set(serial "")
  if(ARG_RUN_SERIAL)
    set(serial RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "SPINNER_SOURCE_DIR=${PROJECT_SOURCE_DIR}" ${serial})
endfunction()
