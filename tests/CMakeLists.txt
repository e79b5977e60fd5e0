mocap_add_test(cli_test SRCS cli_test.cc rigid_bodies_cli_test.cc DEPS mocap_sim_capture mocap_io TinyGLTF::TinyGLTF LABELS e2e TIMEOUT 900)
add_dependencies(cli_test mocap)
# `mocap calibrate`: one process, its tests share one filmed calibration session.
mocap_add_test(calibrate_cli_test SRCS calibrate_cli_test.cc DEPS mocap_sim LABELS e2e TIMEOUT 900 ONE_PROCESS)
add_dependencies(calibrate_cli_test mocap)
# The live rig over the real GigE Vision protocol (fake cameras in a network namespace).
# One process: its tests share one rendered recording (each test makes its own network namespace).
mocap_add_test(live_cli_test SRCS live_cli_test.cc DEPS mocap_sim_capture LABELS e2e TIMEOUT 900 ONE_PROCESS)
add_dependencies(live_cli_test mocap)
# `mocap solve`: the twin's take with gaps cut in, another marker set, a real gait file, bad input.
# One process: its tests share one run of the twin's 16 s walk (18 s to make).
mocap_add_test(solve_cli_test SRCS solve_cli_test.cc DEPS mocap_io mocap_ik mocap_sim LABELS e2e TIMEOUT 600 ONE_PROCESS)
add_dependencies(solve_cli_test mocap)
# The camera computer's binary: what it links.
mocap_add_test(camera_node_test SRCS camera_node_test.cc LABELS e2e TIMEOUT 120)
add_dependencies(camera_node_test mocap mocap-camera)
# `mocap plan`: a room planned and its files read back, bad rooms and lenses.
mocap_add_test(plan_cli_test SRCS plan_cli_test.cc DEPS mocap_scenarios LABELS e2e TIMEOUT 300)
add_dependencies(plan_cli_test mocap)
