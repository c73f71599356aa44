file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
grainlab_module(NAME diagnose SOURCES ${SOURCES} PUBLIC_DEPS grainlab::xrd PRIVATE_DEPS PkgConfig::TOMLPP fmt::fmt Eigen3::Eigen)
# The DEM forward model needs dem::runExperiment (dem/src/scenario.cpp); until it exists diagnose uses
# its reduced-order column model only.
if(EXISTS ${CMAKE_SOURCE_DIR}/dem/src/scenario.cpp)
  target_compile_definitions(grainlab_diagnose PRIVATE GRAINLAB_DIAGNOSE_WITH_DEM=1)
endif()
# Independent simulations over MPI ranks (`mpirun -np P grainlab diagnose ...`, distributed.h).
option(GRAINLAB_WITH_MPI "distribute diagnose's simulations over MPI ranks when MPI is found" ON)
if(GRAINLAB_WITH_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    target_link_libraries(grainlab_diagnose PRIVATE MPI::MPI_CXX)
    target_compile_definitions(grainlab_diagnose PRIVATE GRAINLAB_DIAGNOSE_WITH_MPI=1)
    message(STATUS "grainlab: diagnose with MPI (${MPI_CXX_LIBRARIES})")
  else()
    message(STATUS "grainlab: MPI not found; diagnose runs its simulations on threads only")
  endif()
endif()
