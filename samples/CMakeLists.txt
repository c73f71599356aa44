add_executable(sample_oedometer_api oedometer_api.cpp)
target_link_libraries(sample_oedometer_api PRIVATE grainlab::dem)
target_compile_definitions(sample_oedometer_api PRIVATE GRAINLAB_SHARED_DIR="${GRAINLAB_SHARED_DIR}")
if(GRAINLAB_BUILD_TESTS)
  # wall friction must lower the bottom/top platen force ratio below 0.9 (Janssen)
  add_test(NAME sample_oedometer_api COMMAND sample_oedometer_api)
  set_tests_properties(sample_oedometer_api PROPERTIES LABELS "samples" TIMEOUT 300 SKIP_RETURN_CODE 77
                       PASS_REGULAR_EXPRESSION "mu_wall 0.3: .*bottom/top force 0\\.[0-8]")
endif()
