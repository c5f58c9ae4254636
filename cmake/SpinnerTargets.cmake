# Helpers that give every Spinner target the same flags.
#
#   spinner_library(NAME <target> SOURCES <...> [DEPS <...>] [PRIVATE_DEPS <...>])
#   spinner_test(NAME <target> SOURCES <...> [DEPS <...>])
#   spinner_executable(NAME <target> SOURCES <...> [DEPS <...>])
#
# Spinner's own code is compiled with warnings as errors; dependencies come in
# through imported targets, whose include directories are SYSTEM includes.

set(SPINNER_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
    -Wold-style-cast -Wcast-align -Woverloaded-virtual -Werror)

function(spinner_apply_flags target)
  target_compile_options(${target} PRIVATE ${SPINNER_WARNINGS})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()

function(spinner_library)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${ARG_NAME} STATIC ${ARG_SOURCES})
  spinner_apply_flags(${ARG_NAME})
  target_link_libraries(${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

function(spinner_executable)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  spinner_apply_flags(${ARG_NAME})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS})
endfunction()

# One GoogleTest binary, registered with ctest as one test per TEST(). RUN_SERIAL: its tests
# run alone (real-time tests that need the machine's cores).
function(spinner_test)
  cmake_parse_arguments(ARG "RUN_SERIAL" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  spinner_apply_flags(${ARG_NAME})
  set_target_properties(${ARG_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  set(serial "")
  if(ARG_RUN_SERIAL)
    set(serial RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "SPINNER_SOURCE_DIR=${PROJECT_SOURCE_DIR}" ${serial})
endfunction()
