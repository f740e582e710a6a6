# ParaView opens every kind of output (issue 17): the real readers through pvpython, skipped (exit 77)
# where Debian's paraview is not installed (.ci/run installs it; scripts/test lists skipped tests).
add_test(NAME paraview.outputs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/paraview_outputs.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(paraview.outputs PROPERTIES LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77
                     ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
# scripts/render makes a picture of a coupled and a prescribed-particle run (pvbatch; Xvfb without a
# display), skipped (exit 77) where those are absent.
add_test(NAME paraview.render
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(paraview.render PROPERTIES LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77
                     ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
