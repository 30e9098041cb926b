# `armlab ik` as a user runs it: random reachable poses written to a CSV, then solved from
# that file cold; every one to 1e-9 m / 1e-8 rad (exit 0). Then a malformed file: exit 2 and a
# message naming the file, the line and the column.
execute_process(COMMAND ${ARMLAB} ik --random 300 --seed 11 --write-targets ${OUT}/ik_targets.csv
                        --out ${OUT}/ik_random_q.csv
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "armlab ik --random failed (${rc}):\n${out}\n${err}")
endif()
execute_process(COMMAND ${ARMLAB} ik --targets ${OUT}/ik_targets.csv --out ${OUT}/ik_q.csv
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "${out}")
if(NOT rc EQUAL 0 OR NOT out MATCHES "success +300/300")
  message(FATAL_ERROR "armlab ik --targets failed (${rc}):\n${out}\n${err}")
endif()
file(STRINGS ${OUT}/ik_q.csv rows)
list(LENGTH rows n)
if(NOT n EQUAL 301)
  message(FATAL_ERROR "expected 301 rows in ik_q.csv, found ${n}")
endif()
list(GET rows 0 header)
if(NOT header STREQUAL "q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,status,iterations,position_error_m,rotation_error_rad,time_us")
  message(FATAL_ERROR "unexpected header: ${header}")
endif()

file(WRITE ${OUT}/ik_bad.csv "x,y,z,qw,qx,qy,qz\n0.1,0.1,0.1,1,0,0,0\n0.1,0.1,abc,1,0,0,0\n")
execute_process(COMMAND ${ARMLAB} ik --targets ${OUT}/ik_bad.csv --out ${OUT}/ik_bad_q.csv
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "ik_bad.csv: line 3: column 3 \\(z\\)")
  message(FATAL_ERROR "bad CSV: expected exit 2 naming line 3 column 3, got ${rc}: ${err}")
endif()
file(WRITE ${OUT}/ik_bad2.csv "0.1,0.1,0.1,2,0,0,0\n")
execute_process(COMMAND ${ARMLAB} ik --targets ${OUT}/ik_bad2.csv
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "line 1.*unit quaternion")
  message(FATAL_ERROR "non-unit quaternion: expected exit 2, got ${rc}: ${err}")
endif()
