# spherize: the Rust library built through cargo, exposed to CMake as the
# imported targets spherize::spherize (shared) and spherize::spherize_static,
# and installed as a CMake package (find_package(spherize CONFIG)) and a
# pkg-config module (spherize.pc).
#
#     cmake -S . -B build && cmake --build build && ctest --test-dir build
#     cmake --install build --prefix /usr/local
#
# Vendored: add_subdirectory(spherize) or FetchContent_MakeAvailable(spherize)
# gives the same targets (tests/cmake_subdir_consumer, tests/cmake_fetch_consumer).
#
# Only cargo touches the network-free Rust build (Cargo.lock is used as is:
# --locked); nothing else is downloaded.
cmake_minimum_required(VERSION 3.25)

# The version comes from Cargo.toml, the single source of truth.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml" _spherize_cargo_toml)
string(REGEX MATCH "\\[package\\][^[]*version = \"([0-9]+\\.[0-9]+\\.[0-9]+)\"" _ "${_spherize_cargo_toml}")
if(NOT CMAKE_MATCH_1)
    message(FATAL_ERROR "cannot read the package version from Cargo.toml")
endif()
project(spherize VERSION ${CMAKE_MATCH_1} LANGUAGES C CXX
    DESCRIPTION "Bijective maps of closed genus-0 triangle meshes onto the unit sphere")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Vendored (add_subdirectory or FetchContent), spherize gives the same
# imported targets, spherize::spherize and spherize::spherize_static, and by
# default neither builds its tests nor adds its files to the parent's install.
option(SPHERIZE_BUILD_TESTS "Build the consumer tests (and cpp_tests/ when present)" ${PROJECT_IS_TOP_LEVEL})
option(SPHERIZE_INSTALL "Add spherize's install rules (headers, libraries, CMake package, pkg-config)" ${PROJECT_IS_TOP_LEVEL})
set(SPHERIZE_CARGO_TARGET_DIR "${PROJECT_BINARY_DIR}/cargo" CACHE PATH
    "CARGO_TARGET_DIR of the cargo build that CMake runs")

find_program(CARGO_EXECUTABLE cargo HINTS "$ENV{CARGO_HOME}/bin" "$ENV{HOME}/.cargo/bin" REQUIRED)

if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux")
    message(WARNING "spherize's CMake build is written and tested for Linux only")
endif()

# --- The Rust build -----------------------------------------------------------
# cargo decides what is out of date, so the target always runs it (a no-op
# when nothing changed). The libraries are then staged in ${PROJECT_BINARY_DIR}/lib
# with the SONAME symlink chain, as they will be installed:
#   libspherize.so -> libspherize.so.MAJOR -> libspherize.so.MAJOR.MINOR.PATCH
set(SPHERIZE_SONAME "libspherize.so.${PROJECT_VERSION_MAJOR}")
set(SPHERIZE_REALNAME "libspherize.so.${PROJECT_VERSION}")
set(_cargo_out "${SPHERIZE_CARGO_TARGET_DIR}/release")
set(_stage "${PROJECT_BINARY_DIR}/lib")
add_custom_target(spherize_cargo ALL
    COMMAND ${CMAKE_COMMAND} -E env "CARGO_TARGET_DIR=${SPHERIZE_CARGO_TARGET_DIR}"
            ${CARGO_EXECUTABLE} build --release --locked --lib -p spherize
            --manifest-path "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml"
    COMMAND ${CMAKE_COMMAND} -E make_directory "${_stage}"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different "${_cargo_out}/libspherize.so" "${_stage}/${SPHERIZE_REALNAME}"
    COMMAND ${CMAKE_COMMAND} -E create_symlink "${SPHERIZE_REALNAME}" "${_stage}/${SPHERIZE_SONAME}"
    COMMAND ${CMAKE_COMMAND} -E create_symlink "${SPHERIZE_SONAME}" "${_stage}/libspherize.so"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different "${_cargo_out}/libspherize.a" "${_stage}/libspherize.a"
    BYPRODUCTS "${_cargo_out}/libspherize.so" "${_cargo_out}/libspherize.a"
               "${_stage}/${SPHERIZE_REALNAME}" "${_stage}/${SPHERIZE_SONAME}"
               "${_stage}/libspherize.so" "${_stage}/libspherize.a"
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
    COMMENT "cargo build --release (libspherize.so, libspherize.a)"
    USES_TERMINAL
    VERBATIM)

# System libraries a Rust staticlib needs on Linux (`rustc --print native-static-libs`).
set(SPHERIZE_STATIC_DEPS gcc_s util rt pthread m dl)

