# armlab_rt: header-only helpers for periodic threads (real-time scheduling).
add_library(armlab_rt INTERFACE)
armlab_publish(armlab_rt engine/rt)
target_link_libraries(armlab_rt INTERFACE Threads::Threads)
