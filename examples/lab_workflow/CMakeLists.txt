# The lab_workflow example (examples/lab_workflow/README.md): lab_photos draws its photos.
add_executable(lab_photos make_photos.cpp)
target_link_libraries(lab_photos PRIVATE pilelab_vision pilelab_data pilelab_warnings)
