# tamar::ours — `tamar`, our estimator: everything we know (docs/tamar.md). It builds on the peers'
# keyframe map (estimator/peers) and goes beyond it where the peers must stay as the field builds
# them: the map is metric and in the world from the GPS track, the boat's dynamics regularise the
# bundle adjustment, and each run reports how much of the answer came from the images.
tamar_add_library(NAME ours
  SOURCES
    src/information_budget.cpp
    src/tamar_odometry.cpp
  PUBLIC_DEPS tamar::peers tamar::estimator
  PRIVATE_DEPS)
