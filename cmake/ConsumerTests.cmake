# ctest: install into a prefix inside the build directory, then build and
# run consumers against that install only:
#   spherize_install         cmake --install into ${SPHERIZE_TEST_PREFIX}, check the layout
#   cmake_consumer           a separate project: find_package(spherize CONFIG REQUIRED),
#                            C (shared and static) and C++ programs
#   cmake_consumer_version   find_package(spherize <next major>) must fail
#   pkgconfig_consumer       cc $(pkg-config --cflags --libs spherize), shared and --static
#   cmake_subdir_consumer    a separate project: add_subdirectory(<this source tree>)
#   cmake_fetch_consumer     a separate project: FetchContent_MakeAvailable(spherize) of a
#                            clone of this repository at HEAD (SPHERIZE_TEST_FETCH_CLONE=ON),
#                            by default of this source tree (FETCHCONTENT_SOURCE_DIR_SPHERIZE)
# The vendored consumers of this tree share this build's cargo target folder, so cargo
# has nothing to rebuild for them; the clone builds in a cargo folder of its own (minutes).
set(SPHERIZE_TEST_PREFIX "${PROJECT_BINARY_DIR}/test-prefix")
set(_consumer_src "${CMAKE_CURRENT_SOURCE_DIR}/tests/cmake_consumer")

add_test(NAME spherize_install
    COMMAND ${CMAKE_COMMAND}
        -D "BUILD_DIR=${PROJECT_BINARY_DIR}"
        -D "PREFIX=${SPHERIZE_TEST_PREFIX}"
        -D "LIBDIR=${CMAKE_INSTALL_LIBDIR}"
        -D "INCLUDEDIR=${CMAKE_INSTALL_INCLUDEDIR}"
        -D "REALNAME=${SPHERIZE_REALNAME}"
        -D "SONAME=${SPHERIZE_SONAME}"
        -P "${CMAKE_CURRENT_SOURCE_DIR}/cmake/InstallForTests.cmake")
set_tests_properties(spherize_install PROPERTIES FIXTURES_SETUP spherize_installed)

add_test(NAME cmake_consumer
    COMMAND ${CMAKE_CTEST_COMMAND}
        --build-and-test "${_consumer_src}" "${PROJECT_BINARY_DIR}/cmake_consumer"
        --build-generator "${CMAKE_GENERATOR}"
        --build-noclean
        --build-options
            "-DCMAKE_PREFIX_PATH=${SPHERIZE_TEST_PREFIX}"
            "-DCMAKE_BUILD_TYPE=Release"
            "-DEXPECTED_PREFIX=${SPHERIZE_TEST_PREFIX}"
        --test-command ${CMAKE_CTEST_COMMAND} --output-on-failure)
set_tests_properties(cmake_consumer PROPERTIES FIXTURES_REQUIRED spherize_installed)

math(EXPR _next_major "${PROJECT_VERSION_MAJOR} + 1")
add_test(NAME cmake_consumer_version
    COMMAND ${CMAKE_CTEST_COMMAND}
        --build-and-test "${_consumer_src}" "${PROJECT_BINARY_DIR}/cmake_consumer_version"
        --build-generator "${CMAKE_GENERATOR}"
        --build-options
            "-DCMAKE_PREFIX_PATH=${SPHERIZE_TEST_PREFIX}"
            "-DSPHERIZE_REQUIRED_VERSION=${_next_major}.0")
set_tests_properties(cmake_consumer_version PROPERTIES
    FIXTURES_REQUIRED spherize_installed
    PASS_REGULAR_EXPRESSION "compatible with requested version \"${_next_major}.0\".*spherizeConfig.cmake, version: ${PROJECT_VERSION}")

find_program(SPHERIZE_SH sh REQUIRED)
add_test(NAME pkgconfig_consumer
    COMMAND ${SPHERIZE_SH} "${_consumer_src}/pkgconfig_consumer.sh"
        "${SPHERIZE_TEST_PREFIX}" "${PROJECT_BINARY_DIR}/pkgconfig_consumer" "${_consumer_src}/consumer.c"
        "${CMAKE_C_COMPILER}")
set_tests_properties(pkgconfig_consumer PROPERTIES FIXTURES_REQUIRED spherize_installed)

# --- Consumers that vendor the source ----------------------------------------
add_test(NAME cmake_subdir_consumer
    COMMAND ${CMAKE_CTEST_COMMAND}
        --build-and-test "${CMAKE_CURRENT_SOURCE_DIR}/tests/cmake_subdir_consumer"
                         "${PROJECT_BINARY_DIR}/cmake_subdir_consumer"
        --build-generator "${CMAKE_GENERATOR}"
        --build-noclean
        --build-options
            "-DSPHERIZE_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}"
            "-DSPHERIZE_CARGO_TARGET_DIR=${SPHERIZE_CARGO_TARGET_DIR}"
            "-DCMAKE_BUILD_TYPE=Release"
        --test-command ${CMAKE_CTEST_COMMAND} --output-on-failure)

option(SPHERIZE_TEST_FETCH_CLONE "cmake_fetch_consumer clones the repository at HEAD (slower: cargo rebuilds the crate)" OFF)
if(SPHERIZE_TEST_FETCH_CLONE)
    find_package(Git REQUIRED)
    execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse HEAD
        WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
        OUTPUT_VARIABLE _head OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
    # Its own cargo folder: a crate built from another path must not replace
    # this build's libspherize.so.
    set(_fetch_source "-DSPHERIZE_GIT_TAG=${_head}"
        "-DSPHERIZE_CARGO_TARGET_DIR=${PROJECT_BINARY_DIR}/cmake_fetch_consumer/cargo")
else()
    set(_fetch_source "-DFETCHCONTENT_SOURCE_DIR_SPHERIZE=${CMAKE_CURRENT_SOURCE_DIR}"
        "-DSPHERIZE_CARGO_TARGET_DIR=${SPHERIZE_CARGO_TARGET_DIR}")
endif()
add_test(NAME cmake_fetch_consumer
    COMMAND ${CMAKE_CTEST_COMMAND}
        --build-and-test "${CMAKE_CURRENT_SOURCE_DIR}/tests/cmake_fetch_consumer"
                         "${PROJECT_BINARY_DIR}/cmake_fetch_consumer"
        --build-generator "${CMAKE_GENERATOR}"
        --build-noclean
        --build-options
            "-DSPHERIZE_GIT_REPOSITORY=${CMAKE_CURRENT_SOURCE_DIR}"
            ${_fetch_source}
            "-DCMAKE_BUILD_TYPE=Release"
        --test-command ${CMAKE_CTEST_COMMAND} --output-on-failure)
