tamar_add_gtest(NAME test_estimator_messages SOURCES test_messages.cpp LIBS tamar::estimator)
