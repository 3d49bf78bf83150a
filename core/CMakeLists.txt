# The compiled core (mmagents.runtimes._core): the agents' rounds in C++ on Pinocchio.
# Built by setup.py (pip install .) against the libpinocchio, libcoal and Boost that the
# pin wheel installs (their CMake files under `python -m cmeel cmake`).
cmake_minimum_required(VERSION 3.18)
project(mmagents_core LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(nanobind CONFIG REQUIRED)
find_package(pinocchio REQUIRED)
find_package(coal REQUIRED)
find_package(Boost REQUIRED COMPONENTS python${Python_VERSION_MAJOR}${Python_VERSION_MINOR})

nanobind_add_module(_core NB_STATIC src/module.cpp)
target_include_directories(_core PRIVATE src)
# pinocchio_collision: a World's GeometryModel and its distances through coal (the Python
# World's own objects, so the C++ types must be those of Pinocchio built with collision).
target_link_libraries(_core PRIVATE pinocchio::pinocchio_default pinocchio::pinocchio_collision
  coal::coal Boost::python${Python_VERSION_MAJOR}${Python_VERSION_MINOR})
# The Python agents' arithmetic, operation by operation: IEEE doubles, no contraction of
# a*b+c into one fused multiply-add, no reassociation (the twins must agree to the bit).
# sqrt is one instruction (no errno to set: the same correctly rounded value).
target_compile_options(_core PRIVATE -ffp-contract=off -fno-fast-math -fno-math-errno)
# Found beside the pin wheel's libraries at run time (site-packages/cmeel.prefix/lib);
# `import pinocchio` has loaded them before this module is.
set_target_properties(_core PROPERTIES
  BUILD_RPATH_USE_ORIGIN ON
  INSTALL_RPATH "$ORIGIN/../../cmeel.prefix/lib")
install(TARGETS _core LIBRARY DESTINATION .)
