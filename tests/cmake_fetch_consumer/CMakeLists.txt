# A project that gets spherize with FetchContent, as a user's would:
#     include(FetchContent)
#     FetchContent_Declare(spherize GIT_REPOSITORY <the spherize repository> GIT_TAG <a tag or commit>)
#     FetchContent_MakeAvailable(spherize)
#     target_link_libraries(my_app PRIVATE spherize::spherize)
# Run by ctest of the main project (test cmake_fetch_consumer): it clones the
# repository it is given (SPHERIZE_GIT_REPOSITORY, SPHERIZE_GIT_TAG), or, with
# FETCHCONTENT_SOURCE_DIR_SPHERIZE set (CMake's own override), uses that tree.
cmake_minimum_required(VERSION 3.25)
project(spherize_fetch_consumer LANGUAGES C CXX)

set(SPHERIZE_GIT_REPOSITORY "" CACHE STRING "the spherize git repository (URL or path)")
set(SPHERIZE_GIT_TAG "main" CACHE STRING "the tag, branch or commit to build")

include(FetchContent)
FetchContent_Declare(spherize
    GIT_REPOSITORY "${SPHERIZE_GIT_REPOSITORY}"
    GIT_TAG "${SPHERIZE_GIT_TAG}"
    GIT_SHALLOW FALSE)
FetchContent_MakeAvailable(spherize)
message(STATUS "spherize from ${spherize_SOURCE_DIR}")

include("${CMAKE_CURRENT_SOURCE_DIR}/../cmake_vendored_targets.cmake")
