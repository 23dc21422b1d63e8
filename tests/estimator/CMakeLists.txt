find_package(opengv REQUIRED)  # tests only: the side-by-side with OpenGV's known-rotation solvers
tamar_add_gtest(NAME test_estimator_messages SOURCES test_messages.cpp LIBS tamar::estimator)
tamar_add_gtest(NAME test_estimator_orientation SOURCES test_orientation.cpp LIBS tamar::estimator)
tamar_add_gtest(NAME test_estimator_translation SOURCES test_translation.cpp LIBS tamar::estimator tamar::synthetic)
tamar_add_gtest(NAME test_estimator_mlesac SOURCES test_mlesac.cpp LIBS tamar::estimator tamar::synthetic opengv)
tamar_add_gtest(NAME test_estimator_refiner SOURCES test_refiner.cpp LIBS tamar::estimator tamar::synthetic)
tamar_add_gtest(NAME test_estimator_tracker SOURCES test_tracker.cpp LIBS tamar::estimator tamar::synthetic opencv_imgcodecs)
tamar_add_gtest(NAME test_estimator_visual_odometry SOURCES test_visual_odometry.cpp LIBS tamar::estimator tamar::synthetic opencv_imgcodecs)
tamar_add_gtest(NAME test_estimator_euroc_orientation SOURCES test_euroc_orientation.cpp LIBS tamar::estimator)
