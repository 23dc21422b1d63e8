tamar_add_gtest(NAME test_scenes_offscreen SOURCES test_offscreen.cpp LIBS tamar::scenes)
tamar_add_gtest(NAME test_scenes_render SOURCES test_render.cpp LIBS tamar::scenes)
tamar_add_gtest(NAME test_scenes_estuary SOURCES test_estuary.cpp LIBS tamar::scenes)
tamar_add_gtest(NAME test_scenes_realism SOURCES test_realism.cpp LIBS tamar::scenes tamar::test_support)
