#pragma once
// One line a Marlin-like firmware sends back, classified: ok (plain or ADVANCED_OK), resend
// requests, errors, busy/wait/start, temperature and position reports, M115 capabilities and
// host actions. Parsing never fails: what is not recognised is `other`, kept verbatim.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace splitprint::printer {

enum class ResponseKind {
  ok,               // `ok`, `ok N<n> P<p> B<b>`, `ok T:...` (the M105 answer)
  resend,           // `Resend: N` / `rs N`
  error,            // `Error:...` that the firmware survives (see ErrorKind)
  halted,           // `Error:Printer halted`, kill(), thermal runaway, MINTEMP/MAXTEMP
  busy,             // `echo:busy: processing`
  paused_for_user,  // `busy: paused for user` / `paused for input`
  wait,             // `wait`: idle firmware waiting for commands
  start,            // `start`: the firmware (re)booted
  temperature,      // a report without ok: M155 autoreport, M109/M190 progress
  position,         // the M114 answer `X:.. Y:.. Z:.. E:..`
  capability,       // `Cap:NAME:0|1` from M115
  firmware_info,    // `FIRMWARE_NAME:...` from M115
  action,           // `//action:pause|resume|cancel|...`
  echo,             // any other `echo:` line
  other,
};

enum class ErrorKind {
  none,
  checksum_mismatch,    // `Error:checksum mismatch`
  line_number,          // `Error:Line Number is not Last Line Number+1`
  missing_checksum,     // `Error:No Checksum with line number`
  missing_line_number,  // `Error:No Line Number with checksum`
  other,
};

struct TemperatureReading {
  std::string sensor;             // "T", "T0", "B", "C", ...
  double current = 0;
  std::optional<double> target;   // the `/target` part
};

struct Position {
  double x = 0, y = 0, z = 0, e = 0;
};

struct Response {
  ResponseKind kind = ResponseKind::other;
  ErrorKind error = ErrorKind::none;
  std::optional<std::int64_t> line;          // ok N, Resend N, `Last Line: N` of errors
  std::optional<int> planner_free;           // ADVANCED_OK P
  std::optional<int> buffer_free;            // ADVANCED_OK B
  std::vector<TemperatureReading> temperatures;
  std::optional<Position> position;
  std::string text;    // error message, capability or action name (with arguments), echo text
  bool capability_enabled = false;

  bool is_advanced_ok() const { return kind == ResponseKind::ok && buffer_free.has_value(); }
  const TemperatureReading* temperature(std::string_view sensor) const;
};

Response parse_response(std::string_view line);

}  // namespace splitprint::printer
