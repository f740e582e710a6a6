# lbfea: coupled lattice-Boltzmann / finite-element simulator of deformable particle suspensions
# (MacMeccan, Clausen, Neitzel & Aidun, J. Fluid Mech. 618, 2009).
#
# Three libraries, one namespace each:
#   coupling_protocol/  lbfea::coupling  case files, run contract, I/O helpers, the channel, orchestrator
#   fluid_lbm/          lbfea::fluid     D3Q19 lattice-Boltzmann solver            -> bin/lbfea-fluid
#   solid_fea/          lbfea::solid     linear finite-element particle solver     -> bin/lbfea-solid
# fluid_lbm and solid_fea never include each other; both link only lbfea::coupling.
cmake_minimum_required(VERSION 3.22)
project(lbfea VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(LBFEA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LBFEA_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
option(LBFEA_BUILD_TESTS "Build the GoogleTest suite" ON)

add_compile_options(-Wall -Wextra)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false positives inside Eigen's vectorised (AVX-512) kernels at -O3.
  add_compile_options(-Wno-maybe-uninitialized -Wno-array-bounds)
endif()
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O3)
  if(LBFEA_NATIVE)
    add_compile_options(-march=native)
  endif()
endif()
if(LBFEA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Boost 1.74 REQUIRED)            # Interprocess is header-only
find_package(toml11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(SUITESPARSE_CONFIG_LIBRARY suitesparseconfig REQUIRED)
add_library(lbfea_cholmod INTERFACE)
target_include_directories(lbfea_cholmod SYSTEM INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(lbfea_cholmod INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSE_CONFIG_LIBRARY})
add_library(lbfea::cholmod ALIAS lbfea_cholmod)

add_library(lbfea_hdf5 INTERFACE)
target_include_directories(lbfea_hdf5 SYSTEM INTERFACE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(lbfea_hdf5 INTERFACE ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
target_compile_definitions(lbfea_hdf5 INTERFACE ${HDF5_DEFINITIONS})
add_library(lbfea::hdf5 ALIAS lbfea_hdf5)

add_subdirectory(coupling_protocol)
set(LBFEA_COMPONENTS "fluid_lbm;solid_fea" CACHE STRING "Solver components to build")
foreach(component ${LBFEA_COMPONENTS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
  endif()
endforeach()

if(LBFEA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
