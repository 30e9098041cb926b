# armlab_model: the arm as data, kinematics and dynamics (Eigen + urdfdom; no Bullet).
add_library(armlab_model
  model.cpp
  urdf_loader.cpp
  dynamics.cpp
  r7_mapping.cpp
  r7_fit.cpp
  pose_csv.cpp
  input_file.cpp
  urdf_checks.cpp
)
armlab_publish(armlab_model engine/model)
target_link_libraries(armlab_model PUBLIC Eigen3::Eigen PRIVATE PkgConfig::URDFDOM PkgConfig::TINYXML)
armlab_warnings(armlab_model)

