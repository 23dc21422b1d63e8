tamar_add_gtest(NAME test_config_reader SOURCES test_key_suggestion.cpp test_reader.cpp LIBS tamar::config)
