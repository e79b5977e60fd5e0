mocap_add_library(scenarios SRCS scenario.cc DEPS mocap_capture mocap_core)
mocap_add_test(scenario_test SRCS scenario_test.cc DEPS mocap_scenarios)
