# A downstream project that uses the *installed* mpmplan package (tests/downstream/
# run_downstream_test.cmake installs it into a scratch prefix and points CMAKE_PREFIX_PATH there).
cmake_minimum_required(VERSION 3.25)
project(mpmplan_downstream LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(mpmplan REQUIRED)
message(STATUS "mpmplan ${mpmplan_VERSION} from ${mpmplan_DIR}")

add_executable(mpm_downstream main.cpp)
target_link_libraries(mpm_downstream PRIVATE mpm::mpm)
