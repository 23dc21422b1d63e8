# tamar::hil — the bench: sensor sources (recorded, real drivers), emitters, recording. It links the
# estimator and the wire codecs only, never the simulator or the renderer: what needs those (the
# `sim:` sources, the rendered route) is wired in tools/ (docs/architecture.md).
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
pkg_check_modules(LIBGPS REQUIRED IMPORTED_TARGET libgps)

tamar_add_library(NAME hil
  SOURCES
    src/capabilities.cpp
    src/sources.cpp
    src/serial_port.cpp
    src/siimu02_driver.cpp
    src/emitters.cpp
    src/gps_sources.cpp
    src/aravis_camera.cpp
    src/recording.cpp
    src/source_spec.cpp
    src/dispatcher.cpp
    src/session.cpp
    src/paced_sources.cpp
    src/render_ahead.cpp
  PUBLIC_DEPS tamar::estimator tamar::wire
  PRIVATE_DEPS PkgConfig::ARAVIS PkgConfig::LIBGPS util opencv_imgcodecs nlohmann_json::nlohmann_json)
