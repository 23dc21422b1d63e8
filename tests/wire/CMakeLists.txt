tamar_add_gtest(NAME test_wire_siimu02 SOURCES test_siimu02.cpp LIBS tamar::wire)
tamar_add_gtest(NAME test_wire_nmea SOURCES test_nmea.cpp LIBS tamar::wire nlohmann_json::nlohmann_json)
