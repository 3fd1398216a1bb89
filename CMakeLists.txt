cmake_minimum_required(VERSION 3.20)
project(granflow VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRANFLOW_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# libFuzzer targets of the input readers (tests/fuzz/, scripts/fuzz.sh); clang only.
option(GRANFLOW_FUZZ "Build the libFuzzer targets (needs clang; implies GRANFLOW_SANITIZE)" OFF)
if(GRANFLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "GRANFLOW_FUZZ needs clang: CC=clang CXX=clang++ cmake ...")
  endif()
  set(GRANFLOW_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
option(GRANFLOW_NATIVE "Tune for the build machine (-march=native); overrides GRANFLOW_ISA" OFF)
# The instruction set. `auto` is x86-64-v3 (AVX2 and FMA: Intel Haswell, AMD Zen and later) when
# the build machine runs it, else the x86-64 baseline: the README builds where it runs, and the
# force loop of the paper's law takes 15% less time with it (three-operand instructions free it
# of register copies, FMA shortens its chains: scripts/bench_ab.sh on the dense pile, 22.8 ->
# 19.4 ns per particle-step). `baseline` builds a binary for any x86-64 machine.
set(GRANFLOW_ISA "auto" CACHE STRING "Instruction set: auto | baseline | x86-64-v3")
set_property(CACHE GRANFLOW_ISA PROPERTY STRINGS auto baseline x86-64-v3)
if(NOT GRANFLOW_ISA MATCHES "^(auto|baseline|x86-64-v3)$")
  message(FATAL_ERROR "GRANFLOW_ISA='${GRANFLOW_ISA}': allowed auto, baseline, x86-64-v3")
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
# Nothing here reads errno; without it sqrt compiles to one instruction, with no call for
# negative arguments (which the force loops never pass).
add_compile_options(-fno-math-errno)
# Nothing here reads the floating-point exception flags either; without them the compiler may
# evaluate both sides of a select that divides, so the 3D pair loop (ContactKernel::
# spatial_viscous_forces, the Coulomb cap) vectorises. Results are the same IEEE operations.
add_compile_options(-fno-trapping-math)
if(GRANFLOW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GRANFLOW_NATIVE)
  add_compile_options(-march=native)
  set(granflow_isa "native")
elseif(GRANFLOW_ISA STREQUAL "auto")
  include(CheckCXXSourceRuns)
  check_cxx_source_runs("int main() { __builtin_cpu_init(); return __builtin_cpu_supports(\"x86-64-v3\") ? 0 : 1; }"
                        GRANFLOW_BUILD_MACHINE_HAS_X86_64_V3)
  if(GRANFLOW_BUILD_MACHINE_HAS_X86_64_V3)
    set(granflow_isa "x86-64-v3")
  else()
    set(granflow_isa "baseline")
  endif()
else()
  set(granflow_isa "${GRANFLOW_ISA}")
endif()
if(granflow_isa STREQUAL "x86-64-v3")
  add_compile_options(-march=x86-64-v3)
endif()
message(STATUS "granflow instruction set: ${granflow_isa}")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GSL REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Boost REQUIRED COMPONENTS program_options)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(PkgConfig REQUIRED)
find_package(ZLIB REQUIRED)
# Sweeps over MPI ranks (apps/mpi_runs.hpp): with Open MPI where it is installed, else local only.
option(GRANFLOW_MPI "Spread sweeps over MPI ranks when MPI is found" ON)
if(GRANFLOW_MPI)
  find_package(MPI COMPONENTS C)
endif()
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)

add_subdirectory(io)
add_subdirectory(dem)
add_subdirectory(theory)
add_subdirectory(coarsegrain)
add_subdirectory(study)
add_subdirectory(apps)

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
