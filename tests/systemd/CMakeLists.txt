# The shipped unit under a real systemd booted in a private PID namespace (needs root; CI is).
add_test(NAME systemd_unit_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/systemd_unit_test.sh $<TARGET_FILE:icewatchd>
                 ${CMAKE_SOURCE_DIR}/systemd/icewatchd.service)
# RUN_SERIAL: one systemd at a time (its cgroups live in the host's hierarchies).
set_tests_properties(systemd_unit_test PROPERTIES LABELS "systemd;e2e" TIMEOUT 180 RUN_SERIAL TRUE)
