find_package(Ceres REQUIRED)
tamar_add_gtest(NAME test_peers_relative_motion SOURCES test_relative_motion.cpp LIBS tamar::peers)
tamar_add_gtest(NAME test_peers_bundle_adjustment SOURCES test_bundle_adjustment.cpp LIBS tamar::peers Ceres::ceres)
tamar_add_gtest(NAME test_peers_keyframe SOURCES test_keyframe_peers.cpp LIBS tamar::peers tamar::synthetic)
