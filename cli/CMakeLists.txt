# The `splitprint` command: one source file per subcommand, registered in main.cpp.
add_executable(splitprint main.cpp cmd_analyze.cpp model_options.cpp option_checks.cpp cmd_sim.cpp cmd_cut.cpp cmd_partition.cpp cmd_check.cpp cmd_print.cpp cmd_ports.cpp cmd_prepare.cpp)
target_link_libraries(splitprint PRIVATE splitprint::core splitprint::printer CLI11::CLI11
  nlohmann_json::nlohmann_json splitprint_warnings)
