mocap_add_library(live SRCS live_pipeline.cc DEPS mocap_reconstruction mocap_ik mocap_io mocap_core)
