# texel_test(NAME SOURCES...): a GoogleTest binary, one CTest case per TEST (gtest_discover_tests).
# Tests that need a GL context live in *_gltest binaries, labelled `gltest` so CI can select them
# (`ctest -L gltest`, or `ctest -LE gltest` for the GL-free ones).
set(TEXEL_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
add_library(texel_test_support STATIC support/test_support.cpp)
target_include_directories(texel_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(texel_test_support PUBLIC texel GTest::gtest)
target_compile_definitions(texel_test_support PUBLIC TEXEL_TEST_DATA="${TEXEL_TEST_DATA}"
  TEXEL_CLI="$<TARGET_FILE:texel_cli>")

function(texel_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE texel_test_support GTest::gtest_main)
  add_dependencies(${name} texel_cli)
  set(props TIMEOUT 600)
  if(name MATCHES "_gltest$")
    list(APPEND props LABELS gltest)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
endfunction()

include(core/tests.cmake)
include(io/tests.cmake)
include(gpu/tests.cmake)
include(synth/tests.cmake)
include(render/tests.cmake)
include(eval/tests.cmake)
include(view/tests.cmake)
include(register/tests.cmake OPTIONAL)
