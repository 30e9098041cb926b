# armlab_lab, the composition layer: scenarios, the IK'd reference, the session (controller,
# Bullet plant, metrics, log), comparisons, studies, the gain tuner, lessons, SVG plots. Used
# by the headless subcommands, the loop threads (app/loops) and the Python module.
add_library(armlab_lab
  compare.cpp
  events.cpp
  freqresp.cpp
  learning.cpp
  lesson_bandwidth.cpp
  lessons.cpp
  log.cpp
  log_sink.cpp
  log_stream.cpp
  metrics.cpp
  metrics_json.cpp
  number_format.cpp
  output_dir.cpp
  record.cpp
  reference.cpp
  reference_file.cpp
  report.cpp
  reproduction.cpp
  reproduction_report.cpp
  scenario.cpp
  session.cpp
  session_disturbances.cpp
  session_gains.cpp
  session_setup.cpp
  session_state.cpp
  session_state_file.cpp
  state_history.cpp
  study.cpp
  svg_plot.cpp
  tune.cpp
  work_bound.cpp
)
armlab_publish(armlab_lab app/lab)
target_link_libraries(armlab_lab PUBLIC armlab_model armlab_control
                                        armlab_exchange  # disturbance.h: the disturbance fields
                                 PRIVATE armlab_plant nlohmann_json::nlohmann_json
                                         PkgConfig::NLOPT)  # tune.cpp
target_compile_definitions(armlab_lab PRIVATE ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
# log_sink.cpp loads the h5 / mat plugin (app/log_formats) beside the executable, else here.
target_compile_definitions(armlab_lab PRIVATE
  ARMLAB_LOG_FORMATS_PLUGIN="${CMAKE_BINARY_DIR}/app/libarmlab_log_formats.so")
target_link_libraries(armlab_lab PRIVATE ${CMAKE_DL_LIBS})
armlab_warnings(armlab_lab)
