# The live pipeline's results over OSC (stream/README.md is the protocol): OscStream sends,
# OscControl takes commands. liblo builds and parses the OSC; GLOBAL so that targets linking
# mocap_stream in other folders resolve PkgConfig::LIBLO.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET GLOBAL liblo)
mocap_add_library(stream SRCS osc_stream.cc osc_control.cc DEPS mocap_ik mocap_core)
target_link_libraries(mocap_stream PRIVATE PkgConfig::LIBLO)

# UDP on loopback only. The stream is decoded by liblo-tools' oscdump (skipped when it is not
# installed) and by liblo's own parser; the control server gets hostile datagrams.
mocap_add_test(stream_test SRCS osc_stream_test.cc osc_control_test.cc DEPS mocap_stream PkgConfig::LIBLO TIMEOUT 60)
