# The C++ harness: OpenMesh reads the meshes, the C API maps them, CGAL
# certifies every result. See cpp_tests/README.md.
#
# Normally added by the top-level CMakeLists.txt (which defines the imported
# target spherize::spherize). It also configures on its own, which is how the
# sanitizer sub-build (test cpp.asan.build) uses it:
#   cmake -S cpp_tests -B build-asan -DCMAKE_BUILD_TYPE=Debug \
#         -DSPHERIZE_CPP_SANITIZE=ON -DSPHERIZE_LIBRARY=/path/to/libspherize.so
cmake_minimum_required(VERSION 3.16)

set(SPHERIZE_CPP_STANDALONE OFF)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(spherize_cpp_tests LANGUAGES C CXX)
  set(SPHERIZE_CPP_STANDALONE ON)
  set(SPHERIZE_LIBRARY "" CACHE FILEPATH "The built spherize shared library (standalone builds of cpp_tests)")
  if(NOT EXISTS "${SPHERIZE_LIBRARY}")
    message(FATAL_ERROR "cpp_tests on its own needs -DSPHERIZE_LIBRARY=/path/to/libspherize.so (got '${SPHERIZE_LIBRARY}')")
  endif()
  add_library(spherize::spherize SHARED IMPORTED)
  set_target_properties(spherize::spherize PROPERTIES
    IMPORTED_LOCATION "${SPHERIZE_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/../include")
endif()

option(SPHERIZE_CPP_SANITIZE "Build the harness with -fsanitize=address,undefined" OFF)

find_package(OpenMesh CONFIG REQUIRED)  # Debian ships no version file: ask for none
find_package(CGAL CONFIG REQUIRED)

