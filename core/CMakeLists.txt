configure_file(grainlab_version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/grainlab_version.h @ONLY)

# grainlab::core — light: Eigen, fmt, nlohmann-json only (included everywhere).
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
grainlab_module(NAME core SOURCES ${CORE_SOURCES}
  PUBLIC_DEPS Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE_DEPS spdlog::spdlog)
target_include_directories(grainlab_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# grainlab::io — HDF5, VTK, OpenVDB, TIFF, raw/NRRD readers and writers. Public headers do not
# include the heavy libraries; only io/src/*.cpp do.
file(GLOB IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/io/src/*.cpp)
if(IO_SOURCES)
  add_library(grainlab_io ${IO_SOURCES})
  add_library(grainlab::io ALIAS grainlab_io)
  target_include_directories(grainlab_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/io/include)
  target_link_libraries(grainlab_io PUBLIC grainlab::core
    PRIVATE ${HDF5_C_LIBRARIES} TIFF::TIFF ZLIB::ZLIB OpenVDB::openvdb ${VTK_LIBRARIES})
  target_include_directories(grainlab_io PRIVATE ${HDF5_C_INCLUDE_DIRS})
  vtk_module_autoinit(TARGETS grainlab_io MODULES ${VTK_LIBRARIES})
  # grainlab/io/vdb.h (opt-in, heavy) exposes OpenVDB types: its users need OpenVDB's headers/library
  target_link_libraries(grainlab_io INTERFACE OpenVDB::openvdb)
else()
  add_library(grainlab_io INTERFACE)
  add_library(grainlab::io ALIAS grainlab_io)
  target_include_directories(grainlab_io INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/io/include)
  target_link_libraries(grainlab_io INTERFACE grainlab::core)
endif()

# TBB's concurrent_hash_map (instantiated through OpenVDB's headers in vdb.cpp) keeps small integer
# sentinels in its node pointers, which UBSan's alignment check reports as a misaligned downcast inside
# /usr/include/oneapi/tbb; with the fatal sanitizer builds this is third-party UB we cannot fix here.
if(GRAINLAB_SANITIZE OR GRAINLAB_FUZZ)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/io/src/vdb.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=alignment)
endif()
