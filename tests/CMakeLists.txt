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
  if(PILELAB_SANITIZE)
    set(spec "~[slow]")
  endif()
  catch_discover_tests(${name} TEST_SPEC ${spec} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       PROPERTIES TIMEOUT 900 COST ${A_COST}
                                  ENVIRONMENT "OMP_NUM_THREADS=2;OMP_WAIT_POLICY=passive")
endfunction()

foreach(dir sim data apps calib vision render)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

add_test(NAME format_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/format_check.sh ${PROJECT_SOURCE_DIR})
