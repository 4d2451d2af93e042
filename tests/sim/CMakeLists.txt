msvio_add_module_tests(MODULE sim)

# Usage errors of every `msvio` subcommand exit 2 (apps/msvio/main.cpp), not CLI11's own codes
# (105 for a failed ExistingFile check, 106 for a missing option, 109 for an unknown one).
if(TARGET msvio_cli)
  set(cli $<TARGET_FILE:msvio_cli>)
  set(missing ${PROJECT_BINARY_DIR}/no/such/file.yaml)
  foreach(case
      "sim_missing_scenario|sim --scenario ${missing} --out ${PROJECT_BINARY_DIR}/sim_cli_tmp"
      "sim_unknown_option|sim --scenario ${PROJECT_SOURCE_DIR}/scenarios/room_circle.yaml --out x --bogus"
      "sim_duration_override_beyond_limit|sim --scenario ${PROJECT_SOURCE_DIR}/scenarios/room_circle.yaml --out ${PROJECT_BINARY_DIR}/sim_cli_tmp --duration 1e9"
      "run_missing_option|run"
      "eval_missing_option|eval"
      "config_unknown_option|config --bogus"
      "demo_bad_value|demo --seed abc")
    string(REPLACE "|" ";" parts "${case}")
    list(GET parts 0 name)
    list(GET parts 1 args)
    add_test(NAME sim.cli_exit_code.${name} COMMAND sh -c "${cli} ${args} > /dev/null 2>&1; test $? -eq 2")
    set_tests_properties(sim.cli_exit_code.${name} PROPERTIES LABELS sim)
  endforeach()
  # A seconds stamp beyond int64 nanoseconds: exit 2 naming file:line, no output written.
  set(far ${PROJECT_BINARY_DIR}/sim_cli_far.tum)
  add_test(NAME sim.cli_exit_code.eval_stamp_out_of_range COMMAND sh -c
    "printf '1.0 0 0 0 0 0 0 1\\n2.0 0 0 0 0 0 0 1\\n9300000000.0 0 0 0 0 0 0 1\\n' > ${far}; \
     ${cli} eval --est ${far} --gt ${far} 2>&1 | grep -q '${far}:3: time stamp .9300000000.0. is out of range' || exit 1; \
     ${cli} eval --est ${far} --gt ${far} > /dev/null 2>&1; test $? -eq 2")
  set_tests_properties(sim.cli_exit_code.eval_stamp_out_of_range PROPERTIES LABELS sim)
  # Files beyond the size caps (a sparse file: no disk space): exit 2 naming the file and the
  # limit, before anything is read (trajectory and ground-truth files 1 GiB, YAML 8 MiB).
  set(ok_tum ${PROJECT_BINARY_DIR}/sim_cli_ok.tum)
  set(big_tum ${PROJECT_BINARY_DIR}/sim_cli_big.tum)
  add_test(NAME sim.cli_exit_code.eval_file_over_size_cap COMMAND sh -c
    "printf '1.0 0 0 0 0 0 0 1\\n2.0 0 0 0 0 0 0 1\\n3.0 0 0 0 0 0 0 1\\n' > ${ok_tum}; cp ${ok_tum} ${big_tum}; \
     truncate -s 1073741825 ${big_tum} || exit 1; \
     ${cli} eval --est ${ok_tum} --gt ${big_tum} 2>&1 | grep -q '${big_tum}: is 1073741825 bytes, more than the 1073741824 bytes' || exit 1; \
     ${cli} eval --est ${ok_tum} --gt ${big_tum} > /dev/null 2>&1; rc=$?; rm -f ${big_tum}; test $rc -eq 2")
  set(big_yaml ${PROJECT_BINARY_DIR}/sim_cli_big.yaml)
  add_test(NAME sim.cli_exit_code.config_file_over_size_cap COMMAND sh -c
    "echo 'estimator: {}' > ${big_yaml}; truncate -s 8388609 ${big_yaml} || exit 1; \
     ${cli} config --check ${big_yaml} 2>&1 | grep -q '${big_yaml}: is 8388609 bytes, more than the 8388608 bytes' || exit 1; \
     ${cli} config --check ${big_yaml} > /dev/null 2>&1; rc=$?; rm -f ${big_yaml}; test $rc -eq 2")
  set_tests_properties(sim.cli_exit_code.eval_file_over_size_cap sim.cli_exit_code.config_file_over_size_cap
    PROPERTIES LABELS sim)
endif()
