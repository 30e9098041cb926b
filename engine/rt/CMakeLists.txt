# armlab_rt: header-only helpers for periodic threads (real-time scheduling).
add_library(armlab_rt INTERFACE)
target_include_directories(armlab_rt INTERFACE ${ARMLAB_SOURCE_DIR})
target_link_libraries(armlab_rt INTERFACE Threads::Threads)
