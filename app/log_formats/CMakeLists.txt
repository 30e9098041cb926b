# libarmlab_log_formats.so: the h5 and mat log sinks (app/lab/log_sink.h), a plugin that
# `armlab run --log-format h5|mat` loads (dlopen) from the executable's folder, so that HDF5,
# matio and their 36 shared libraries do not load with every armlab process. The sinks see only
# the plain types of app/lab/log_sink.h: armlab_lab is linked for its headers, and the linker
# takes none of its objects (nothing here calls into it).
add_library(armlab_log_formats MODULE plugin.cpp h5_sink.cpp mat_sink.cpp mat_log_element.cpp)
armlab_publish(armlab_log_formats app/log_formats)
target_link_libraries(armlab_log_formats PRIVATE armlab_lab PkgConfig::HDF5 PkgConfig::MATIO)
set_target_properties(armlab_log_formats PROPERTIES LIBRARY_OUTPUT_DIRECTORY
                                                    ${CMAKE_BINARY_DIR}/app
                                                    CXX_VISIBILITY_PRESET hidden)
armlab_warnings(armlab_log_formats)
add_dependencies(armlab armlab_log_formats)
