# End-to-end tests of icewatchd (the real binary on free loopback ports).
add_library(icewatch_e2e_testing STATIC daemon_process.cc)
target_compile_definitions(icewatch_e2e_testing PRIVATE ICEWATCH_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                           ICEWATCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(icewatch_e2e_testing PUBLIC nlohmann_json::nlohmann_json Threads::Threads)
icewatch_add_test(daemon_e2e_test SOURCES daemon_e2e_test.cc LIBS icewatch_e2e_testing icewatch_daemon)
add_dependencies(daemon_e2e_test icewatchd)
