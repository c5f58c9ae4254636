# `cmake --install build --prefix P` installs Spinner for other projects:
#   P/include/spinner/<folder>/*.h             included as "spinner/<folder>/<file>.h"
#   P/lib/libspinner_*.a                        the libraries (static)
#   P/lib/cmake/spinner/spinnerConfig.cmake     find_package(spinner), with its version and targets
#   P/share/spinner/configs/*.yaml              the YAML defaults (also compiled into the libraries)
# Targets: spinner::<library> for each library and spinner::spinner for all of them.
include(CMakePackageConfigHelpers)

add_library(spinner_all INTERFACE)
get_property(spinner_exported GLOBAL PROPERTY SPINNER_EXPORTED_LIBRARIES)
foreach(lib IN LISTS spinner_exported)
  if(NOT lib MATCHES "^spinner_deps_")
    target_link_libraries(spinner_all INTERFACE ${lib})
  endif()
endforeach()
set_target_properties(spinner_all PROPERTIES EXPORT_NAME spinner)
add_library(spinner::spinner ALIAS spinner_all)

install(TARGETS ${spinner_exported} spinner_all EXPORT spinnerTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# internal/ folders and *_internal.h headers include a dependency's own (SUNDIALS, Simbody,
# Embree): not installed; no installed header includes them.
install(DIRECTORY common systems diagrams physics optimization study vehicle viewer
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/spinner
  FILES_MATCHING PATTERN "*.h" PATTERN "internal" EXCLUDE PATTERN "*_internal.h" EXCLUDE)
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/spinner/configs
  FILES_MATCHING PATTERN "*.yaml")

set(spinner_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/spinner)
install(EXPORT spinnerTargets NAMESPACE spinner:: DESTINATION ${spinner_cmake_dir})
configure_package_config_file(cmake/spinnerConfig.cmake.in
  ${PROJECT_BINARY_DIR}/spinnerConfig.cmake INSTALL_DESTINATION ${spinner_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/spinnerConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/spinnerConfig.cmake ${PROJECT_BINARY_DIR}/spinnerConfigVersion.cmake
  DESTINATION ${spinner_cmake_dir})

# For tools/check_layering.py (a ctest test): each library's folder and the libraries it links.
set(layering "")
foreach(lib IN LISTS spinner_exported ITEMS spinner_examples_support)
  get_target_property(type ${lib} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    continue()
  endif()
  get_target_property(dir ${lib} SOURCE_DIR)
  get_target_property(links ${lib} LINK_LIBRARIES)
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${dir})
  string(REPLACE ";" " " links "${links}")
  string(APPEND layering "${lib} ${rel} ${links}\n")
endforeach()
file(WRITE ${PROJECT_BINARY_DIR}/spinner_layering.txt "${layering}")
