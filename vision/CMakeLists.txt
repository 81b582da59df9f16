# pilelab_vision: photos of piles and tilt-test videos -> measurements and experiment tables.
# May use data/ and OpenCV; never sim/ or apps/ (see vision/README.md).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d aruco)
find_package(JPEG REQUIRED) # photo.cpp decodes JPEGs once with libjpeg to find damaged ones
add_library(pilelab_vision STATIC
  aruco_adapter.cpp
  batch.cpp
  photo.cpp
  pile.cpp
  plane_map.cpp
  segment.cpp
  sidecar.cpp
  synth.cpp
  tilt.cpp
)
add_library(pilelab::vision ALIAS pilelab_vision)
target_include_directories(pilelab_vision PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(pilelab_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(pilelab_vision PUBLIC pilelab_data ${OpenCV_LIBS}
                      PRIVATE JPEG::JPEG pilelab_warnings)
