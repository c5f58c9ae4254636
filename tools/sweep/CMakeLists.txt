# spinner-sweep: the sweep runner's command line, with Open MPI for runs on many ranks (the C API
# from C++: the deprecated C++ bindings are skipped).
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI REQUIRED COMPONENTS CXX)
spinner_executable(NAME spinner-sweep SOURCES spinner_sweep.cc mpi_links.cc
  DEPS spinner_sweep spinner_study nlohmann_json::nlohmann_json MPI::MPI_CXX)
install(TARGETS spinner-sweep RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
