find_package(Ceres REQUIRED)
tamar_add_gtest(NAME test_ours_tamar SOURCES test_tamar.cpp LIBS tamar::ours tamar::synthetic)
tamar_add_gtest(NAME test_ours_information SOURCES test_information_budget.cpp LIBS tamar::ours Ceres::ceres)
