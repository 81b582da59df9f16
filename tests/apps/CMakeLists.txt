pilelab_add_tests(test_apps
  SOURCES test_cli.cpp test_config.cpp test_lab_view.cpp
  LIBS pilelab_apps)
add_dependencies(test_apps pilelab)
