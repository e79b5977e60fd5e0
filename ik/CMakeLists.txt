mocap_add_library(ik SRCS figure.cc figure_solver.cc subject.cc DEPS mocap_core)
# Against the twin's own kinematics: the figure, the closed form, the refinement, the subject.
mocap_add_test(ik_test SRCS ik_test.cc DEPS mocap_ik mocap_scenarios)
