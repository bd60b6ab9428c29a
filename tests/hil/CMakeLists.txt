# Hardware-in-the-loop over a real Linux CAN stack (docs/hil.md). Every test runs through
# tests/hil/can-run: natively where the kernel has vcan, otherwise inside User-Mode Linux
# (these build machines). ctest label 'hil'; tools/ddmr-test runs them in the normal build
# and leaves them out of the sanitizer build (-LE hil).
#
# They are RUN_SERIAL: two UML guests at once would halve each other's CPU (more voided attempts,
# longer stages). No check depends on the host being quiet: the frames and trips are judged per
# executed cycle (docs/hil.md "Wall-clock bounds in the functional tests"), and the stage passes
# beside `stress-ng --cpu 2` (tools/ddmr-test-busy). Whole stage (measured): see docs/hil.md.
# Logs: ${CMAKE_BINARY_DIR}/hil-logs/<test>/ (can-run.log = the report; on failure also the
# candump log, telemetry.csv, sim_state.csv and the processes' output of the failing run).

# Inside User-Mode Linux every system call of the guest goes through ptrace (about 50 us on
# an idle build machine): firmware + sim-node + candump need ~27 per loop cycle, more than the
# guest's single CPU can do at the paper's 1 kHz. There the same scenario runs at this rate
# (hil-run --uml-rate-hz; printed in the report); natively it runs at the configured rate.
set(DDMR_HIL_UML_RATE_HZ 250 CACHE STRING "loop rate of the HIL runs inside User-Mode Linux (0 = as configured)")
# The simulated drives stand for separate hardware: SCHED_FIFO 80, above the firmware. The
# firmware's own priority (SCHED_FIFO 70 on its cycle thread only, as on the robot) comes from
# the configuration's realtime: section (config/*-vcan.yaml), not from chrt: `chrt` would put
# its telemetry writer thread under FIFO too. candump/cangen/cansend keep normal priority.
set(_hil_opts --uml-rate-hz ${DDMR_HIL_UML_RATE_HZ} --rt-sim 80 --attempts 4)
# --attempts 4: a failed run is repeated only when the simulated drives themselves stood still
# >= 4 loop periods (the VM stalled; docs/hil.md). A stage of these machines had 5 such attempts,
# one run needed 3; the timeouts below leave room for one more attempt of each run.

set(_hil ${CMAKE_CURRENT_SOURCE_DIR})
set(_logs ${CMAKE_BINARY_DIR}/hil-logs)
set(_ddmr $<TARGET_FILE:ddmr>)

# hil_test(NAME TIMEOUT_S CMD...): CMD inside can-run with a hard timeout, output in the log.
function(hil_test name timeout)
  math(EXPR _ctest_timeout "${timeout} + 30")
  add_test(NAME ${name}
           COMMAND ${_hil}/can-run --timeout ${timeout} --log ${_logs}/${name}/can-run.log -- ${ARGN}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT ${_ctest_timeout})
  # can-run writes the log file before anything runs: the folder must exist
  file(MAKE_DIRECTORY ${_logs}/${name})
endfunction()

option(DDMR_HIL_RUNS "the HIL runs (firmware + sim-node over vcan) as ctest entries" ON)
set(_hil_protocols odrive cia402)
if(NOT DDMR_HIL_RUNS)
  set(_hil_protocols)
