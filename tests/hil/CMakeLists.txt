tamar_add_gtest(NAME test_hil_imu SOURCES test_hil_imu.cpp LIBS tamar::hil LABELS unit TIMEOUT 60)
tamar_add_gtest(NAME test_hil_camera SOURCES test_hil_camera.cpp LIBS tamar::hil LABELS unit TIMEOUT 60)
tamar_add_gtest(NAME test_hil_gps SOURCES test_hil_gps.cpp LIBS tamar::hil nlohmann_json::nlohmann_json LABELS integration TIMEOUT 120)
tamar_add_gtest(NAME test_hil_recording SOURCES test_hil_recording.cpp LIBS tamar::hil LABELS unit TIMEOUT 60)
tamar_add_gtest(NAME test_hil_cli SOURCES test_hil_cli.cpp LIBS tamar::hil LABELS integration TIMEOUT 120)
add_dependencies(test_hil_cli tamar)
tamar_add_gtest(NAME test_hil_session SOURCES test_hil_session.cpp LIBS tamar::hil LABELS integration TIMEOUT 60)
# emit all -> pty / gpsd / GigE camera on 127.0.0.1 -> tamar hil, vs tamar run; then tamar replay.
tamar_add_gtest(NAME test_hil_end_to_end SOURCES test_hil_end_to_end.cpp LIBS nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 600 RESOURCE_LOCK gvcp_127.0.0.1)  # one GigE camera per address
add_dependencies(test_hil_end_to_end tamar)
tamar_add_gtest(NAME test_hil_render_ahead SOURCES test_hil_render_ahead.cpp LIBS tamar::hil LABELS unit TIMEOUT 60)
tamar_add_gtest(NAME test_hil_order SOURCES test_hil_order.cpp LIBS tamar::hil LABELS unit TIMEOUT 60)
tamar_add_gtest(NAME test_hil_watchdog SOURCES test_hil_watchdog.cpp LIBS tamar::hil LABELS integration TIMEOUT 60)
