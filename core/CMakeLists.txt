mocap_add_library(core SRCS yaml_util.cc marker_set.cc quantile_sketch.cc sphere_fit.cc DEPS Eigen3::Eigen yaml-cpp)
mocap_add_test(yaml_util_test SRCS yaml_util_test.cc yaml_options_test.cc DEPS mocap_core)
mocap_add_test(quantile_sketch_test SRCS quantile_sketch_test.cc DEPS mocap_core)
mocap_add_test(core_test SRCS marker_set_test.cc sphere_fit_test.cc DEPS mocap_core)
