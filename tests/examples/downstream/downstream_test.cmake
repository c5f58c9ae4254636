# Installs this build into a fresh prefix, builds examples/downstream against it (a separate
# CMake project that sees only the prefix), runs it, and requires its output to be the output
# of the same source built in the tree. Run by ctest as
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -DGENERATOR=... -DCXX=... -P this file
foreach(var BUILD_DIR SOURCE_DIR WORK_DIR GENERATOR CXX)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "downstream_test.cmake: -D${var}=... is required")
  endif()
endforeach()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})

# What a user gets: headers under include/spinner/, the package files, no examples or tests.
foreach(f include/spinner/systems/framework/leaf_system.h include/spinner/study/config.h
          lib/cmake/spinner/spinnerConfig.cmake lib/cmake/spinner/spinnerConfigVersion.cmake
          lib/cmake/spinner/spinnerTargets.cmake share/spinner/configs/spinner.yaml)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "the install has no ${f}")
  endif()
endforeach()
foreach(d include/spinner/examples include/spinner/tests include/spinner/build)
  if(EXISTS ${prefix}/${d})
    message(FATAL_ERROR "the install has ${d}, which is not part of the library")
  endif()
endforeach()

# Installed headers stay light: none includes Simbody, Embree, SUNDIALS or Ipopt.
file(GLOB_RECURSE installed_headers ${prefix}/include/spinner/*.h)
foreach(h IN LISTS installed_headers)
  file(STRINGS ${h} heavy REGEX "#[ \t]*include[ \t]*[<\"](Simbody|SimTK|embree3/|cvode/|arkode/|sundials/|nvector/|coin/)")
  if(heavy)
    message(FATAL_ERROR "installed header ${h} includes a dependency's own header: ${heavy}")
  endif()
endforeach()

run("configuring examples/downstream" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/downstream
    -B ${WORK_DIR}/build -G ${GENERATOR} -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${prefix})
run("building examples/downstream" ${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run("running the downstream build" ${WORK_DIR}/build/spinner-hover-downstream)
set(downstream "${run_output}")
run("running the in-tree build" ${BUILD_DIR}/bin/spinner-hover-downstream)
set(in_tree "${run_output}")
if(NOT downstream STREQUAL in_tree)
  message(FATAL_ERROR "downstream and in-tree outputs differ:\n  ${downstream}  ${in_tree}")
endif()
# And the figure itself: the hover at 1 m, spinning at the 30 mm plates' rate (9.3 rad/s in the
# paper; the plate model is calibrated to it).
if(NOT downstream MATCHES "position \\(([-0-9.]+), ([-0-9.]+), ([-0-9.]+)\\) m, spin rate ([-0-9.]+) rad/s")
  message(FATAL_ERROR "unexpected downstream output: ${downstream}")
endif()
set(z ${CMAKE_MATCH_3})
set(spin ${CMAKE_MATCH_4})
if(z LESS 0.95 OR z GREATER 1.05 OR spin LESS 8.4 OR spin GREATER 10.2)
  message(FATAL_ERROR "the downstream hover is off: altitude ${z} m (1 m), spin ${spin} rad/s (9.3)")
endif()
message(STATUS "downstream = in-tree: ${downstream}")
file(REMOVE_RECURSE ${WORK_DIR})
