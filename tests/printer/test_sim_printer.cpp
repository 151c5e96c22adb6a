// The simulated printer's firmware logic, driven by an explicit clock (no pty).

#include <splitprint/printer/gcode_line.hpp>
#include <splitprint/printer/sim_printer.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace splitprint::printer {
namespace {

using namespace std::chrono_literals;

SimConfig instant_wire() {
  SimConfig c;
  c.baud = 0;
  return c;
}

// The firmware, a clock and everything it said; construction lets it boot.
struct Harness {
  explicit Harness(SimConfig config) : sim(std::move(config)) {
    run(1s);
    boot_output = std::exchange(output, {});
  }
  void send(const std::string& line) { sim.receive(line + "\n", now); }
  void send_numbered(std::int64_t n, const std::string& command) { send(format_numbered_line(n, command)); }
  void run(SimTime d) {
    const SimTime end = now + d;
    // Small steps, as the pty loop would wake, so output times are observable.
    while (now < end) {
      now = std::min(end, now + 1ms);
      sim.advance(now);
      output += sim.take_output(now);
    }
  }
  std::vector<std::string> lines() const {
    std::vector<std::string> out;
    std::istringstream in(output);
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
  }
  std::size_t count(const std::string& prefix) const {
    const auto l = lines();
    return static_cast<std::size_t>(std::count_if(l.begin(), l.end(), [&](const std::string& s) { return s.rfind(prefix, 0) == 0; }));
  }
  bool has_line(const std::string& line) const {
    const auto l = lines();
    return std::find(l.begin(), l.end(), line) != l.end();
  }
  std::vector<std::string> executed() {
    auto e = sim.take_executed();
    all_executed.insert(all_executed.end(), e.begin(), e.end());
    return all_executed;
  }

