# The dependency arrows (docs/architecture.md): the tree follows them, and the checker refuses a
# planted violation of each kind (include, link, folder reference), so it is known to bite.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME architecture.TreeFollowsTheArrows
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/check-architecture ${CMAKE_SOURCE_DIR})
add_test(NAME architecture.PlantedViolationsAreRefused
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/planted_violations.sh ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/check-architecture)
set_tests_properties(architecture.TreeFollowsTheArrows architecture.PlantedViolationsAreRefused
                     PROPERTIES LABELS unit TIMEOUT 60)
