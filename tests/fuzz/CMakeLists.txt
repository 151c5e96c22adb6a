# The response parser's libFuzzer target, built with clang by run_fuzz.sh (the main build may use
# g++) and run for 20 s; skipped where clang++ is missing. Labelled slow: it brings its own sanitizers.
add_test(NAME fuzz_response_parser
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/fuzz 20)
set_tests_properties(fuzz_response_parser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS slow)
