# ompl_runner: OMPL 1.5 + FCL 0.7 + assimp, as OMPL.app plans (see runner.cpp).
# Built by `make ompl-cpp` (benchmarks/ompl_build.py) into build/ompl_cpp/.
cmake_minimum_required(VERSION 3.18)
project(ompl_runner CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(ompl REQUIRED)
find_package(fcl REQUIRED)
find_package(assimp REQUIRED)

# Link libompl itself: OMPL_LIBRARIES also names the boost .so links of the -dev packages
# (libboost-serialization-dev, ...), which Debian's libompl-dev does not pull in and the
# shared libompl does not need at link time.
find_library(OMPL_CORE_LIBRARY NAMES ompl PATHS ${OMPL_LIBRARY_DIRS} REQUIRED)

add_executable(ompl_runner runner.cpp meshes.cpp problem.cpp planners.cpp)
target_include_directories(ompl_runner PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(ompl_runner PRIVATE ${OMPL_CORE_LIBRARY} fcl assimp::assimp)