add_executable(spherize_harness harness.cpp)
target_compile_features(spherize_harness PRIVATE cxx_std_17)
target_include_directories(spherize_harness PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../include")
target_link_libraries(spherize_harness PRIVATE spherize::spherize OpenMeshCore OpenMeshTools CGAL::CGAL)
# OpenMesh's headers need _USE_MATH_DEFINES on some platforms; harmless elsewhere.
target_compile_definitions(spherize_harness PRIVATE _USE_MATH_DEFINES)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  # -Wno-maybe-uninitialized: OpenMesh's VectorT is deliberately left
  # uninitialized by its default constructor, and GCC 12 warns inside OpenMesh.
  target_compile_options(spherize_harness PRIVATE -Wall -Wextra -Wno-maybe-uninitialized)
  # CGAL is header-only and heavy: -O2 instead of -O3 keeps the one
  # translation unit quick to compile with no loss that matters here.
  target_compile_options(spherize_harness PRIVATE $<$<CONFIG:Release>:-O2>)
endif()
if(SPHERIZE_CPP_SANITIZE)
  set(_san -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  # -O0: the sanitizers lose nothing, and CGAL compiles in 35 s instead of 85 s.
  target_compile_options(spherize_harness PRIVATE ${_san} -O0 -g)
  target_link_options(spherize_harness PRIVATE ${_san})
endif()

if(SPHERIZE_CPP_STANDALONE)
  return()  # the sub-build only builds the harness; the outer ctest runs it
endif()

# ------------------------------------------------------------------ tests ---

get_filename_component(_root "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
set(SPHERIZE_SHARED_DIR "${_root}/../shared" CACHE PATH
  "Folder with meshes/valid and meshes/invalid (default: ../shared next to the repository)")
set(SPHERIZE_CPP_TIMEOUT 600 CACHE STRING "Timeout of each cpp_tests test, in seconds")
option(SPHERIZE_CPP_SANITIZER_TESTS "Register the AddressSanitizer/UBSan sub-build and its tests" ON)
if(NOT CARGO_EXECUTABLE)  # the top-level CMakeLists.txt finds it
  find_program(CARGO_EXECUTABLE cargo HINTS "$ENV{CARGO_HOME}/bin" "$ENV{HOME}/.cargo/bin" REQUIRED)
endif()

# The names hard_shapes() (src/shapes.rs) exports; test cpp.shapes.list fails
# when they drift apart, so a new shape cannot go untested silently.
set(SPHERIZE_HARD_SHAPES
  twisted-starfish bent-dumbbell noisy-blob irregular-ellipsoid tetrahedron cube twisted-starfish-inward)
# Expected status of each invalid mesh (meshes/README.md); an invalid mesh not
# listed here must be refused with some validation status.
set(_expect_cow-pinched-vertex SPHERIZE_NON_MANIFOLD_VERTEX)
set(_expect_rocker-arm-genus1 SPHERIZE_GENUS_NOT_ZERO)
set(_expect_stanford-bunny-holes SPHERIZE_OPEN_BOUNDARY)
# suzanne's quads (71 197 139 138) and (71 138 139 198) (1-based), fan-triangulated
# as OpenMesh and the plain reader both do, give the triangle (70, 137, 138) in
# both orders: a fold, whose edges are shared by more than two faces.
set(_expect_suzanne-open-nonmanifold SPHERIZE_NON_MANIFOLD_EDGE)
set(_expect_teapot-open-4-parts SPHERIZE_OPEN_BOUNDARY)
set(_methods curvature alexa radial newton)
set(_harness $<TARGET_FILE:spherize_harness>)

# The generated hard shapes, written by the Rust example (17 significant digits).
set(_shapes "${CMAKE_CURRENT_BINARY_DIR}/shapes")
# Same target dir as the top-level cargo build, so only the example compiles.
if(SPHERIZE_CARGO_TARGET_DIR)
  set(_cargo_env "CARGO_TARGET_DIR=${SPHERIZE_CARGO_TARGET_DIR}")
else()
  set(_cargo_env "CARGO_TARGET_DIR=${CMAKE_BINARY_DIR}/cargo")
endif()
add_test(NAME cpp.export_shapes
  COMMAND "${CARGO_EXECUTABLE}" run --release --locked --quiet --manifest-path "${_root}/Cargo.toml"
          --example export_shapes -- "${_shapes}")
set_tests_properties(cpp.export_shapes PROPERTIES FIXTURES_SETUP cpp_shapes ENVIRONMENT "${_cargo_env}"
  LABELS cpp TIMEOUT ${SPHERIZE_CPP_TIMEOUT})
add_test(NAME cpp.shapes.list COMMAND ${_harness} list "${_shapes}" ${SPHERIZE_HARD_SHAPES})
set_tests_properties(cpp.shapes.list PROPERTIES FIXTURES_REQUIRED cpp_shapes LABELS cpp)

function(spherize_cpp_test name)  # name COMMAND... ; FIXTURES and LABELS via variables
  add_test(NAME ${name} COMMAND ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS "cpp;${_labels}" TIMEOUT ${SPHERIZE_CPP_TIMEOUT}
    SKIP_RETURN_CODE 77)
  if(_fixtures)
    set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED "${_fixtures}")
  endif()
endfunction()

set(_fixtures cpp_shapes)
set(_labels shapes)
foreach(s IN LISTS SPHERIZE_HARD_SHAPES)
  foreach(m IN LISTS _methods)
    spherize_cpp_test(cpp.shape.${m}.${s} ${_harness} map "${_shapes}/${s}.obj" --methods ${m})
  endforeach()
  spherize_cpp_test(cpp.shape.simplify.${s} ${_harness} simplify "${_shapes}/${s}.obj" --err 0.05)
endforeach()

set(_fixtures "")
set(_valid "")
set(_invalid "")
if(IS_DIRECTORY "${SPHERIZE_SHARED_DIR}/meshes/valid")
  file(GLOB _valid LIST_DIRECTORIES false CONFIGURE_DEPENDS
    "${SPHERIZE_SHARED_DIR}/meshes/valid/*.obj" "${SPHERIZE_SHARED_DIR}/meshes/valid/*.off")
  file(GLOB _invalid LIST_DIRECTORIES false CONFIGURE_DEPENDS
    "${SPHERIZE_SHARED_DIR}/meshes/invalid/*.obj" "${SPHERIZE_SHARED_DIR}/meshes/invalid/*.off")
  list(SORT _valid)
  list(SORT _invalid)
  set(_labels meshes)
  foreach(f IN LISTS _valid)
    get_filename_component(n "${f}" NAME_WE)
    foreach(m IN LISTS _methods)
      spherize_cpp_test(cpp.valid.${m}.${n} ${_harness} map "${f}" --methods ${m})
    endforeach()
    spherize_cpp_test(cpp.valid.simplify.${n} ${_harness} simplify "${f}" --err 0.05)
  endforeach()
  foreach(f IN LISTS _invalid)
    get_filename_component(n "${f}" NAME_WE)
    set(e ANY)
    if(DEFINED _expect_${n})
      set(e ${_expect_${n}})
    endif()
    spherize_cpp_test(cpp.invalid.${n} ${_harness} invalid "${f}" --expect ${e})
  endforeach()
  message(STATUS "cpp_tests: meshes from ${SPHERIZE_SHARED_DIR}/meshes")
else()
  set(_labels meshes)
  spherize_cpp_test(cpp.meshes.skipped ${_harness} skip
    "SKIPPED: ${SPHERIZE_SHARED_DIR}/meshes not found; the real-mesh tests are not registered"
    "(set -DSPHERIZE_SHARED_DIR=... to point at the folder holding meshes/valid and meshes/invalid)")
  message(STATUS "cpp_tests: ${SPHERIZE_SHARED_DIR}/meshes not found, real-mesh tests skipped")
endif()

# Memory exhaustion (issue 11): a C program under an address-space limit
# (setrlimit RLIMIT_AS) gets SPHERIZE_OUT_OF_MEMORY for a mesh too large for
# it, frees it, and maps a small mesh in the same process. Skipped (77) where
# RLIMIT_AS does not exist.
add_executable(spherize_oom oom.c)
target_include_directories(spherize_oom PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../include")
target_link_libraries(spherize_oom PRIVATE spherize::spherize)
if(NOT WIN32)
  target_link_libraries(spherize_oom PRIVATE m)
endif()
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(spherize_oom PRIVATE -Wall -Wextra)
endif()
set(_labels memory)
spherize_cpp_test(cpp.oom $<TARGET_FILE:spherize_oom>)

# Peer comparison (a benchmark: not a test). Build the target to print the table:
#   cmake --build build --target spherize_cpp_bench
add_custom_target(spherize_cpp_bench
  COMMAND ${CMAKE_COMMAND} -E env "${_cargo_env}" "${CARGO_EXECUTABLE}" run --release --locked --quiet
          --manifest-path "${_root}/Cargo.toml" --example export_shapes -- "${_shapes}"
  COMMAND ${_harness} bench --err 0.05 ${_valid} "${_shapes}/twisted-starfish.obj" "${_shapes}/bent-dumbbell.obj"
          "${_shapes}/noisy-blob.obj" "${_shapes}/irregular-ellipsoid.obj"
  DEPENDS spherize_harness USES_TERMINAL VERBATIM)

# The same harness, built in Debug with AddressSanitizer and UBSan in a
# sub-build (the Rust library itself is not instrumented), run on a few meshes.
if(SPHERIZE_CPP_SANITIZER_TESTS)
  set(_asan "${CMAKE_CURRENT_BINARY_DIR}/asan")
  add_test(NAME cpp.asan.build
    COMMAND "${CMAKE_COMMAND}" "-DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}" "-DBINARY=${_asan}"
            "-DLIBRARY=$<TARGET_FILE:spherize::spherize>" "-DCXX=${CMAKE_CXX_COMPILER}" "-DCC=${CMAKE_C_COMPILER}"
            "-DGENERATOR=${CMAKE_GENERATOR}" -P "${CMAKE_CURRENT_SOURCE_DIR}/asan_build.cmake")
  set_tests_properties(cpp.asan.build PROPERTIES FIXTURES_SETUP cpp_asan LABELS "cpp;asan"
    TIMEOUT ${SPHERIZE_CPP_TIMEOUT})
  set(_asan_env
    "ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=0:detect_stack_use_after_return=1"
    "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
  set(_h "${_asan}/spherize_harness")
  set(_runs
    "shape.tetrahedron|map|${_shapes}/tetrahedron.obj|--methods|curvature,alexa,radial"
    "shape.twisted-starfish-inward|map|${_shapes}/twisted-starfish-inward.obj|--methods|curvature,alexa,radial"
    "shape.simplify.noisy-blob|simplify|${_shapes}/noisy-blob.obj|--samples|1")
  set(_cactus "${SPHERIZE_SHARED_DIR}/meshes/valid/cactus.off")
  set(_cow "${SPHERIZE_SHARED_DIR}/meshes/invalid/cow-pinched-vertex.obj")
  set(_suzanne "${SPHERIZE_SHARED_DIR}/meshes/invalid/suzanne-open-nonmanifold.obj")
  if(EXISTS "${_cactus}")
    list(APPEND _runs "valid.cactus|map|${_cactus}|--methods|curvature,alexa,radial"
                      "valid.simplify.cactus|simplify|${_cactus}|--samples|1")
  endif()
  if(EXISTS "${_cow}")
    list(APPEND _runs "invalid.cow-pinched-vertex|invalid|${_cow}|--expect|SPHERIZE_NON_MANIFOLD_VERTEX")
  endif()
  if(EXISTS "${_suzanne}")
    list(APPEND _runs "invalid.suzanne-open-nonmanifold|invalid|${_suzanne}|--expect|SPHERIZE_NON_MANIFOLD_EDGE")
  endif()
  foreach(r IN LISTS _runs)
    string(REPLACE "|" ";" r "${r}")
    list(POP_FRONT r n)
    add_test(NAME cpp.asan.${n} COMMAND "${_h}" ${r})
    set_tests_properties(cpp.asan.${n} PROPERTIES FIXTURES_REQUIRED "cpp_asan;cpp_shapes" LABELS "cpp;asan"
      ENVIRONMENT "${_asan_env}" TIMEOUT ${SPHERIZE_CPP_TIMEOUT})
  endforeach()
endif()
