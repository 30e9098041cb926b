# armlab_link: the serial link to the Seed Noid R7F upper controller board, its emulator on a
# pseudo-terminal, and the LinkSession with the safety rules (see link_session.h).
add_library(armlab_link
  frame.cpp
  serial_port.cpp
  stroke.cpp
  joint_trajectory.cpp
  emulator.cpp
  link_session.cpp
  real_arm.cpp
)
armlab_publish(armlab_link engine/link)
target_link_libraries(armlab_link PUBLIC armlab_model armlab_rt Eigen3::Eigen Threads::Threads)
armlab_warnings(armlab_link)
