# pilelab_data: HDF5 run files, packing import, experiment tables. Reads sim types.
find_package(ZLIB REQUIRED)
add_library(pilelab_data STATIC
  docs.cpp
  experiment_table.cpp
  h5.cpp
  lammps_dump.cpp
  packing_file.cpp
  result_file.cpp
  run_file.cpp
  vtk_export.cpp
)
add_library(pilelab::data ALIAS pilelab_data)
target_include_directories(pilelab_data PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(pilelab_data PUBLIC pilelab_sim pilelab_version ${HDF5_C_LIBRARIES} ZLIB::ZLIB
                      PRIVATE pilelab_warnings)
