# A project of its own that uses an installed Spinner:
#   cmake --install build --prefix /opt/spinner
#   cmake -S examples/downstream -B build-downstream -DCMAKE_PREFIX_PATH=/opt/spinner
#   cmake --build build-downstream && build-downstream/spinner-hover-downstream
cmake_minimum_required(VERSION 3.22)
project(spinner_downstream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(spinner 0.2 REQUIRED)

add_executable(spinner-hover-downstream hover.cc)
target_link_libraries(spinner-hover-downstream PRIVATE spinner::spinner)
