pilelab_add_tests(test_data
  SOURCES test_lammps_dump.cpp test_run_file.cpp test_run_file_poly.cpp
  LIBS pilelab_data pilelab_sim)

# ParaView, where it is installed (not a build dependency): its readers open a run's .xdmf
find_program(PILELAB_PVBATCH pvbatch)
find_program(PILELAB_XVFB_RUN xvfb-run)
if(PILELAB_PVBATCH AND PILELAB_XVFB_RUN)
  set(pv_dir ${CMAKE_CURRENT_BINARY_DIR}/tmp/paraview)
  add_test(NAME paraview_reads_xdmf
    COMMAND bash -c "mkdir -p ${pv_dir} && $<TARGET_FILE:pilelab> demo --shape voronoi -q -o ${pv_dir}/pv.h5 && ${PILELAB_XVFB_RUN} -a ${PILELAB_PVBATCH} ${CMAKE_CURRENT_SOURCE_DIR}/paraview_reads_xdmf.py ${pv_dir}/pv.xdmf 100")
endif()
if(PILELAB_PVBATCH AND PILELAB_XVFB_RUN)
  add_test(NAME paraview_reads_vtk_export
    COMMAND bash -c "mkdir -p ${pv_dir} && $<TARGET_FILE:pilelab> demo --shape voronoi -q -o ${pv_dir}/pvx.h5 && $<TARGET_FILE:pilelab> export ${pv_dir}/pvx.h5 --vtk ${pv_dir}/vtk && ${PILELAB_XVFB_RUN} -a ${PILELAB_PVBATCH} ${CMAKE_CURRENT_SOURCE_DIR}/paraview_reads_vtk.py ${pv_dir}/vtk/pvx.pvd && $<TARGET_FILE:pilelab> export ${pv_dir}/pvx.h5 --vtk ${pv_dir}/vtk_rounded --rounded --snapshot 0 && ${PILELAB_XVFB_RUN} -a ${PILELAB_PVBATCH} ${CMAKE_CURRENT_SOURCE_DIR}/paraview_reads_vtk.py ${pv_dir}/vtk_rounded/pvx.pvd --normals")
endif()
