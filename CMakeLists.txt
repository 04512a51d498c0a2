cmake_minimum_required(VERSION 3.20)
project(erodem VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
# Portable, reproducible floating point: no -ffast-math, no FMA contraction differences across builds.
# -fno-math-errno: sqrt is inlined without its errno fallback call (values unchanged; nothing
# reads errno after a math function)
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-math-errno)
# make sanitize: AddressSanitizer (leaks included) + UndefinedBehaviorSanitizer, every finding fatal
option(ERODEM_SANITIZE "build with -fsanitize=address,undefined" OFF)
# make fuzz (clang): the library instrumented for libFuzzer, ASan and UBSan; target fuzz_readers
option(ERODEM_FUZZ "build the libFuzzer harness tests/fuzz/fuzz_readers.cpp (clang)" OFF)
if(ERODEM_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(ERODEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(GSL REQUIRED)
find_package(NLopt REQUIRED)
find_package(CGAL REQUIRED)
find_package(OpenMP REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Catch2 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_path(CLI11_INCLUDE CLI/CLI.hpp REQUIRED)

# ---- the library: every lib/<module>/*.cpp, the modules core sample measure dem stage
# erosion porenet io (what each may include: ARCHITECTURE.md, tests/py/test_architecture.py) ----
file(GLOB_RECURSE ERODEM_LIB_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/lib/*.cpp)
add_library(erodem STATIC ${ERODEM_LIB_SRC})
# the SIMD lanes of the pair pass (lib/dem/contact_batch.hpp): only these two files get the
# instruction sets, called after a run-time check of the CPU (portable binaries)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(${CMAKE_SOURCE_DIR}/lib/dem/contact_batch_avx2.cpp
    PROPERTIES COMPILE_OPTIONS "-mavx2")
  set_source_files_properties(${CMAKE_SOURCE_DIR}/lib/dem/contact_batch_avx512.cpp
    PROPERTIES COMPILE_OPTIONS "-mavx512f")
endif()
target_include_directories(erodem PUBLIC ${CMAKE_SOURCE_DIR}/lib ${HDF5_INCLUDE_DIRS})
# the version written into provenance and printed by --version: the project version and the
# commit ("0.1.0+g<12 hex>[-dirty]"), regenerated at every build (cmake/git_version.cmake)
set(ERODEM_GEN ${CMAKE_BINARY_DIR}/generated)
add_custom_target(erodem_git_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DBASE=${PROJECT_VERSION}
          -DOUT=${ERODEM_GEN}/erodem_git_version.h -P ${CMAKE_SOURCE_DIR}/cmake/git_version.cmake
  BYPRODUCTS ${ERODEM_GEN}/erodem_git_version.h)
add_dependencies(erodem erodem_git_version)
target_include_directories(erodem PRIVATE ${ERODEM_GEN})
target_compile_definitions(erodem PUBLIC ERODEM_VERSION="${PROJECT_VERSION}"
  ERODEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" CGAL_DISABLE_ROUNDING_MATH_CHECK)
target_link_libraries(erodem PUBLIC Eigen3::Eigen ${HDF5_C_LIBRARIES} GSL::gsl NLopt::nlopt
  CGAL::CGAL OpenMP::OpenMP_CXX OpenSSL::Crypto nlohmann_json::nlohmann_json)

# ---- tools: one executable per tools/<name>.cpp (file name = command name) -----
file(GLOB ERODEM_TOOLS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/*.cpp)
add_custom_target(tools)  # `cmake --build build --target tools`: the executables only (make demo)
foreach(src ${ERODEM_TOOLS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CLI11_INCLUDE})
  target_link_libraries(${name} PRIVATE erodem)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  add_dependencies(tools ${name})
endforeach()

# ---- tests: one executable per tests/test_*.cpp, cases registered with CTest ----
enable_testing()
include(Catch)
add_library(catch_main OBJECT tests/catch_main.cpp)
target_link_libraries(catch_main PUBLIC Catch2::Catch2)
file(GLOB ERODEM_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/test_*.cpp)
foreach(src ${ERODEM_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} $<TARGET_OBJECTS:catch_main>)
  target_link_libraries(${name} PRIVATE erodem Catch2::Catch2)
  target_compile_definitions(${name} PRIVATE ERODEM_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  # --warn NoTests: a CTest entry whose filter matches no case fails instead of passing
  # (a ';' in a case name splits it into two such entries: keep names free of ';')
  catch_discover_tests(${name} EXTRA_ARGS --warn NoTests PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2")
endforeach()
# Python checks (files must open in h5py without our code); system python has h5py.
file(GLOB ERODEM_PYTESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/py/test_*.py)
foreach(src ${ERODEM_PYTESTS})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME py_${name} COMMAND /usr/bin/python3 ${src} ${CMAKE_BINARY_DIR}/bin)
  # exit 77 (tests/py/checks.py SKIPPED): CTest reports "skipped", never "passed"
  set_tests_properties(py_${name} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()

# ---- benchmarks (not part of make test) ----------------------------------------
file(GLOB ERODEM_BENCH CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/bench/*.cpp)
foreach(src ${ERODEM_BENCH})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CLI11_INCLUDE})
  target_link_libraries(${name} PRIVATE erodem)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endforeach()

# ---- libFuzzer harness (make fuzz; not part of make test) -----------------------
if(ERODEM_FUZZ)
  add_executable(fuzz_readers tests/fuzz/fuzz_readers.cpp)
  target_link_libraries(fuzz_readers PRIVATE erodem)
  target_link_options(fuzz_readers PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_readers PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endif()
