# Another system's labeled markers through our back end: gap filling over the whole take, the
# subject, the figure (`mocap solve`).
mocap_add_library(solve SRCS gap_fill.cc take.cc define_body.cc DEPS mocap_io mocap_ik mocap_reconstruction mocap_core)
mocap_add_test(solve_test SRCS gap_fill_test.cc define_body_test.cc take_test.cc DEPS mocap_solve)
