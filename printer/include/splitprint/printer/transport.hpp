#pragma once
// The byte pipe under the link: a serial port (libserialport), any other terminal such as a pty
// (termios), or a TCP serial bridge (`tcp://host:port`). Reads wait with a timeout so that the
// link can run its own timers; writes are safe from a second thread (M112 bypasses the queue).

#include <splitprint/printer/errors.hpp>

#include <chrono>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace splitprint::printer {

class Transport {
 public:
  virtual ~Transport() = default;

  // Opens (or reopens after a lost link) the connection; the message names the port and reason.
  virtual Error open() = 0;
  virtual void close() = 0;
  virtual bool is_open() const = 0;

  // Writes all bytes or fails.
  virtual std::error_code write(std::string_view bytes) = 0;

  // Appends what arrives within `timeout` to `out` (nothing on a quiet line: no error).
  // Errc::link_lost when the other end went away.
  virtual std::error_code read(std::string& out, std::chrono::milliseconds timeout) = 0;

  // Human-readable name of the endpoint, for messages.
  virtual std::string name() const = 0;
};

// A transport for `address`: `tcp://host:port`, or a device path (a serial port through
// libserialport; a pty or other terminal through termios). Does not open it. Fails on a malformed
// tcp:// address.
Result<std::unique_ptr<Transport>> make_transport(const std::string& address, int baud);

// A serial port found on this machine.
struct SerialPortInfo {
  std::string name;         // /dev/ttyUSB0
  std::string description;  // as the driver or USB descriptor gives it
  std::string transport;    // "usb", "native", "bluetooth"
  int usb_vendor = -1;      // -1 when not a USB port
  int usb_product = -1;
};

std::error_code list_serial_ports(std::vector<SerialPortInfo>& out);

}  // namespace splitprint::printer
