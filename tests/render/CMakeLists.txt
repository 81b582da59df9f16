# Render tests: meshes and cameras without GL, pictures of tiny scenes through OSMesa and EGL,
# a golden image, the lab view's scale and the command line's errors.
pilelab_add_tests(test_render
  SOURCES render_fixture.cpp test_mesh.cpp test_camera.cpp test_pictures.cpp test_golden.cpp
          test_lab_view.cpp test_cli.cpp
  LIBS pilelab_render pilelab_data)
target_compile_definitions(test_render PRIVATE
  PILELAB_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
