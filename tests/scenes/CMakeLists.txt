tamar_add_gtest(NAME test_scenes_offscreen SOURCES test_offscreen.cpp LIBS tamar::scenes)
