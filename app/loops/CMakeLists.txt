# armlab_loops: the GUI's loop threads without the window: the simulation loop (sim_loop), the
# robot link's loop (link_loop), the background gain tuning (tune_worker) and frequency
# response (freq_worker) on one CommandThread (command_thread.h, header only), with the scopes'
# min/max decimation of the fast-forward (plot_decimator.h, header only). A library of their
# own so that the tests drive them headless (tests/loops, also under ThreadSanitizer) and the
# GUI links them. They talk to the window only through ui/exchange.
add_library(armlab_loops STATIC sim_loop.cpp link_loop.cpp tune_worker.cpp freq_worker.cpp)
armlab_publish(armlab_loops app/loops)
target_link_libraries(armlab_loops PUBLIC armlab_lab armlab_link armlab_exchange armlab_model
                                          Threads::Threads
                                   PRIVATE armlab_rt armlab_control nlohmann_json::nlohmann_json)
armlab_warnings(armlab_loops)
