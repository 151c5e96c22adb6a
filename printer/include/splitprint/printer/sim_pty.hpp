#pragma once
// The simulated printer's serial port: a pseudo-terminal whose master the simulation holds while a
// host opens the slave (or a symlink to it) as it would /dev/ttyUSB0, and the loop that joins the
// two in real time.

#include <splitprint/printer/errors.hpp>
#include <splitprint/printer/sim_printer.hpp>

#include <csignal>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

namespace splitprint::printer {

class SimPty {
 public:
  // Opens a pty in raw mode. With a link path, makes it a symlink to the pty (replacing an existing
  // symlink, refusing anything else).
  static Result<SimPty> open(std::optional<std::filesystem::path> link);

  SimPty(SimPty&& other) noexcept;
  SimPty& operator=(SimPty&& other) noexcept;
  SimPty(const SimPty&) = delete;
  SimPty& operator=(const SimPty&) = delete;
  // Closes the pty and removes the symlink if it still points at it.
  ~SimPty();

  const std::string& path() const { return path_; }
  int master() const { return master_; }
  // Replaces the pty with a fresh one behind the same link, as a USB port that re-enumerates: the
  // host's open port goes dead and it must reopen the link.
  std::error_code renew();
  // Drops what the firmware wrote and the departed host did not read, so a new host starts clean.
  void discard_unread_output() const;

 private:
  SimPty() = default;
  std::error_code point_link() const;
  void close_all();

  int master_ = -1;
  std::string path_;
  std::optional<std::filesystem::path> link_;
};

struct SimServeOptions {
  bool reset_on_open = false;  // reboot the firmware when a host opens the port (Arduino auto-reset)
  // Called with the commands executed since the last call (never with an empty list).
  std::function<void(const std::vector<std::string>&)> on_executed;
  // Called with the new pty path after a close-at fault renewed the pty.
  std::function<void(const std::string&)> on_renewed;
};

// Runs `printer` behind `pty` in real time until `stop` becomes non-zero: the host's bytes reach
// the firmware at the wire's byte rate, the firmware's output reaches the host likewise, hosts may
// come and go. Fails only when the pty itself fails.
std::error_code serve_sim(SimPrinter& printer, SimPty& pty, const volatile std::sig_atomic_t& stop,
                          const SimServeOptions& options);

}  // namespace splitprint::printer