  SimPrinter sim;
  SimTime now{0};
  std::string output;
  std::string boot_output;
  std::vector<std::string> all_executed;
};

// A careful one-line-at-a-time host: resends on request, waits for each `ok`, ignores stale
// resend requests. Returns false if it got stuck.
bool stream(Harness& h, const std::vector<std::string>& commands, SimTime per_line_limit = 30s) {
  std::int64_t next = h.sim.last_line() + 1;
  const std::int64_t first = next;
  std::size_t seen = h.output.size();
  while (next < first + static_cast<std::int64_t>(commands.size())) {
    h.send_numbered(next, commands[static_cast<std::size_t>(next - first)]);
    const SimTime deadline = h.now + per_line_limit;
    std::optional<std::int64_t> resend;
    bool acknowledged = false;
    while (!acknowledged && !resend && h.now < deadline) {
      h.run(1ms);
      std::size_t eol;
      while ((eol = h.output.find('\n', seen)) != std::string::npos) {
        const std::string line = h.output.substr(seen, eol - seen);
        seen = eol + 1;
        if (line.rfind("Resend: ", 0) == 0) resend = std::stoll(line.substr(8));
        else if (line.rfind("ok", 0) == 0) acknowledged = true;
      }
    }
    if (resend) {
      // `Resend: k` names the line the firmware wants next; one beyond what was sent is stale.
      if (*resend >= first && *resend <= next + 1) next = *resend;
      // Let the matching ok (for an accepted line) drain before resending.
      h.run(5ms);
      seen = h.output.size();
      continue;
    }
    if (!acknowledged) return false;
    ++next;
  }
  return true;
}

std::vector<std::string> moves(int n) {
  std::vector<std::string> out;
  for (int i = 0; i < n; ++i) out.push_back("G1 X" + std::to_string(10 + i % 50) + " Y" + std::to_string(20 + i % 7) + " F60000");
  return out;
}

TEST(SimPrinter, BootsWithStart) {
  Harness h(instant_wire());
  EXPECT_EQ(h.boot_output.rfind("start\n", 0), 0u) << h.boot_output;
}

TEST(SimPrinter, AcknowledgesAndLogsNumberedLinesWithoutNumbers) {
  Harness h(instant_wire());
  h.send_numbered(1, "G28");
  h.send_numbered(2, "G1 X10 Y10 F3000");
  h.send("M105");
  h.run(10s);
  EXPECT_EQ(h.count("ok"), 3u) << h.output;
  EXPECT_EQ(h.executed(), (std::vector<std::string>{"G28", "G1 X10 Y10 F3000", "M105"}));
  EXPECT_EQ(h.sim.last_line(), 2);
}

TEST(SimPrinter, ChecksumMismatchAsksForTheLineAgain) {
  Harness h(instant_wire());
  h.send_numbered(1, "G90");
  h.send("N2 G91*0");
  h.run(100ms);
  EXPECT_TRUE(h.has_line("Error:checksum mismatch, Last Line: 1")) << h.output;
  EXPECT_TRUE(h.has_line("Resend: 2")) << h.output;
  EXPECT_EQ(h.executed(), std::vector<std::string>{"G90"});
}

TEST(SimPrinter, WrongLineNumberAsksForTheExpectedLine) {
  Harness h(instant_wire());
  h.send_numbered(1, "G90");
  h.send_numbered(3, "G91");
  h.run(100ms);
  EXPECT_TRUE(h.has_line("Error:Line Number is not Last Line Number+1, Last Line: 1")) << h.output;
  EXPECT_TRUE(h.has_line("Resend: 2")) << h.output;
  EXPECT_EQ(h.executed(), std::vector<std::string>{"G90"});
}

TEST(SimPrinter, NeverExecutesAResentLineTwice) {
  Harness h(instant_wire());
  h.send_numbered(1, "G90");
  h.send_numbered(2, "G92 E0");
  h.run(100ms);
  h.send_numbered(2, "G92 E0");  // as a host that missed the ok would
  h.run(100ms);
  EXPECT_TRUE(h.has_line("Error:Line Number is not Last Line Number+1, Last Line: 2")) << h.output;
  EXPECT_TRUE(h.has_line("Resend: 3"));
  EXPECT_EQ(h.executed(), (std::vector<std::string>{"G90", "G92 E0"}));
}

TEST(SimPrinter, NumberedLineWithoutChecksumIsRefused) {
  Harness h(instant_wire());
  h.send("N1 G28");
  h.run(100ms);
  EXPECT_TRUE(h.has_line("Error:No Checksum with line number, Last Line: 0")) << h.output;
  EXPECT_TRUE(h.executed().empty());
}

TEST(SimPrinter, M110SetsTheLineNumber) {
  Harness h(instant_wire());
  h.send_numbered(500, "M110 N500");  // accepted whatever the last line was
  h.run(100ms);
  h.send_numbered(501, "G90");
  h.send("N-1 M110*15");  // printcore's form: the line number itself is the new one
  h.run(100ms);
  h.send_numbered(0, "G91");
  h.run(100ms);
  EXPECT_EQ(h.count("Error"), 0u) << h.output;
  EXPECT_EQ(h.executed(), (std::vector<std::string>{"M110 N500", "G90", "M110", "G91"}));
}

TEST(SimPrinter, MarlinLineCheckOrder) {
  std::int64_t n = 0;
  EXPECT_EQ(check_numbered_line(format_numbered_line(5, "G1 X1"), 4, &n), SimLineError::none);
  EXPECT_EQ(n, 5);
  EXPECT_EQ(check_numbered_line(format_numbered_line(5, "G1 X1"), 5, &n), SimLineError::line_number);
  EXPECT_EQ(check_numbered_line("N5 G1 X1*1", 4, &n), SimLineError::checksum);
  EXPECT_EQ(check_numbered_line("N5 G1 X1", 4, &n), SimLineError::no_checksum);
  EXPECT_EQ(check_numbered_line("G1 X1", 4, &n), SimLineError::none);  // unnumbered: not checked
  EXPECT_EQ(command_of_line("N12 G1 X1 Y2*99"), "G1 X1 Y2");
  EXPECT_EQ(command_of_line("  M105 "), "M105");
}

TEST(SimPrinter, AdvancedOkReportsLinePlannerAndBuffer) {
  SimConfig c = instant_wire();
  c.advanced_ok = true;
  Harness h(c);
  h.send_numbered(1, "G90");
  h.run(100ms);
  h.send("M114");
  h.run(100ms);
  EXPECT_TRUE(h.has_line("ok N1 P15 B3")) << h.output;
  EXPECT_TRUE(h.has_line("ok P15 B3")) << h.output;
}

TEST(SimPrinter, TemperatureReportFormat) {
  Harness h(instant_wire());
  h.send("M105");
  h.run(10ms);
  ASSERT_EQ(h.lines().size(), 1u) << h.output;
  EXPECT_EQ(h.lines()[0], "ok T:22.00 /0.00 B:22.00 /0.00 @:0 B@:0");
}

TEST(SimPrinter, AutoreportTemperatures) {
  Harness h(instant_wire());
  h.send("M155 S1");
  h.run(3500ms);
  EXPECT_EQ(h.count(" T:"), 3u) << h.output;
  h.send("M155 S0");
  h.run(3s);
  EXPECT_EQ(h.count(" T:"), 3u) << h.output;
}

TEST(SimPrinter, CapabilityReport) {
  Harness h(instant_wire());
  h.send("M115");
  h.run(10ms);
  const auto l = h.lines();
  ASSERT_FALSE(l.empty());
  EXPECT_EQ(l.front().rfind("FIRMWARE_NAME:Marlin", 0), 0u);
  EXPECT_TRUE(h.has_line("Cap:AUTOREPORT_TEMP:1"));
  EXPECT_TRUE(h.has_line("Cap:EMERGENCY_PARSER:1"));
  EXPECT_EQ(l.back(), "ok");
}

TEST(SimHeater, FirstOrderApproachSettlesOnTarget) {
  SimHeater hotend(sim_hotend_model(), 22);
  hotend.set_target(210);
  hotend.update(10);
  const double after10 = hotend.temperature();
  EXPECT_GT(after10, 50);
  EXPECT_LT(after10, 150);
  EXPECT_EQ(hotend.power_report(), 127);
  hotend.update(200);
  EXPECT_NEAR(hotend.temperature(), 210, 0.05);
  EXPECT_LT(hotend.power_report(), 127);
  hotend.switch_off();
  hotend.update(60);  // one time constant: 1/e of the rise is left
  EXPECT_NEAR(hotend.temperature(), 22 + 188 / std::exp(1.0), 0.5);
}

TEST(SimPrinter, M109BlocksWithReportsUntilHot) {
  SimConfig c = instant_wire();
  c.speed = 10;
  Harness h(c);
  h.send("M109 S210");
  h.send("M105");
  h.run(2s);  // 20 physical seconds: still heating
  EXPECT_EQ(h.count("ok"), 0u) << h.output;
  EXPECT_GE(h.count(" T:"), 2u);
  EXPECT_NE(h.output.find(" W:?"), std::string::npos);
  h.run(20s);
  EXPECT_EQ(h.count("ok"), 2u) << h.output;
  EXPECT_NEAR(h.sim.hotend().temperature(), 210, 1.0);
  EXPECT_TRUE(h.has_line("echo:busy: processing"));
}

TEST(SimPrinter, M190WaitsForTheBedAndM140DoesNot) {
  SimConfig c = instant_wire();
  c.speed = 100;
  Harness h(c);
  h.send("M140 S60");
  h.run(10ms);
  EXPECT_EQ(h.count("ok"), 1u);
  h.send("M190 S60");
  h.run(200ms);  // 20 physical seconds: not there yet
  EXPECT_EQ(h.count("ok"), 1u) << h.output;
  h.run(5s);
  EXPECT_EQ(h.count("ok"), 2u) << h.output;
  EXPECT_NEAR(h.sim.bed().temperature(), 60, 1.0);
}

// 20 moves of 100 mm at 100 mm/s: two seconds of physical time each way... at --speed 10, the
// M400 after them is acknowledged after about 20 * 1 s / 10 = 2 s.
void check_planner_time(double speed, SimTime expected) {
  SimConfig c = instant_wire();
  c.speed = speed;
  Harness h(c);
  std::vector<std::string> commands;
  for (int i = 0; i < 20; ++i) commands.push_back(i % 2 ? "G1 X0 F6000" : "G1 X100 F6000");
  commands.push_back("M400");
  const SimTime start = h.now;
  ASSERT_TRUE(stream(h, commands, 60s));
  const SimTime took = h.now - start;
  EXPECT_GT(took, expected * 95 / 100) << "speed " << speed;
  EXPECT_LT(took, expected * 105 / 100 + 20ms) << "speed " << speed;
}

TEST(SimPrinter, PlannerMovesTakeTheirFeedRateTime) {
  check_planner_time(1, 20s);
  check_planner_time(10, 2s);
}

TEST(SimPrinter, OkComesWhenTheMoveEntersThePlanner) {
  SimConfig c = instant_wire();
  c.rx_buffer = 4096;  // the whole burst fits the UART
  Harness h(c);
  for (int i = 1; i <= 19; ++i) h.send_numbered(i, i % 2 ? "G1 X100 F6000" : "G1 X0 F6000");
  h.run(100ms);
  // 15 planner slots; the 16th move waits for the first to finish, with 3 more in the buffer.
  EXPECT_EQ(h.count("ok"), 15u) << h.output;
  EXPECT_EQ(h.sim.buffered_commands(), 4);
  h.run(1s);
  EXPECT_EQ(h.count("ok"), 16u);
}

TEST(SimPrinter, WireByteRate) {
  SimConfig c;
  c.baud = 115200;  // 11520 bytes/s: 87 us a byte
  Harness h(c);
  const std::string line = format_numbered_line(1, "G1 X10.000 Y10.000 Z0.200 E0.12345 F1800 S1 P2 I3 J4 K5");
  ASSERT_GT(line.size(), 55u);
  h.send(line);
  const SimTime wire = std::chrono::microseconds((line.size() + 1) * 1'000'000 / 11520);
  h.run(wire - 1ms);
  EXPECT_EQ(h.count("ok"), 0u);
  h.run(2ms);  // line in, and `ok\n` out (3 bytes, 0.26 ms)
  EXPECT_EQ(h.count("ok"), 1u);
}

TEST(SimPrinter, FullUartBufferLosesBytes) {
  SimConfig c = instant_wire();
  c.bufsize = 1;
  Harness h(c);
  h.send_numbered(1, "G4 S2");
  h.run(10ms);
  for (int i = 2; i < 12; ++i) h.send_numbered(i, "G1 X" + std::to_string(i) + " Y1 Z1 E1 F1000 ; padding");
  h.run(3s);
  // 128 bytes fit; the rest was lost while the dwell blocked reading, so a line number is missing.
  EXPECT_GE(h.count("Error:"), 1u) << h.output;
  const auto executed = h.executed();
  EXPECT_LT(executed.size(), 11u);
}

TEST(SimPrinter, BusyMessagesDuringLongCommands) {
  Harness h(instant_wire());
  h.send("G4 S5");
  h.run(5500ms);
  EXPECT_EQ(h.count("echo:busy: processing"), 2u) << h.output;
  EXPECT_EQ(h.count("ok"), 1u);
}

TEST(SimPrinter, ProbingReadsTheHeightMap) {
  SimConfig c = instant_wire();
  c.speed = 100;
  Harness h(c);
  h.send("G28");
  h.send("G30 X30 Y40");
  h.send("G29");
  h.run(2s);
  char expected[80];
  std::snprintf(expected, sizeof expected, "Bed X: 30.000 Y: 40.000 Z: %.3f", sim_bed_height(30, 40));
  EXPECT_TRUE(h.has_line(expected)) << h.output;
  EXPECT_EQ(h.count("Bed X:"), 10u);
  EXPECT_TRUE(h.has_line("Bilinear Leveling Grid:"));
  EXPECT_EQ(h.count("ok"), 3u);
  EXPECT_NE(sim_bed_height(20, 20), sim_bed_height(200, 200));
}

TEST(SimPrinter, StatusCommands) {
  Harness h(instant_wire());
  h.send("M27");
  h.send("M73 P40 R12");
  h.send("M400");
  h.send("G1 X5 F600");
  h.send("M114");
  h.send("M999999");
  h.run(2s);
  EXPECT_TRUE(h.has_line("Not SD printing"));
  EXPECT_TRUE(h.has_line("X:5.00 Y:0.00 Z:0.00 E:0.00 Count X:400 Y:0 Z:0")) << h.output;
  EXPECT_TRUE(h.has_line("echo:Unknown command: \"M999999\"")) << h.output;
  EXPECT_EQ(h.count("ok"), 6u);
}

TEST(SimPrinter, M112HaltsAtOnceEvenWithAFullBuffer) {
  Harness h(instant_wire());
  for (int i = 1; i <= 5; ++i) h.send_numbered(i, "G4 S10");
  h.run(100ms);
  h.send("M112");
  h.run(100ms);
  EXPECT_TRUE(h.has_line("Error:Printer halted. kill() called!")) << h.output;
  EXPECT_TRUE(h.sim.halted());
  const std::size_t oks = h.count("ok");
  h.send("M105");
  h.run(20s);
  EXPECT_EQ(h.count("ok"), oks);
  h.sim.reboot(h.now);
  h.run(1s);
  EXPECT_FALSE(h.sim.halted());
  EXPECT_TRUE(h.has_line("start"));
}

// Faults, each with a fixed seed.

SimConfig with_faults(const std::string& spec, std::uint64_t seed = 7) {
  SimConfig c = instant_wire();
  c.rx_buffer = 8192;  // bursts of lines fit the UART here; its overflow has its own test
  auto faults = parse_sim_faults(spec);
  EXPECT_TRUE(faults.ok()) << spec;
  c.faults = *faults;
  c.seed = seed;
  return c;
}

TEST(SimFaults, ParsesTheDocumentedSyntax) {
  const auto f = parse_sim_faults("corrupt=0.01,drop-ok=0.005,dup-ok=0.005,spurious-resend=0.002,busy=0.01:2,"
                                  "reset-at=5000,close-at=3000,slow=0.01,hang-at=10:4,action-at=7:pause,wait=2");
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_DOUBLE_EQ(f->corrupt, 0.01);
  EXPECT_DOUBLE_EQ(f->busy_seconds, 2);
  EXPECT_DOUBLE_EQ(f->slow_seconds, 1.5);
  ASSERT_EQ(f->reset_at.size(), 1u);
  EXPECT_EQ(f->reset_at[0].after_command, 5000u);
  EXPECT_EQ(f->hang_at[0].seconds, 4);
  EXPECT_EQ(f->action_at[0].text, "pause");
  EXPECT_TRUE(f->any());
  EXPECT_FALSE(parse_sim_faults("")->any());
  for (const char* bad : {"corrupt=2", "corrupt", "bogus=1", "reset-at=0", "reset-at=x", "drop-ok=0.1:3", "action-at=5"}) {
    const auto r = parse_sim_faults(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.error().message.find(bad), std::string::npos) << r.error().message;
  }
}

TEST(SimFaults, CorruptLinesAreResentAndExecutedOnce) {
  Harness h(with_faults("corrupt=0.2"));
  const auto commands = moves(200);
  ASSERT_TRUE(stream(h, commands));
  EXPECT_EQ(h.executed(), commands);
  EXPECT_GE(h.count("Error:"), 20u) << "about 40 of 200 lines should have been hit";
  EXPECT_LE(h.count("Error:"), 80u);
}

TEST(SimFaults, SameSeedSameFaultsOtherSeedOthers) {
  auto run = [](std::uint64_t seed) {
    Harness h(with_faults("corrupt=0.1,dup-ok=0.1,spurious-resend=0.05", seed));
    stream(h, moves(100));
    return h.output;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

TEST(SimFaults, DroppedOks) {
  Harness h(with_faults("drop-ok=0.25"));
  for (int i = 1; i <= 100; ++i) h.send_numbered(i, "G92 E" + std::to_string(i));
  h.run(1s);
  EXPECT_EQ(h.executed().size(), 100u);
  EXPECT_GT(h.count("ok"), 55u);
  EXPECT_LT(h.count("ok"), 95u);
}

TEST(SimFaults, DuplicatedOks) {
  Harness h(with_faults("dup-ok=0.25"));
  for (int i = 1; i <= 100; ++i) h.send_numbered(i, "G92 E" + std::to_string(i));
  h.run(1s);
  EXPECT_EQ(h.executed().size(), 100u);
  EXPECT_GT(h.count("ok"), 105u);
  EXPECT_LT(h.count("ok"), 145u);
}

TEST(SimFaults, SpuriousResendRefusesAnIntactLineWithoutAnError) {
  Harness h(with_faults("spurious-resend=0.2"));
  const auto commands = moves(100);
  ASSERT_TRUE(stream(h, commands));
  EXPECT_EQ(h.executed(), commands);
  EXPECT_GE(h.count("Resend:"), 5u);
  EXPECT_EQ(h.count("Error:checksum"), 0u);
}

TEST(SimFaults, BusyStalls) {
  Harness h(with_faults("busy=1:2.5"));
  h.send("G90");
  h.run(2400ms);
  EXPECT_EQ(h.count("ok"), 0u);
  EXPECT_EQ(h.count("echo:busy: processing"), 1u) << h.output;
  h.run(200ms);
  EXPECT_EQ(h.count("ok"), 1u);
}

TEST(SimFaults, SlowAnswers) {
  Harness h(with_faults("slow=1:1.5"));
  h.send("G90");
  h.run(1400ms);
  EXPECT_EQ(h.count("ok"), 0u);
  h.run(200ms);
  EXPECT_EQ(h.count("ok"), 1u);
}

TEST(SimFaults, ResetMidJob) {
  Harness h(with_faults("reset-at=5"));
  for (int i = 1; i <= 8; ++i) h.send_numbered(i, "G92 E" + std::to_string(i));
  h.run(1s);
  EXPECT_TRUE(h.has_line("start")) << h.output;
  EXPECT_EQ(h.executed().size(), 5u);
  EXPECT_EQ(h.sim.last_line(), 0);
}

TEST(SimFaults, CloseHangRunawayAndActions) {
  {
    Harness h(with_faults("close-at=2"));
    h.send("G90");
    h.run(10ms);
    EXPECT_FALSE(h.sim.take_close_request());
    h.send("G91");
    h.run(10ms);
    EXPECT_TRUE(h.sim.take_close_request());
    EXPECT_FALSE(h.sim.take_close_request());
  }
  {
    Harness h(with_faults("hang-at=1:2"));
    h.send("G90");
    h.send("M105");
    h.run(1s);
    EXPECT_EQ(h.count("ok"), 1u) << h.output;
    h.run(1500ms);
    EXPECT_EQ(h.count("ok"), 2u) << h.output;
  }
  {
    Harness h(with_faults("runaway-at=1"));
    h.send("G90");
    h.run(10ms);
    EXPECT_TRUE(h.has_line("Error:Thermal Runaway, system stopped! Heater_ID: 0")) << h.output;
    EXPECT_TRUE(h.has_line("Error:Printer halted. kill() called!"));
    EXPECT_TRUE(h.sim.halted());
  }
  {
    Harness h(with_faults("action-at=1:pause,wait=1"));
    h.send("G90");
    h.run(2500ms);
    EXPECT_TRUE(h.has_line("//action:pause")) << h.output;
    EXPECT_EQ(h.count("wait"), 2u) << h.output;
  }
}

}  // namespace
}  // namespace splitprint::printer