endif()
foreach(p ${_hil_protocols})
  # (a)-(d): start-up sequence, tracking vs in-process, identifiers / torque frames per cycle / bus load,
  # odometry vs true state. One 20 s run (~35 s with boot and checks).
  hil_test(hil-${p} 185
           ${_hil}/hil-run --ddmr ${_ddmr} --protocol ${p} --test nominal ${_hil_opts} --out ${_logs}/hil-${p})
  # cansend as the third node: wrong DLC + unknown ids ignored (20 s run), then an ODrive
  # Estop / a CANopen EMCY -> fault and zero torque (run ends at the fault, ~10 s).
  hil_test(hil-${p}-cansend 260
           ${_hil}/hil-run --ddmr ${_ddmr} --protocol ${p} --test cansend ${_hil_opts} --out ${_logs}/hil-${p}-cansend)
  # cangen flood of a foreign id (-g 1): torque frames per cycle and tracking kept. One 20 s run.
  hil_test(hil-${p}-cangen 185
           ${_hil}/hil-run --ddmr ${_ddmr} --protocol ${p} --test cangen ${_hil_opts} --out ${_logs}/hil-${p}-cangen)
  # The fault-injection table (issue 7, docs/hil.md), with the sim-node's fault switches; 12-s
  # runs, the switches at 9 s on the sim-node's clock (loop t = 3-8.7 s). The cansend e-stop /
  # EMCY and the cangen flood rows are the two entries above.
  # sim-node killed (--die-at): trip in the first cycle woken after the feedback timeout, zero
  # torque, telemetry complete (~25 s).
  hil_test(hil-${p}-kill 140
           ${_hil}/hil-run --ddmr ${_ddmr} --protocol ${p} --test kill --duration 12 ${_hil_opts}
           --out ${_logs}/hil-${p}-kill)
  # a drive reports an error (--drive-error-at): trip, code in the summary, drives disabled (~25 s).
  hil_test(hil-${p}-drive-error 140
           ${_hil}/hil-run --ddmr ${_ddmr} --protocol ${p} --test drive-error --duration 12 ${_hil_opts}
           --out ${_logs}/hil-${p}-drive-error)
  # feedback frames dropped (--drop-share): a nominal reference run, 10 % (no trip, tracking
  # <= 2 x the reference), 50 % (trip feedback_stale) (~50 s).
  hil_test(hil-${p}-drop 250
           ${_hil}/hil-run --ddmr ${_ddmr} --protocol ${p} --test reference,drop10,drop50 --duration 12 ${_hil_opts}
           --out ${_logs}/hil-${p}-drop)
  # the TX queue full at the stop (issue 13): vcan0's qdisc a pfifo of limit 0 from 0.3 s before
  # the loop's end, for 0.15 s / 1.0 s; the summary's 'drives stop:' line is CONFIRMED after
  # retries or NOT CONFIRMED (exit 1), refused sends reported, the stop frames on the bus (~25 s).
  hil_test(hil-${p}-stop-full 140
           ${_hil}/hil-run --ddmr ${_ddmr} --protocol ${p} --test stop-full ${_hil_opts}
           --out ${_logs}/hil-${p}-stop-full)
  # the firmware killed with SIGKILL while the robot drives (issue 13): the simulated drives zero
  # their torque by themselves within their watchdog / heartbeat-consumer timeout (~20 s).
  hil_test(hil-${p}-host-kill 120
           ${_hil}/hil-run --ddmr ${_ddmr} --protocol ${p} --test host-kill ${_hil_opts}
           --out ${_logs}/hil-${p}-host-kill)
endforeach()

# Driven over DDS (issue 15): `ddmr run` (backend can, live + dds on lo) against the sim-node, in
# the same guest `ddmr teleop` arms it, sends cmd_vel 0.3 m/s, 0.2 rad/s for 4 s, then stop;
# disarmed before the arm, the true v / omega after the ramp, rest, the confirmed stop (35-60 s
# with the boot; a run the loaded guest stalled into a fault of its own is repeated, up to 3 in
# all). Only when the DDS interface is built (ddmr teleop).
if(DDMR_HAVE_DDS)
  foreach(p ${_hil_protocols})
    hil_test(hil-${p}-dds 240
             ${_hil}/dds-run --ddmr ${_ddmr} --protocol ${p} --uml-rate-hz 100 --rt-sim 80
             --out ${_logs}/hil-${p}-dds)
  endforeach()
endif()

# hil-run's retry rule (a failed attempt runs again only when the simulated drives themselves
# stood still): pure Python, no CAN stack, so not under the label hil.
add_test(NAME hil-run-selftest COMMAND ${_hil}/hil-run-selftest WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(hil-run-selftest PROPERTIES TIMEOUT 60)

# The runner itself (native / UML paths, exit status, quoting, env, timeouts, setup failures).
add_test(NAME hil-can-run-selftest COMMAND ${_hil}/can-run-selftest WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(hil-can-run-selftest PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT 300)

# The vcan GoogleTest suites of the drivers skip themselves without a CAN stack; here they run
# on one (one guest boot for both).
set(_vcan_gtests)
foreach(t socketcan_vcan_test canbackend_vcan_test)
  if(TARGET ${t})
    list(APPEND _vcan_gtests $<TARGET_FILE:${t}>)
  endif()
endforeach()
if(_vcan_gtests)
  hil_test(hil-vcan-gtests 240 ${_hil}/run-all ${_vcan_gtests})
endif()

# `ddmr check`, the preflight (docs/safety.md "Preflight: ddmr check"), against the simulated
# drives: listen-only proven silent by candump, a missing node, a wrong node id, a drive in error,
# a silent bus, --enable with the direction check (a hand on the wheels) and the watchdog /
# heartbeat-consumer test (each wheel in turn, the order checked on candump), a wheel mounted the
# other way round; CiA 402 also a ZLAC8015D-style node (both wheels together). Eight short runs per protocol.
foreach(p ${_hil_protocols})
  hil_test(hil-check-${p} 300
           ${_hil}/check-run --ddmr ${_ddmr} --protocol ${p} --out ${_logs}/hil-check-${p})
endforeach()
