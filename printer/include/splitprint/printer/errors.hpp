#pragma once
// The printer module's errors: std::error_code values in the project's own category, plus a
// sentence for the user (quoting the offending line or response where there is one).

#include <optional>
#include <string>
#include <system_error>
#include <utility>

namespace splitprint::printer {

enum class Errc {
  malformed_gcode = 1,      // a G-code line that cannot be parsed
  checksum_mismatch,        // a numbered line whose checksum does not match its text
  malformed_response,       // a firmware response that cannot be parsed
  temperature_limit,        // a command asks for a temperature beyond the printer's limits
  timeout,                  // the firmware stopped answering, also after the M105 pokes
  resend_loop,              // the firmware keeps asking for the same lines again
  resend_out_of_history,    // the firmware asks for a line no longer kept for resending
  printer_reset,            // the firmware restarted ("start") in the middle of a job
  printer_halted,           // the firmware halted (M112, thermal runaway, kill)
  printer_error,            // the firmware reported an error the link cannot recover from
  link_lost,                // the transport closed and could not be reopened
  open_failed,              // the port or address could not be opened
  io_error,                 // reading or writing the transport failed
  cancelled,                // the job was cancelled by the user or by //action:cancel
  not_running,              // a job-control request that needs a running job
  busy,                     // a job-control request while another job runs
};

const std::error_category& printer_category() noexcept;
std::error_code make_error_code(Errc e) noexcept;

// An error code with a message fit to show to a user as it is. Like std::error_code, it converts
// to true when it holds an error.
struct Error {
  std::error_code code;
  std::string message;
  explicit operator bool() const { return static_cast<bool>(code); }
};

Error make_error(Errc e, std::string message);

// A value or an Error; the parsers return this so that a failure carries the quoted line.
template <class T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Error error) : error_(std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  const T& operator*() const { return *value_; }
  T& operator*() { return *value_; }
  const T* operator->() const { return &*value_; }
  T* operator->() { return &*value_; }
  const Error& error() const { return error_; }

 private:
  std::optional<T> value_;
  Error error_;
};

}  // namespace splitprint::printer

template <>
struct std::is_error_code_enum<splitprint::printer::Errc> : std::true_type {};
