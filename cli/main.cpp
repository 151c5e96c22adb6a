#include "commands.hpp"

#include <splitprint/core/errors.hpp>

#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"splitprint: support-free print jobs, from model to printer"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "splitprint 0.1.0");
  // Subcommands register here.
  splitprint::cli::add_print_command(app);
  splitprint::cli::add_ports_command(app);
  splitprint::cli::add_analyze_command(app);
  splitprint::cli::add_partition_command(app);
  splitprint::cli::add_cut_command(app);
  splitprint::cli::add_sim_command(app);
  splitprint::cli::add_check_command(app);
  splitprint::cli::add_prepare_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const splitprint::cli::CommandFailed& e) {
    std::cerr << "splitprint: " << e.what() << "\n";
    return e.exit_code;
  } catch (const splitprint::core::IoError& e) {
    std::cerr << "splitprint: " << e.what() << "\n";
    return 2;
  } catch (const splitprint::core::InvalidMesh& e) {
    std::cerr << "splitprint: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "splitprint: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
