#pragma once
// Each subcommand registers itself on the app; its callback throws CommandFailed (or a core/printer
// exception) to end with a message and a non-zero exit code.

#include <CLI/CLI.hpp>

#include <stdexcept>

namespace splitprint::cli {

class CommandFailed : public std::runtime_error {
 public:
  explicit CommandFailed(const std::string& what, int exit_code = 1)
      : std::runtime_error(what), exit_code(exit_code) {}
  int exit_code;
};

// Option checks whose messages name the value given (CLI11's own print the whole double range).
const CLI::Validator& positive_number();
const CLI::Validator& non_negative_number();

void add_analyze_command(CLI::App& app);
void add_sim_command(CLI::App& app);
void add_cut_command(CLI::App& app);
void add_partition_command(CLI::App& app);
void add_print_command(CLI::App& app);
void add_ports_command(CLI::App& app);
void add_check_command(CLI::App& app);
void add_prepare_command(CLI::App& app);

}  // namespace splitprint::cli
