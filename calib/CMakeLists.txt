# pilelab_calib: mixture theory, scaling-law fits, calibration. Reads sim/ and data/.
add_library(pilelab_calib STATIC
  mixture.cpp
  runner.cpp
  scaling.cpp
)
add_library(pilelab::calib ALIAS pilelab_calib)
target_include_directories(pilelab_calib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pilelab_calib PUBLIC pilelab_data pilelab_sim pilelab_version PRIVATE pilelab_warnings)

# Calibration (calib/README.md, "Calibration"): NLopt's C++ library (nlopt_cxx, not the C-only
# nlopt: with the latter some algorithms throw "invalid argument").
find_package(NLopt REQUIRED CONFIG PATHS /usr/lib/x86_64-linux-gnu/cmake/nlopt_cxx NO_DEFAULT_PATH)
target_sources(pilelab_calib PRIVATE calibrate.cpp dem_model.cpp objective.cpp surrogate.cpp)
target_link_libraries(pilelab_calib PRIVATE NLopt::nlopt_cxx)
