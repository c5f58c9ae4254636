# Tests mirror the source tree.
add_subdirectory(systems/framework)
add_subdirectory(vehicle)
add_subdirectory(study)
add_subdirectory(study/sweep)
add_subdirectory(tools/sweep)
add_subdirectory(systems/primitives)
add_subdirectory(diagrams)
add_subdirectory(diagrams/simulator)
add_subdirectory(diagrams/realtime)
add_subdirectory(diagrams/spinner)
add_subdirectory(physics)
add_subdirectory(examples)
add_subdirectory(systems/controllers)
add_subdirectory(systems/sensors)
add_subdirectory(systems/planning)
add_subdirectory(systems/estimators)
add_subdirectory(systems/mapping)
add_subdirectory(systems/hardware)
add_subdirectory(viewer)
add_subdirectory(optimization)
add_subdirectory(fuzz)

# The layering: no library includes examples/ or tests/, and every header a library includes
# from another library's folder is of a library it links (tools/check_layering.py).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering_includes_are_declared_dependencies
  COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/tools/check_layering.py ${PROJECT_SOURCE_DIR}
          ${PROJECT_BINARY_DIR}/spinner_layering.txt)
