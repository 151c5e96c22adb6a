# libFuzzer targets, built with clang by run_fuzz.sh (the main build may use g++) and run for 20 s
# each; skipped where clang++ is missing. Labelled slow: they bring their own sanitizers.
foreach(target response_parser gcode mesh_readers)
  add_test(NAME fuzz_${target}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${target} ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/fuzz 20)
  set_tests_properties(fuzz_${target} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS slow)
endforeach()
