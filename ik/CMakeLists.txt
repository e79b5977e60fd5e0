mocap_add_library(ik SRCS figure.cc figure_solver.cc subject.cc subject_measurer.cc DEPS mocap_core)
# Against the twin's own kinematics: the figure, the closed form, the refinement, the subject.
mocap_add_test(ik_test SRCS figure_test.cc figure_solver_test.cc subject_test.cc test_motion_samples.cc DEPS mocap_ik mocap_scenarios)
mocap_add_test(subject_measurer_test SRCS subject_measurer_test.cc DEPS mocap_ik)
