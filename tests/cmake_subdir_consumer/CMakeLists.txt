# A project that vendors spherize's source and adds it with add_subdirectory:
#     add_subdirectory(third_party/spherize)
#     target_link_libraries(my_app PRIVATE spherize::spherize)
# Run by ctest of the main project (test cmake_subdir_consumer), with
# SPHERIZE_SOURCE_DIR the repository.
cmake_minimum_required(VERSION 3.25)
project(spherize_subdir_consumer LANGUAGES C CXX)

set(SPHERIZE_SOURCE_DIR "" CACHE PATH "the spherize source tree to add")
if(NOT EXISTS "${SPHERIZE_SOURCE_DIR}/CMakeLists.txt")
    message(FATAL_ERROR "SPHERIZE_SOURCE_DIR='${SPHERIZE_SOURCE_DIR}' is not the spherize source tree")
endif()
add_subdirectory("${SPHERIZE_SOURCE_DIR}" spherize)

include("${CMAKE_CURRENT_SOURCE_DIR}/../cmake_vendored_targets.cmake")
