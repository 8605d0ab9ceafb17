# logger: reading lcm-logger files, assembling episodes, writing datasets.
add_library(logger lcm_log_reader.cc log_dispatch.cc episode_log.cc log_replayer.cc)
target_include_directories(logger PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(logger PUBLIC lcm::lcm lcmtypes PRIVATE lcmtypes_image)

# HDF5 exports in their own target: only dataset tools link HDF5.
find_package(HDF5 REQUIRED COMPONENTS C CXX)
add_library(logger_hdf5 hdf5_dataset.cc)
target_include_directories(logger_hdf5 PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(logger_hdf5 PUBLIC logger ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES} PRIVATE opencv::imgproc opencv::core)
