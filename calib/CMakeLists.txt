# pilelab_calib: mixture theory, scaling-law fits, case runner, sweeps, analysis. Reads sim/ and
# data/; MPI (optional, PILELAB_MPI) for sweeps over ranks.
option(PILELAB_MPI "Build MPI support for pilelab sweep (if MPI is found)" ON)
add_library(pilelab_calib STATIC
  analysis.cpp
  mixture.cpp
  results_table.cpp
  runner.cpp
  scaling.cpp
  sweep.cpp
  sweep_mpi.cpp
)
add_library(pilelab::calib ALIAS pilelab_calib)
target_include_directories(pilelab_calib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pilelab_calib PUBLIC pilelab_data pilelab_sim pilelab_version PRIVATE pilelab_warnings)
if(PILELAB_MPI)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    target_compile_definitions(pilelab_calib PRIVATE PILELAB_WITH_MPI)
    target_link_libraries(pilelab_calib PRIVATE MPI::MPI_CXX)
    message(STATUS "pilelab: MPI sweeps enabled (${MPI_CXX_LIBRARIES})")
  else()
    message(STATUS "pilelab: MPI not found; pilelab sweep runs without MPI (shards still work)")
  endif()
endif()
set(PILELAB_HAVE_MPI ${MPI_CXX_FOUND} PARENT_SCOPE)

# Calibration (calib/README.md, "Calibration"): NLopt's C++ library (nlopt_cxx, not the C-only
# nlopt: with the latter some algorithms throw "invalid argument").
find_package(NLopt REQUIRED CONFIG PATHS /usr/lib/x86_64-linux-gnu/cmake/nlopt_cxx NO_DEFAULT_PATH)
target_sources(pilelab_calib PRIVATE calibrate.cpp dem_model.cpp objective.cpp surrogate.cpp)
target_link_libraries(pilelab_calib PRIVATE NLopt::nlopt_cxx)
