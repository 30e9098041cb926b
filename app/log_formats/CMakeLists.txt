# libarmlab_log_formats.so: the h5 and mat log sinks (engine/sim/log_sink.h), a plugin that
# `armlab run --log-format h5|mat` loads (dlopen) from the executable's folder, so that HDF5,
# matio and their 36 shared libraries do not load with every armlab process. It links nothing
# of armlab: the sinks see only the plain types of log_sink.h.
add_library(armlab_log_formats MODULE plugin.cpp h5_sink.cpp mat_sink.cpp)
target_include_directories(armlab_log_formats PRIVATE ${ARMLAB_SOURCE_DIR})
target_link_libraries(armlab_log_formats PRIVATE PkgConfig::HDF5 PkgConfig::MATIO)
set_target_properties(armlab_log_formats PROPERTIES LIBRARY_OUTPUT_DIRECTORY
                                                    ${CMAKE_BINARY_DIR}/app
                                                    CXX_VISIBILITY_PRESET hidden)
armlab_warnings(armlab_log_formats)
add_dependencies(armlab armlab_log_formats)
