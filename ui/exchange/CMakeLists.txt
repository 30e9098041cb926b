# armlab_exchange: the plain types the window (ui/) and the loop threads (app/loops) exchange:
# Snapshot, Settings, Command, PlotSample (snapshot.h), the link's view (link_view.h), the
# tuner's (tune_view.h) and the frequency-response worker's (freq_view.h), the disturbance fields
# (disturbance.h: the session reads them too), with the gains' declaration type of
# control/param.h. Header only; both sides link it and nothing else of each other.
add_library(armlab_exchange INTERFACE)
armlab_publish(armlab_exchange ui/exchange)
target_link_libraries(armlab_exchange INTERFACE armlab_model armlab_control)  # control/param.h
