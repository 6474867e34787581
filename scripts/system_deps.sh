#!/usr/bin/env bash
# Install the Debian packages the tool uses outside Python, when they are missing:
#   libegl1 libegl-mesa0 libgl1-mesa-dri  off-screen rendering (pyvista/VTK through EGL)
#   openscad                              OpenSCAD 2021.01, the reference for the mesh tests
#   libfcl-dev g++                        the native checks (make native; libfcl-dev brings
#                                         Eigen) and the C++ OMPL runner
#   libompl-dev libassimp-dev cmake       the C++ OMPL runner (benchmarks/ompl_cpp, make
#                                         ompl-cpp)
# Runs apt-get only as root on a Debian-like system; otherwise says what to install.
set -u
need=()
ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1' || need+=(libegl1)
ldconfig -p 2>/dev/null | grep -q 'libEGL_mesa.so.0' || need+=(libegl-mesa0 libgl1-mesa-dri)
if [ "${WITH_OPENSCAD:-1}" = 1 ] && ! command -v openscad >/dev/null 2>&1; then need+=(openscad); fi
if [ "${WITH_NATIVE:-1}" = 1 ] || [ "${WITH_OMPL_CPP:-1}" = 1 ]; then
  [ -f /usr/include/fcl/fcl.h ] || need+=(libfcl-dev)
  command -v g++ >/dev/null 2>&1 || need+=(g++)
fi
if [ "${WITH_OMPL_CPP:-1}" = 1 ]; then
  [ -f /usr/share/ompl/cmake/omplConfig.cmake ] || need+=(libompl-dev)
  [ -f /usr/include/assimp/Importer.hpp ] || need+=(libassimp-dev)
  command -v cmake >/dev/null 2>&1 || need+=(cmake)
fi
[ ${#need[@]} -eq 0 ] && exit 0
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "system_deps: installing ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq && apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null \
    || echo "system_deps: apt-get failed; install by hand: ${need[*]}" >&2
else
  echo "system_deps: missing Debian packages: ${need[*]} (install them with apt-get as root)" >&2
fi
exit 0
