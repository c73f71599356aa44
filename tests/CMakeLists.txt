include(GoogleTest)
# One test executable per module: tests/<module>/test_*.cpp -> test_<module>
# (one link per module keeps build time down; ctest still sees every TEST separately).
set(GRAINLAB_TEST_MODULES core io imaging packing dem xrd fusion diagnose apps)
foreach(mod ${GRAINLAB_TEST_MODULES})
  file(GLOB TSRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${mod}/test_*.cpp)
  if(TSRC)
    if(mod STREQUAL "apps")
      set(deps grainlab::diagnose grainlab::fusion grainlab::io)
    else()
      set(deps grainlab::${mod})
    endif()
    grainlab_test(NAME test_${mod} SOURCES ${TSRC} DEPS ${deps} LABELS ${mod})
    target_include_directories(test_${mod} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
    if(mod STREQUAL "apps")
      add_dependencies(test_apps grainlab)
      target_compile_definitions(test_apps PRIVATE GRAINLAB_EXE="$<TARGET_FILE:grainlab>")
    endif()
  endif()
endforeach()

# End-to-end demo (fixture) and its checks in real clients: ParaView (pvbatch) and headless Chromium.
set(DEMO_OUT ${CMAKE_CURRENT_BINARY_DIR}/demo-e2e)
add_test(NAME demo_end_to_end COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/apps/demo_e2e.sh $<TARGET_FILE:grainlab> ${DEMO_OUT})
set_tests_properties(demo_end_to_end PROPERTIES FIXTURES_SETUP demo_out TIMEOUT 900 LABELS "apps;e2e" RUN_SERIAL TRUE)
add_test(NAME demo_outputs_in_paraview
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_paraview.sh ${DEMO_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/apps/demo_paraview_spec.json)
set_tests_properties(demo_outputs_in_paraview PROPERTIES FIXTURES_REQUIRED demo_out SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE
                     LABELS "apps;e2e;paraview")
add_test(NAME demo_report_in_chromium COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_report_chromium.sh ${DEMO_OUT}/report.html 3)
set_tests_properties(demo_report_in_chromium PROPERTIES FIXTURES_REQUIRED demo_out SKIP_RETURN_CODE 77 TIMEOUT 300
                     LABELS "apps;e2e;chromium")
