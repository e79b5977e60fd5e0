mocap_add_test(cli_test SRCS cli_test.cc DEPS mocap_capture mocap_io LABELS e2e TIMEOUT 900)
add_dependencies(cli_test mocap)
