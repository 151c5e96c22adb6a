// `splitprint ports`: the serial ports on this machine, with USB VID:PID and description, so that a
// user finds the printer's port.

#include "commands.hpp"

#include <splitprint/printer/transport.hpp>

#include <cstdio>

namespace splitprint::cli {
namespace {

void run_ports() {
  std::vector<printer::SerialPortInfo> ports;
  if (const auto ec = printer::list_serial_ports(ports)) throw CommandFailed("cannot list serial ports: " + ec.message());
  if (ports.empty()) {
    std::printf("no serial ports found\n");
    return;
  }
  std::printf("%-24s %-10s %-10s %s\n", "PORT", "VID:PID", "TRANSPORT", "DESCRIPTION");
  for (const auto& p : ports) {
    char ids[24] = "-";
    if (p.usb_vendor >= 0 && p.usb_product >= 0) std::snprintf(ids, sizeof ids, "%04x:%04x", static_cast<unsigned>(p.usb_vendor & 0xffff),
                    static_cast<unsigned>(p.usb_product & 0xffff));
    std::printf("%-24s %-10s %-10s %s\n", p.name.c_str(), ids, p.transport.c_str(), p.description.c_str());
  }
}

}  // namespace

void add_ports_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("ports", "List serial ports (name, USB VID:PID, description)");
  cmd->callback([] { run_ports(); });
}

}  // namespace splitprint::cli
