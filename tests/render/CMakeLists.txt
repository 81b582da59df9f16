# Render tests: meshes and cameras without GL, pictures of tiny scenes through OSMesa and EGL,
# a golden image, the lab view's scale and the command line's errors.
pilelab_add_tests(test_render
  SOURCES render_fixture.cpp test_mesh.cpp test_camera.cpp test_pictures.cpp test_golden.cpp
          test_lab_view.cpp test_cli.cpp
  LIBS pilelab_render pilelab_data)
target_compile_definitions(test_render PRIVATE
  PILELAB_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
# The figure style read back from PDF (zlib), PNG (pHYs, OpenCV) and the layout record.
find_package(ZLIB REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
pilelab_add_tests(test_plots SOURCES test_plots.cpp LIBS pilelab_plots ZLIB::ZLIB ${OpenCV_LIBS})
target_include_directories(test_plots SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
