# engine/: the arm as data and physics, one library folder each:
#   model/  armlab_model  the arm as data, kinematics and dynamics (Eigen + urdfdom; no Bullet)
#   plant/  armlab_plant  the Bullet plant (Bullet PRIVATE)
#   link/   armlab_link   the serial link to the real robot and its emulator
#   rt/     armlab_rt     real-time scheduling of periodic threads (header only)
# The composition layer above control/ (scenarios, the session, studies) is app/lab.
add_subdirectory(rt)
add_subdirectory(model)
foreach(sub plant link)
  add_subdirectory(${sub})
endforeach()
