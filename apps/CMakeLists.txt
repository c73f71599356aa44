file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/grainlab/*.cpp)
add_executable(grainlab ${APP_SOURCES})
target_link_libraries(grainlab PRIVATE grainlab::diagnose grainlab::fusion grainlab::io CLI11::CLI11 spdlog::spdlog)
install(TARGETS grainlab RUNTIME DESTINATION bin)
