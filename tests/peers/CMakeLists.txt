tamar_add_gtest(NAME test_peers_relative_motion SOURCES test_relative_motion.cpp LIBS tamar::peers)
