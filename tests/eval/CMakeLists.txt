# Trajectory evaluation (tamar::eval): the paper's metric, ATE/RPE/truth, file formats, plots, CLI.
pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)  # test_eval_io makes geodesic fixtures
tamar_add_gtest(NAME test_eval_reference_figures SOURCES test_reference_figures.cpp LIBS tamar::eval)
tamar_add_gtest(NAME test_eval_paper_metric SOURCES test_paper_metric.cpp LIBS tamar::eval)
tamar_add_gtest(NAME test_eval_metrics SOURCES test_metrics.cpp LIBS tamar::eval)
tamar_add_gtest(NAME test_eval_io SOURCES test_io.cpp LIBS tamar::eval PkgConfig::GEOGRAPHICLIB)
tamar_add_gtest(NAME test_eval_statistics SOURCES test_statistics.cpp LIBS tamar::eval)
tamar_add_gtest(NAME test_eval_plots SOURCES test_plots.cpp LIBS tamar::eval opencv_imgcodecs LABELS integration)
tamar_add_gtest(NAME test_eval_cli SOURCES test_cli_eval.cpp LIBS tamar::eval nlohmann_json::nlohmann_json
                LABELS integration)
add_dependencies(test_eval_cli tamar)
