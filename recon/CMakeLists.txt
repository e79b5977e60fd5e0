mocap_add_library(camera SRCS camera_models.cc rig.cc DEPS mocap_core)
mocap_add_test(camera_models_test SRCS camera_models_test.cc DEPS mocap_camera)
