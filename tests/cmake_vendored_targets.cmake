# Shared by tests/cmake_subdir_consumer and tests/cmake_fetch_consumer: once
# spherize is part of the build (add_subdirectory or FetchContent), the same
# programs as tests/cmake_consumer (the find_package user) build and run
# against spherize::spherize and spherize::spherize_static.
foreach(t spherize::spherize spherize::spherize_static)
    if(NOT TARGET ${t})
        message(FATAL_ERROR "the vendored spherize gives no target ${t}")
    endif()
endforeach()
get_target_property(_type spherize::spherize TYPE)
if(NOT _type STREQUAL "SHARED_LIBRARY")
    message(FATAL_ERROR "spherize::spherize is a ${_type}, not a SHARED_LIBRARY")
endif()
# Vendored, spherize adds neither tests nor install rules of its own by default.
if(SPHERIZE_BUILD_TESTS OR SPHERIZE_INSTALL)
    message(FATAL_ERROR "vendored spherize: SPHERIZE_BUILD_TESTS=${SPHERIZE_BUILD_TESTS} SPHERIZE_INSTALL=${SPHERIZE_INSTALL}, expected OFF")
endif()

set(_src "${CMAKE_CURRENT_LIST_DIR}/cmake_consumer")
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 11)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(strict -Wall -Wextra -Werror -pedantic)

add_executable(consumer_shared "${_src}/consumer.c")
target_link_libraries(consumer_shared PRIVATE spherize::spherize m)
target_compile_options(consumer_shared PRIVATE ${strict})

add_executable(consumer_static "${_src}/consumer.c")
target_link_libraries(consumer_static PRIVATE spherize::spherize_static m)
target_compile_options(consumer_static PRIVATE ${strict})

add_executable(consumer_cxx "${_src}/consumer.cpp")
target_link_libraries(consumer_cxx PRIVATE spherize::spherize)
target_compile_options(consumer_cxx PRIVATE ${strict})

enable_testing()
foreach(t consumer_shared consumer_static consumer_cxx)
    add_test(NAME ${t} COMMAND ${t})
endforeach()
add_test(NAME runtime_dependencies
    COMMAND ${CMAKE_COMMAND}
        -D "SHARED=$<TARGET_FILE:consumer_shared>"
        -D "STATIC=$<TARGET_FILE:consumer_static>"
        -P "${_src}/check_dependencies.cmake")
