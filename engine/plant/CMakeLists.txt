# armlab_plant: the Bullet plant (btMultiBody, double precision). Bullet stays PRIVATE: the
# public header is Eigen + engine/model/model.h only.
add_library(armlab_plant bullet_plant.cpp bullet_plant_robot.cpp)
armlab_publish(armlab_plant engine/plant)
target_link_libraries(armlab_plant PUBLIC armlab_model Eigen3::Eigen PRIVATE PkgConfig::BULLET)
armlab_warnings(armlab_plant)
