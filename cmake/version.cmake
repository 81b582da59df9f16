# Build-time provenance: pilelab_version (a tiny library) holds the version and the git revision
# of the source tree, regenerated on every build so a run file always names the code that made it.
set(PILELAB_VERSION_CPP ${CMAKE_BINARY_DIR}/generated/pilelab_version.cpp)
add_custom_target(pilelab_version_gen
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${PILELAB_VERSION_CPP}
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/write_version.cmake
  BYPRODUCTS ${PILELAB_VERSION_CPP}
  COMMENT "pilelab: recording the git revision")
add_library(pilelab_version STATIC ${PILELAB_VERSION_CPP})
add_dependencies(pilelab_version pilelab_version_gen)
target_include_directories(pilelab_version PUBLIC ${CMAKE_SOURCE_DIR})
