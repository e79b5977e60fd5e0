mocap_add_test(cli_test SRCS cli_test.cc DEPS mocap_capture mocap_io LABELS e2e TIMEOUT 900)
add_dependencies(cli_test mocap)
# The live rig over the real GigE Vision protocol (fake cameras in a network namespace).
# One process: its tests share one rendered recording (each test makes its own network namespace).
mocap_add_test(live_cli_test SRCS live_cli_test.cc DEPS mocap_capture LABELS e2e TIMEOUT 900 ONE_PROCESS)
add_dependencies(live_cli_test mocap)
