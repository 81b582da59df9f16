# Catch2 (v2) tests, one executable per module folder; ctest sees every TEST_CASE.
find_package(Catch2 REQUIRED)
include(Catch)

add_library(pilelab_catch_main OBJECT catch_main.cpp)
target_link_libraries(pilelab_catch_main PUBLIC Catch2::Catch2)

# pilelab_add_tests(<name> SOURCES ... LIBS ...)
function(pilelab_add_tests name)
  # COST: a ctest cost for every test of the executable; ctest -j starts costly tests first, so a
  # long test does not start last and run alone at the end.
  cmake_parse_arguments(A "" "COST" "SOURCES;LIBS" ${ARGN})
  if(NOT A_COST)
    set(A_COST 0)
  endif()
  add_executable(${name} ${A_SOURCES} $<TARGET_OBJECTS:pilelab_catch_main>)
  target_link_libraries(${name} PRIVATE Catch2::Catch2 ${A_LIBS} pilelab_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    PILELAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PILELAB_EXE="$<TARGET_FILE:pilelab>"
    PILELAB_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  # the sanitizer build (-DPILELAB_SANITIZE=ON, CI's second job) registers only the fast tests:
  # a test tagged [slow] runs in the normal build only
  set(spec "")
  set(env "OMP_NUM_THREADS=2;OMP_WAIT_POLICY=passive")
  if(PILELAB_SANITIZE)
    set(spec "~[slow]")
    list(APPEND env "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp")
  endif()
  catch_discover_tests(${name} TEST_SPEC ${spec} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       PROPERTIES TIMEOUT 900 COST ${A_COST})
  # The environment is set by a script that ctest runs after the discovered tests' own file:
  # Catch2 2.13's PROPERTIES would split "A=1;B=2" into separate arguments, so only A reached
  # the tests.
  set(env_script ${CMAKE_CURRENT_BINARY_DIR}/${name}_environment.cmake)
  file(WRITE ${env_script}
       "if(${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES ENVIRONMENT \"${env}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${env_script})
endfunction()

# The test folders to build and register; the sanitizer job (./setup.sh --sanitize) takes apps.
set(PILELAB_TEST_DIRS "sim;data;apps;calib;vision;render" CACHE STRING
    "test folders under tests/ to build and register with ctest")
foreach(dir ${PILELAB_TEST_DIRS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

add_test(NAME format_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/format_check.sh ${PROJECT_SOURCE_DIR})
