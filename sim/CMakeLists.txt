# pilelab_sim: the DEM engine. Knows Eigen, voro++, OpenMP and the standard library only.
add_library(pilelab_sim STATIC
  contact_law.cpp
  contact_model.cpp
  neighbor_list.cpp
  observables.cpp
  particles.cpp
  poly_contacts.cpp
  poly/contact.cpp
  poly/erosion.cpp
  poly/mass.cpp
  poly/polyhedron.cpp
  poly/shape_table.cpp
  poly/voronoi_column.cpp
  poly/walls.cpp
  run.cpp
  scenario.cpp
  settings.cpp
  settings_table.cpp
  sphere_contacts.cpp
  sphere_gamma_avx2.cpp
  world.cpp
)
# The only file built for AVX2 (no FMA: -ffp-contract=off holds, the same bits as the scalar
# law); called after a run-time check of the CPU (sphere_gamma_avx2.h).
set_source_files_properties(sphere_gamma_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2")
add_library(pilelab::sim ALIAS pilelab_sim)
target_include_directories(pilelab_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pilelab_sim PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX PRIVATE pilelab_warnings)
# voro++ (Voronoi column builder, erosion) is private to the library: no sim header includes it.
target_include_directories(pilelab_sim SYSTEM PRIVATE ${VORO_INC})
target_link_libraries(pilelab_sim PRIVATE ${VORO_LIB})
