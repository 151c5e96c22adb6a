#pragma once
// A simulated Marlin 2 printer: the firmware's serial protocol, command buffer, planner, heaters and
// fault injection, driven by an explicit clock so that tests can run it without a pseudo-terminal.
//
// Time is the firmware's own clock (wall time since the simulation started). Physical durations
// (moves, dwells, homing, probing, heating) are divided by `speed`; protocol timings (busy messages,
// temperature reports, injected stalls) are not, since they exist for the host's timeouts.

#include <splitprint/printer/errors.hpp>
#include <splitprint/printer/gcode_line.hpp>
#include <splitprint/printer/sim_faults.hpp>
#include <splitprint/printer/sim_heater.hpp>

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace splitprint::printer {

using SimTime = std::chrono::nanoseconds;

struct SimConfig {
  int bufsize = 4;                // BUFSIZE: commands the firmware buffers between the serial and the planner
  int planner_blocks = 16;        // BLOCK_BUFFER_SIZE: one block stays free, as in Marlin
  std::size_t rx_buffer = 128;    // RX_BUFFER_SIZE: bytes the UART holds; bytes beyond are lost
  bool advanced_ok = false;       // ADVANCED_OK: `ok N<n> P<planner free> B<buffer free>`
  double speed = 1.0;             // physical time runs this many times faster than the wall clock
  long baud = 115200;             // 10 bits per byte in each direction; 0 for no limit
  double ambient = 22.0;          // °C
  SimFaults faults;
  std::uint64_t seed = 1;
};

// Why a numbered line was refused, in Marlin's order of checks.
enum class SimLineError { none, line_number, checksum, no_checksum };

// Marlin's acceptance check of a received numbered line (get_serial_commands): the N word must be
// last_line + 1 (M110 lines excepted, whose second N word is taken), then a `*` checksum must match.
// On success *number holds the line's number. Lines that do not start with N are not checked.
SimLineError check_numbered_line(std::string_view line, std::int64_t last_line, std::int64_t* number);

// The command Marlin executes from a received line: the N word and the `*` checksum dropped, trimmed.
std::string command_of_line(std::string_view line);

// Bed height in mm under the nozzle at (x, y): a bilinear map over the bed, what G29/G30 probe.
double sim_bed_height(double x, double y);

class SimPrinter {
 public:
  explicit SimPrinter(SimConfig config);

  // The host wrote `bytes` at `now`; they reach the firmware one by one at the wire's byte rate.
  void receive(std::string_view bytes, SimTime now);
  // Runs the firmware up to `now`.
  void advance(SimTime now);
  // The earliest time after the last advance() at which the firmware has something to do.
  SimTime next_event() const;
  // Bytes that have finished crossing the wire towards the host by `now`, and when the next do.
  std::string take_output(SimTime now);
  SimTime next_output() const;
  // Commands executed since the last call, in order, without line numbers or checksums.
  std::vector<std::string> take_executed();

  // The host end of the link went away: bytes in flight both ways are lost, output is dropped
  // until host_connected(). The firmware keeps its state (a board with a USB-serial bridge).
  void host_disconnected();
  void host_connected(SimTime now);
  // Restarts the firmware as a reset does: buffers and line numbers cleared, heaters off, `start`.
  void reboot(SimTime now);
  // True once when a close-at fault fired: the server must drop the link and offer a new one.
  bool take_close_request();

  bool halted() const { return halted_; }
  std::int64_t last_line() const { return last_line_; }
  std::size_t executed_count() const { return executed_count_; }
  const SimHeater& hotend() const { return heaters_[0]; }
  const SimHeater& bed() const { return heaters_[1]; }
  int planner_moves() const { return static_cast<int>(planner_.size()); }
  int buffered_commands() const { return static_cast<int>(ring_.size()); }

 private:
  // One step of a command's execution; commands are lists of steps run in order.
  struct Step {
    enum class Kind { emit, move, sync, dwell, heat_wait, ok };
    Step(Kind kind, std::string text = {}, SimTime duration = {}, int heater = 0, bool wait_cooling = false)
        : kind(kind), text(std::move(text)), duration(duration), heater(heater), wait_cooling(wait_cooling) {}
    Kind kind;
    std::string text;             // emit: the line; ok: what follows `ok` (M105's report)
    SimTime duration;             // move/dwell: wall time
    int heater;                   // heat_wait: 0 hotend, 1 bed
    bool wait_cooling;            // heat_wait: M109 R waits for cooling too
  };
  struct Command {
    std::string text;                   // as executed (no N word, no checksum)
    std::optional<std::int64_t> number; // the line number, for ADVANCED_OK
  };
  struct InFlight {
    SimTime start;       // when the first byte is on the wire
    std::string bytes;
    std::size_t delivered = 0;
  };
  struct OutChunk {
    SimTime at;          // when the last byte has crossed the wire
    std::string bytes;
  };

  void step(SimTime t);
  void receive_arrived_bytes(SimTime t);
  void scan_emergency(char c);
  void kill(const char* reason);
  void read_serial_commands();
  void process_line(std::string line);
  std::string corrupted(const std::string& line);
  void line_error(const char* message);
  void request_resend(std::int64_t line);
  void start_next_command();
  void build_steps(const std::string& text);
  void build_move(const GcodeCommand& command);
  bool run_steps();
  bool heat_wait_done(const Step& step);
  void finish_command();
  void send_ok(const std::string& suffix);
  void emit(std::string line);
  std::string temperature_report() const;
  void update_heaters(SimTime t);
  void periodic_output(SimTime t);
  void fire_scheduled_faults();
  SimTime wall(double physical_seconds) const;
  SimTime byte_time() const;
  SimTime blocked_until() const;
  std::optional<SimTime> next_arrival_that_matters() const;
  int planner_free() const;

  SimConfig config_;
  SimFaultDice dice_;
  SimTime clock_{0};

  // Wire towards the firmware, the UART's receive buffer and the line being assembled.
  std::deque<InFlight> in_wire_;
  SimTime in_wire_free_{0};
  std::deque<char> rx_;
  std::string line_;
  bool skip_rest_of_line_ = false;  // after `;` or MAX_CMD_SIZE, up to the line end
  std::string emergency_line_;
  // Wire towards the host.
  std::deque<OutChunk> out_wire_;
  SimTime out_wire_free_{0};
  bool host_present_ = true;

  std::deque<Command> ring_;
  std::int64_t last_line_ = 0;
  bool executing_ = false;
  std::deque<Step> steps_;
  SimTime step_until_{0};
  bool step_started_ = false;
  SimTime busy_next_{0};
  SimTime heat_report_next_{0};
  double residency_left_ = 0;   // physical seconds the temperature must stay in the window
  SimTime heat_checked_{0};

  std::deque<SimTime> planner_;  // end times of queued moves
  std::array<double, 4> position_{0, 0, 0, 0};
  double feedrate_ = 1500;       // mm/min
  bool relative_xyz_ = false;
  bool relative_e_ = false;

  std::array<SimHeater, 2> heaters_;
  SimTime heaters_updated_{0};
  SimTime autoreport_interval_{0};
  SimTime autoreport_next_{0};
  SimTime wait_next_{0};

  std::size_t executed_count_ = 0;
  std::vector<std::string> executed_;
  bool halted_ = false;
  bool wait_heating_cancelled_ = false;
  SimTime hang_until_{0};
  bool hang_forever_ = false;
  bool booting_ = false;
  SimTime boot_until_{0};
  bool close_requested_ = false;
  int progress_percent_ = 0;
};

}  // namespace splitprint::printer
