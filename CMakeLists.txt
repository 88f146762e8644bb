cmake_minimum_required(VERSION 3.16)
project(raygrasp VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(RAYGRASP_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(RAYGRASP_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(RAYGRASP_BENCHMARKS "Build Google Benchmark targets" ON)
option(RAYGRASP_TESTS "Build GoogleTest targets" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(RAYGRASP_SANITIZE OR RAYGRASP_FUZZ)
  # ASan + UBSan; any UB finding aborts (fails the test / is a fuzz crash).
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Eigen stops trusting malloc's 16-byte alignment under ASan and switches to its hand-made
  # aligned allocator; the distribution's PCL/FCL are built with the plain one, so memory
  # allocated inside them and freed in our code (pcl::PointCloud::points) would be corrupted.
  # malloc is 16-byte aligned under ASan on x86-64 too: keep the ABI of the system libraries.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  find_program(RAYGRASP_LLD ld.lld)
  if(RAYGRASP_LLD AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_link_options(-fuse-ld=lld)  # instrumented binaries are large: lld links them in seconds
  endif()
endif()
if(RAYGRASP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RAYGRASP_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
  endif()
  # Coverage instrumentation for the libraries; the fuzz targets add -fsanitize=fuzzer at link
  # time. Tests and the raygrasp binary in the same tree link without libFuzzer (the sanitizer
  # runtime provides the coverage callbacks), so one sanitized tree serves both.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

# raygrasp_module(NAME SRC...) : one static library per top-level module, public headers in
# NAME/include/raygrasp/NAME/, the listed sources in NAME/src/ (every source is named: a file
# added to src/ builds only once it is listed). Dependencies are added by the module.
function(raygrasp_module name)
  list(TRANSFORM ARGN PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/src/ OUTPUT_VARIABLE _src)
  add_library(raygrasp_${name} STATIC ${_src})
  add_library(raygrasp::${name} ALIAS raygrasp_${name})
  target_include_directories(raygrasp_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                               PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(raygrasp_${name} PUBLIC Eigen3::Eigen)
  set_target_properties(raygrasp_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# Link dependencies point one way (see README "Layout"):
#   geometry <- hand <- grasping;  geometry <- perception <- reconstruction;
#   pipelines uses everything; nothing uses pipelines.
add_subdirectory(geometry)
add_subdirectory(hand)
add_subdirectory(grasping)
add_subdirectory(perception)
add_subdirectory(reconstruction)
add_subdirectory(pipelines)

if(RAYGRASP_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RAYGRASP_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(RAYGRASP_FUZZ)
  add_subdirectory(fuzz)
endif()
