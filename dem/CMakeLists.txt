file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(SOURCES)
  grainlab_module(NAME dem SOURCES ${SOURCES} PUBLIC_DEPS grainlab::packing PRIVATE_DEPS OpenMP::OpenMP_CXX)
  target_compile_options(grainlab_dem PRIVATE $<$<CONFIG:Release>:-O3>)
  # sqrt without errno and FP operations without user-visible traps (no code here enables FP exceptions):
  # lets the bond and integrator loops vectorise. Neither option changes a result (no reassociation,
  # no contraction, signed zeros and NaNs kept); docs/performance.md.
  target_compile_options(grainlab_dem PRIVATE -fno-math-errno -fno-trapping-math)
else()
  add_library(grainlab_dem INTERFACE)
  add_library(grainlab::dem ALIAS grainlab_dem)
  target_include_directories(grainlab_dem INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(grainlab_dem INTERFACE grainlab::packing)
endif()
