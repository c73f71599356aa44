file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
grainlab_module(NAME diagnose SOURCES ${SOURCES} PUBLIC_DEPS grainlab::xrd PRIVATE_DEPS PkgConfig::TOMLPP fmt::fmt Eigen3::Eigen)
# The DEM forward model needs dem::runExperiment (dem/src/scenario.cpp); until it exists diagnose uses
# its reduced-order column model only.
if(EXISTS ${CMAKE_SOURCE_DIR}/dem/src/scenario.cpp)
  target_compile_definitions(grainlab_diagnose PRIVATE GRAINLAB_DIAGNOSE_WITH_DEM=1)
endif()
