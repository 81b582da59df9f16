# pilelab_render: headless OpenGL pictures of run files (OSMesa or EGL surfaceless, llvmpipe).
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_library(pilelab_render STATIC
  camera.cpp
  gl_api.cpp
  gl_context.cpp
  gl_context_egl.cpp
  gl_context_osmesa.cpp
  gl_objects.cpp
  instances.cpp
  lab_scale.cpp
  overlay.cpp
  photo_look.cpp
  render_job.cpp
  renderer.cpp
  run_data.cpp
  scene_data.cpp
  settings.cpp
  shaders.cpp
  sphero_mesh.cpp
  synthetic.cpp
)
add_library(pilelab::render ALIAS pilelab_render)
target_include_directories(pilelab_render PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(pilelab_render SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# GL entry points are loaded at run time through OSMesaGetProcAddress / eglGetProcAddress
# (render/gl_api.h), so neither libGL nor libOpenGL is linked.
target_link_libraries(pilelab_render PUBLIC pilelab_data pilelab_sim ${OpenCV_LIBS}
                      PRIVATE PkgConfig::OSMESA PkgConfig::EGL pilelab_warnings)

# pilelab_plots: journal-style 2-D plots with PLplot (no GL): pilelab figures.
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++)
add_library(pilelab_plots STATIC plots.cpp)
target_include_directories(pilelab_plots PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pilelab_plots PRIVATE PkgConfig::PLPLOT pilelab_warnings)