# --- Imported targets for this build tree (cpp_tests/ links these) ------------
add_library(spherize::spherize SHARED IMPORTED GLOBAL)
set_target_properties(spherize::spherize PROPERTIES
    IMPORTED_LOCATION "${_stage}/${SPHERIZE_REALNAME}"
    IMPORTED_SONAME "${SPHERIZE_SONAME}"
    INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/include")
add_dependencies(spherize::spherize spherize_cargo)

add_library(spherize::spherize_static STATIC IMPORTED GLOBAL)
set_target_properties(spherize::spherize_static PROPERTIES
    IMPORTED_LOCATION "${_stage}/libspherize.a"
    INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/include"
    INTERFACE_LINK_LIBRARIES "${SPHERIZE_STATIC_DEPS}")
add_dependencies(spherize::spherize_static spherize_cargo)

# --- Install ------------------------------------------------------------------
if(SPHERIZE_INSTALL)
    install(FILES include/spherize.h DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
    install(FILES "${_stage}/${SPHERIZE_REALNAME}" DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
    # The symlinks are installed as symlinks.
    install(FILES "${_stage}/${SPHERIZE_SONAME}" "${_stage}/libspherize.so" "${_stage}/libspherize.a"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}")

    set(SPHERIZE_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/spherize")
    configure_package_config_file(cmake/spherizeConfig.cmake.in
        "${PROJECT_BINARY_DIR}/spherizeConfig.cmake"
        INSTALL_DESTINATION "${SPHERIZE_CMAKE_DIR}"
        PATH_VARS CMAKE_INSTALL_LIBDIR CMAKE_INSTALL_INCLUDEDIR)
    # The SONAME carries the major version: so does compatibility.
    write_basic_package_version_file("${PROJECT_BINARY_DIR}/spherizeConfigVersion.cmake"
        VERSION ${PROJECT_VERSION}
        COMPATIBILITY SameMajorVersion)
    install(FILES "${PROJECT_BINARY_DIR}/spherizeConfig.cmake" "${PROJECT_BINARY_DIR}/spherizeConfigVersion.cmake"
        DESTINATION "${SPHERIZE_CMAKE_DIR}")

    list(JOIN SPHERIZE_STATIC_DEPS " -l" _static_deps)
    set(SPHERIZE_PC_LIBS_PRIVATE "-l${_static_deps}")
    # From <prefix>/<libdir>/pkgconfig back to <prefix>, so the .pc file is relocatable.
    file(RELATIVE_PATH SPHERIZE_PC_TO_PREFIX "/prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/prefix")
    string(REGEX REPLACE "/$" "" SPHERIZE_PC_TO_PREFIX "${SPHERIZE_PC_TO_PREFIX}")
    configure_file(cmake/spherize.pc.in "${PROJECT_BINARY_DIR}/spherize.pc" @ONLY)
    install(FILES "${PROJECT_BINARY_DIR}/spherize.pc" DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
endif()

# --- The Python package (pip install ./python: scikit-build-core) -------------
# Only the component spherize_python is installed into the wheel: the shared
# library as spherize/libspherize.so (wheels hold no symlinks; the binding
# loads it by path) and the spherize command, without debug information.
if(SKBUILD)
    set(_py_lib "${PROJECT_BINARY_DIR}/python/libspherize.so")
    if(CMAKE_STRIP)
        set(_strip_cmd ${CMAKE_STRIP} --strip-debug -o "${_py_lib}" "${_stage}/${SPHERIZE_REALNAME}")
    else()
        set(_strip_cmd ${CMAKE_COMMAND} -E copy "${_stage}/${SPHERIZE_REALNAME}" "${_py_lib}")
    endif()
    add_custom_command(OUTPUT "${_py_lib}"
        COMMAND ${CMAKE_COMMAND} -E make_directory "${PROJECT_BINARY_DIR}/python"
        COMMAND ${_strip_cmd}
        DEPENDS spherize_cargo "${_stage}/${SPHERIZE_REALNAME}"
        COMMENT "libspherize.so for the Python package"
        VERBATIM)
    add_custom_target(spherize_python_lib ALL DEPENDS "${_py_lib}")
    install(FILES "${_py_lib}" DESTINATION spherize COMPONENT spherize_python EXCLUDE_FROM_ALL
        PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
    # The spherize command too (it is also what spherize.batch runs per mesh),
    # into the environment's bin/.
    set(_py_cli "${PROJECT_BINARY_DIR}/python/spherize")
    if(CMAKE_STRIP)
        set(_strip_cli ${CMAKE_STRIP} --strip-debug -o "${_py_cli}" "${_cargo_out}/spherize")
    else()
        set(_strip_cli ${CMAKE_COMMAND} -E copy "${_cargo_out}/spherize" "${_py_cli}")
    endif()
    add_custom_target(spherize_python_cli ALL
        COMMAND ${CMAKE_COMMAND} -E env "CARGO_TARGET_DIR=${SPHERIZE_CARGO_TARGET_DIR}"
                ${CARGO_EXECUTABLE} build --release --locked -p spherize-cli --bin spherize
                --manifest-path "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml"
        COMMAND ${CMAKE_COMMAND} -E make_directory "${PROJECT_BINARY_DIR}/python"
        COMMAND ${_strip_cli}
        BYPRODUCTS "${_py_cli}"
        WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
        COMMENT "cargo build --release -p spherize-cli (the spherize command)"
        USES_TERMINAL
        VERBATIM)
    add_dependencies(spherize_python_cli spherize_cargo)
    install(PROGRAMS "${_py_cli}" DESTINATION "${SKBUILD_SCRIPTS_DIR}"
        COMPONENT spherize_python EXCLUDE_FROM_ALL)
endif()

# --- Tests --------------------------------------------------------------------
if(SPHERIZE_BUILD_TESTS)
    enable_testing()
    if(NOT SPHERIZE_INSTALL)
        message(FATAL_ERROR "SPHERIZE_BUILD_TESTS needs SPHERIZE_INSTALL (the consumer tests install first)")
    endif()
    include(cmake/ConsumerTests.cmake)
    if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/cpp_tests/CMakeLists.txt")
        add_subdirectory(cpp_tests)
    endif()
endif()
