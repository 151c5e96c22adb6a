// The link and job layers against an in-process scripted Marlin-like firmware behind a loopback
// Transport: resends (and stale ones), resend loops, timeouts and pokes, busy, a reset mid-job,
// flow-control windows, M112, pause/resume/cancel, temperature limits.

#include <splitprint/printer/gcode_line.hpp>
#include <splitprint/printer/job.hpp>
#include <splitprint/printer/link.hpp>

#include <gtest/gtest.h>

#include <deque>
#include <functional>
#include <set>
#include <thread>

namespace sp = splitprint::printer;
using namespace std::chrono_literals;

namespace {

// Checks line numbers and checksums like Marlin, keeps up to `bufsize` commands and executes one
// per read() (so `ok`s come back later than the lines, as from a real buffer).
class FakeFirmware : public sp::Transport {
 public:
  int bufsize = 4;
  bool advanced_ok = false;
  std::set<std::int64_t> corrupt_once;            // these line numbers arrive corrupted the first time
  std::int64_t corrupt_always = -1;               // this one always
  std::set<std::int64_t> drop_ok_of;              // the ok of these lines is lost
  std::int64_t silent_after = -1;                 // stop answering once this line is executed
  std::int64_t start_after = -1;                  // reboot (`start`) after executing this line
  std::int64_t halt_after = -1;
  std::map<std::int64_t, std::string> emit_after; // a line to send after executing this one
  int busy_reads = 0;                             // `busy` answers before executing each G28

  std::vector<std::string> executed;
  std::vector<std::string> raw_writes;
  int max_buffered = 0;

  sp::Error open() override {
    open_ = true;
    return {};
  }
  void close() override { open_ = false; }
  bool is_open() const override { return open_; }
  std::string name() const override { return "fake"; }

  std::error_code write(std::string_view bytes) override {
    std::lock_guard lock(mutex_);
    raw_writes.emplace_back(bytes);
    std::string line(bytes);
    while (!line.empty() && line.back() == '\n') line.pop_back();
    receive(line);
    return {};
  }

  std::error_code read(std::string& out, std::chrono::milliseconds timeout) override {
    {
      std::lock_guard lock(mutex_);
      execute_one();
      if (!output_.empty()) {
        out += output_;
        output_.clear();
        return {};
      }
    }
    std::this_thread::sleep_for(std::min<std::chrono::milliseconds>(timeout, 1ms));
    return {};
  }

 private:
  void say(const std::string& line) { output_ += line + "\n"; }

  void receive(std::string line) {
    if (silent_) return;
    if (line == "M112") {
      executed.push_back("M112");
      say("Error:Printer halted. kill() called!");
      silent_ = true;
      return;
    }
    const auto parsed = sp::parse_numbered_line(line);
    ASSERT_TRUE(parsed.ok());
    if (!parsed->number) {  // unnumbered: executed directly
      if (parsed->command == "M115") {
        say("FIRMWARE_NAME:Fake");
        say("Cap:EMERGENCY_PARSER:1");
      }
      executed.push_back(parsed->command);
      ok(std::nullopt);
      return;
    }
    const std::int64_t n = *parsed->number;
    const bool is_m110 = parsed->command.rfind("M110", 0) == 0;
    bool corrupted = n == corrupt_always;
    if (corrupt_once.erase(n) > 0) corrupted = true;
    if (rejecting_) return;  // flushed, as Marlin drops what arrived after an error
    if (!is_m110 && n != last_line_ + 1) return reject("Line Number is not Last Line Number+1");
    if (corrupted || !parsed->checksum_matches) return reject("checksum mismatch");
    last_line_ = is_m110 ? 0 : n;
    if (is_m110) {
      ok(n);
      return;
    }
    buffer_.push_back({n, parsed->command});
    max_buffered = std::max(max_buffered, static_cast<int>(buffer_.size()));
  }

  void reject(const char* why) {
    say(std::string("Error:") + why + ", Last Line: " + std::to_string(last_line_));
    say("Resend: " + std::to_string(last_line_ + 1));
    say("ok");  // flush_and_request_resend's plain `ok`, also with ADVANCED_OK
    rejecting_ = true;  // until the next read: models the flushed receive buffer
  }

  void ok(std::optional<std::int64_t> n) {
    if (advanced_ok)
      say("ok N" + std::to_string(n.value_or(last_line_)) + " P15 B" +
          std::to_string(bufsize - static_cast<int>(buffer_.size()) - 1));  // the answered command still holds its slot
    else
      say("ok");
  }

  void execute_one() {
    rejecting_ = false;
    if (silent_ || buffer_.empty()) return;
    auto [n, command] = buffer_.front();
    if (command == "G28" && busy_left_ < 0) busy_left_ = busy_reads;
    if (busy_left_ > 0) {
      --busy_left_;
      say("echo:busy: processing");
      return;
    }
    busy_left_ = -1;
    buffer_.pop_front();
    executed.push_back(command);
    if (n == start_after) {
      say("start");
      return;
    }
    if (n == halt_after) {
      say("Error:Printer halted. kill() called!");
      silent_ = true;
      return;
    }
    if (drop_ok_of.count(n)) {
    } else if (command == "M105") {
      say("ok T:20.0 /0.0 B:20.0 /0.0 @:0 B@:0");  // M105's answer carries the report, no ADVANCED_OK fields
    } else {
      ok(n);
    }
    if (auto it = emit_after.find(n); it != emit_after.end()) say(it->second);
    if (n == silent_after) silent_ = true;
  }

  std::mutex mutex_;
  bool open_ = false;
  bool silent_ = false;
  bool rejecting_ = false;
  int busy_left_ = -1;
  std::int64_t last_line_ = 0;
  std::deque<std::pair<std::int64_t, std::string>> buffer_;
  std::string output_;
};

sp::GcodeFile numbered_job(int lines) {
  std::string text = "G28\nG1 Z5 F3000 ; lift\n";
  for (int i = 0; i < lines; ++i) text += "G1 X" + std::to_string(i % 200) + " Y" + std::to_string(i / 7) + " E0." + std::to_string(i % 10) + "\n";
  text += "M84\n";
  return sp::gcode_from_text(text, "job.gcode");
}

// What the firmware executed of the job: the handshake (M115, M110) and the link's M105 pokes
// taken out.
std::vector<std::string> job_commands(const std::vector<std::string>& executed) {
  std::vector<std::string> out;
  for (const auto& c : executed)
    if (c != "M115" && c != "M105" && c.rfind("M110", 0) != 0) out.push_back(c);
  return out;
}

struct Run {
  sp::Error error;
  sp::LinkStatistics stats;
  sp::FirmwareInfo firmware;
};

Run run_job(FakeFirmware& fw, const sp::GcodeFile& gcode, sp::LinkOptions options = {},
            std::function<void(sp::Job&, sp::Link&)> setup = {}) {
  sp::Link link(fw, options);
  Run run;
  if (auto error = link.connect()) {
    run.error = error;
    return run;
  }
  sp::Job job(link, gcode);
  if (setup) setup(job, link);
  run.error = job.run();
  run.stats = link.statistics();
  run.firmware = link.firmware();
  return run;
}

sp::LinkOptions fast_options() {
  sp::LinkOptions o;
  o.answer_timeout = 100ms;
  o.connect_timeout = 2000ms;
  return o;
}

}  // namespace

TEST(Link, StreamsEveryCommandOnceInOrderOneInFlight) {
  FakeFirmware fw;
  const auto gcode = numbered_job(300);
  const auto run = run_job(fw, gcode, fast_options());
  ASSERT_FALSE(run.error) << run.error.message;
  EXPECT_EQ(job_commands(fw.executed), gcode.commands);
  EXPECT_EQ(fw.max_buffered, 1);  // no buffer information: one line in flight
  EXPECT_EQ(run.firmware.firmware_name, "FIRMWARE_NAME:Fake");
  EXPECT_TRUE(run.firmware.capabilities.at("EMERGENCY_PARSER"));
  // Every numbered line carries a valid checksum; M110 N0 came first.
  EXPECT_NE(std::find(fw.raw_writes.begin(), fw.raw_writes.end(), sp::format_numbered_line(0, "M110 N0") + "\n"),
            fw.raw_writes.end());
}

TEST(Link, ConfiguredBufferKeepsSeveralLinesInFlight) {
  FakeFirmware fw;
  auto options = fast_options();
  options.receive_buffer = 4;
  const auto gcode = numbered_job(300);
  const auto run = run_job(fw, gcode, options);
  ASSERT_FALSE(run.error) << run.error.message;
  EXPECT_EQ(job_commands(fw.executed), gcode.commands);
  EXPECT_EQ(fw.max_buffered, 4);
}

TEST(Link, AdvancedOkSetsTheWindow) {
  FakeFirmware fw;
  fw.advanced_ok = true;
  fw.bufsize = 6;
  const auto gcode = numbered_job(300);
  const auto run = run_job(fw, gcode, fast_options());
  ASSERT_FALSE(run.error) << run.error.message;
  EXPECT_TRUE(run.firmware.advanced_ok);
  EXPECT_EQ(run.firmware.buffer_capacity, 6);
  EXPECT_GT(fw.max_buffered, 1);
  EXPECT_LE(fw.max_buffered, 6);
  EXPECT_EQ(job_commands(fw.executed), gcode.commands);
}

TEST(Link, ResendsCorruptedLinesAndIgnoresStaleRequests) {
  for (const bool advanced : {false, true}) {
    FakeFirmware fw;
    fw.advanced_ok = advanced;
    fw.corrupt_once = {5, 17, 18, 40, 41, 42, 150};
    auto options = fast_options();
    options.receive_buffer = advanced ? 0 : 4;
    const auto gcode = numbered_job(200);
    const auto run = run_job(fw, gcode, options);
    ASSERT_FALSE(run.error) << run.error.message;
    EXPECT_EQ(job_commands(fw.executed), gcode.commands) << "advanced " << advanced;
    EXPECT_GE(run.stats.resends_acted, 5u);
  }
}

TEST(Link, StaleDuplicateResendRequestsAreIgnored) {
  FakeFirmware fw;
  fw.corrupt_once = {10};
  auto options = fast_options();
  options.receive_buffer = 4;
  // The firmware's flush drops the lines behind the bad one; repeat the request as Marlin does for
  // each of them: only the first is acted on.
  fw.emit_after[9] = "Resend: 10\nok";
  const auto gcode = numbered_job(60);
  const auto run = run_job(fw, gcode, options);
  ASSERT_FALSE(run.error) << run.error.message;
  EXPECT_EQ(job_commands(fw.executed), gcode.commands);
  EXPECT_GE(run.stats.resends_ignored, 1u);
}

TEST(Link, ResendLoopFailsAfterTheBound) {
  FakeFirmware fw;
  fw.corrupt_always = 12;
  auto options = fast_options();
  options.max_resends_per_line = 5;
  const auto run = run_job(fw, numbered_job(50), options);
  ASSERT_TRUE(run.error);
  EXPECT_EQ(run.error.code, sp::Errc::resend_loop);
  EXPECT_NE(run.error.message.find("line 12"), std::string::npos) << run.error.message;
}

TEST(Link, SilentFirmwareIsPokedThenTheJobFails) {
  FakeFirmware fw;
  fw.silent_after = 20;
  auto options = fast_options();
  options.max_pokes = 2;
  const auto run = run_job(fw, numbered_job(50), options);
  ASSERT_TRUE(run.error);
  EXPECT_EQ(run.error.code, sp::Errc::timeout);
  EXPECT_EQ(run.stats.pokes, 2u);
  EXPECT_NE(run.error.message.find("M105"), std::string::npos) << run.error.message;
}

TEST(Link, LostOkIsRecoveredByAPoke) {
  FakeFirmware fw;
  fw.drop_ok_of = {30};
  const auto gcode = numbered_job(60);
  const auto run = run_job(fw, gcode, fast_options());
  ASSERT_FALSE(run.error) << run.error.message;
  EXPECT_EQ(job_commands(fw.executed), gcode.commands);
  EXPECT_GE(run.stats.pokes, 1u);
}

TEST(Link, LostOkWithAdvancedOkNeedsNoPoke) {
  FakeFirmware fw;
  fw.advanced_ok = true;
  fw.drop_ok_of = {30, 31};
  const auto gcode = numbered_job(60);
  const auto run = run_job(fw, gcode, fast_options());
  ASSERT_FALSE(run.error) << run.error.message;
  EXPECT_EQ(job_commands(fw.executed), gcode.commands);
}

TEST(Link, BusyExtendsTheTimeout) {
  FakeFirmware fw;
  fw.busy_reads = 400;  // far longer than answer_timeout, answered by busy lines
  auto options = fast_options();
  options.answer_timeout = 20ms;
  options.long_command_timeout = 20ms;
  const auto gcode = numbered_job(10);
  const auto run = run_job(fw, gcode, options);
  ASSERT_FALSE(run.error) << run.error.message;
  EXPECT_EQ(run.stats.pokes, 0u);
  EXPECT_EQ(job_commands(fw.executed), gcode.commands);
}

TEST(Link, LongCommandsGetTheLongTimeout) {
  EXPECT_TRUE(sp::is_long_command("G28"));
  EXPECT_TRUE(sp::is_long_command("G29"));
  EXPECT_TRUE(sp::is_long_command("M109 S210"));
  EXPECT_TRUE(sp::is_long_command("M190 S60"));
  EXPECT_TRUE(sp::is_long_command("G4 P500"));
  EXPECT_FALSE(sp::is_long_command("G1 X1"));
  EXPECT_FALSE(sp::is_long_command("M104 S210"));
}

TEST(Link, StartMidJobStopsTheJob) {
  FakeFirmware fw;
  fw.start_after = 25;
  const auto run = run_job(fw, numbered_job(100), fast_options());
  ASSERT_TRUE(run.error);
  EXPECT_EQ(run.error.code, sp::Errc::printer_reset);
  EXPECT_LT(fw.executed.size(), 40u);  // stopped streaming at once
}

TEST(Link, HaltStopsTheJob) {
  FakeFirmware fw;
  fw.halt_after = 15;
  const auto run = run_job(fw, numbered_job(100), fast_options());
  ASSERT_TRUE(run.error);
  EXPECT_EQ(run.error.code, sp::Errc::printer_halted);
  EXPECT_NE(run.error.message.find("halted"), std::string::npos);
}

TEST(Link, EmergencyStopGoesPastTheQueue) {
  FakeFirmware fw;
  auto options = fast_options();
  options.receive_buffer = 4;
  const auto run = run_job(fw, numbered_job(200), options, [](sp::Job& job, sp::Link& link) {
    link.on_sent = [&job](std::int64_t tag) {
      if (tag == 50) job.emergency_stop();
    };
  });
  ASSERT_TRUE(run.error);
  EXPECT_EQ(run.error.code, sp::Errc::printer_halted);
  const auto m112 = std::find(fw.raw_writes.begin(), fw.raw_writes.end(), "M112\n");
  ASSERT_NE(m112, fw.raw_writes.end());
  EXPECT_LT(fw.raw_writes.end() - m112, 3);  // nothing more than a line after it
  EXPECT_LT(fw.executed.size(), 60u);
}

TEST(Link, TemperatureBeyondTheLimitIsRefusedBeforeSending) {
  FakeFirmware fw;
  const auto gcode = sp::gcode_from_text("G28\nM104 S200\nG1 X1\nM140 S150 ; too hot\n", "hot.gcode");
  const auto run = run_job(fw, gcode, fast_options());
  ASSERT_TRUE(run.error);
  EXPECT_EQ(run.error.code, sp::Errc::temperature_limit);
  EXPECT_NE(run.error.message.find("hot.gcode:4"), std::string::npos) << run.error.message;
  EXPECT_NE(run.error.message.find("M140 S150"), std::string::npos);
  EXPECT_EQ(job_commands(fw.executed).size(), 0u);
}

TEST(Link, HostActionsPauseAndResume) {
  FakeFirmware fw;
  const auto gcode = sp::gcode_from_text("G28\nM104 S205\nM140 S55\nG1 X10 Y20 Z0.3\nG1 X11\nG1 X12\nG1 X13\nM84\n", "p.gcode");
  fw.emit_after[4] = "//action:pause";
  auto options = fast_options();
  sp::Link link(fw, options);
  ASSERT_FALSE(link.connect());
  sp::Job job(link, gcode);
  bool resumed = false;
  job.on_progress = [&](const sp::JobProgress& p) {
    if (p.state == sp::JobState::paused && !resumed) {
      resumed = true;
      job.resume();
    }
  };
  const auto error = job.run();
  ASSERT_FALSE(error) << error.message;
  EXPECT_TRUE(resumed);
  const auto executed = job_commands(fw.executed);
  // Each job line once, in order; the pause parks after the move at X10 and returns there.
  std::vector<std::string> job_only;
  for (const auto& c : executed)
    if (std::find(gcode.commands.begin(), gcode.commands.end(), c) != gcode.commands.end()) job_only.push_back(c);
  EXPECT_EQ(job_only, gcode.commands);
  const auto at = [&](const std::string& c) { return std::find(executed.begin(), executed.end(), c) - executed.begin(); };
  EXPECT_LT(at("M400"), at("G1 X0 Y0 F6000"));
  EXPECT_LT(at("G1 X0 Y0 F6000"), at("M109 S205"));
  // The return move goes to where the last sent move ended (X10 or X11, Y20), before the rest.
  const auto back = std::find_if(executed.begin(), executed.end(), [](const std::string& c) {
    return c.rfind("G1 X1", 0) == 0 && c.size() > 10 && c.substr(c.size() - 10) == " Y20 F6000";
  });
  ASSERT_NE(back, executed.end());
  EXPECT_LT(at("M190 S55"), back - executed.begin());
  EXPECT_LT(at("G1 Z0.3 F600"), at("G1 X13"));
}

TEST(Link, HostActionCancelRunsTheSafeEndGcode) {
  FakeFirmware fw;
  fw.emit_after[10] = "//action:cancel";
  const auto run = run_job(fw, numbered_job(100), fast_options());
  ASSERT_TRUE(run.error);
  EXPECT_EQ(run.error.code, sp::Errc::cancelled);
  const auto executed = job_commands(fw.executed);
  ASSERT_GE(executed.size(), 4u);
  const std::vector<std::string> tail(executed.end() - 4, executed.end());
  EXPECT_EQ(tail, (std::vector<std::string>{"M104 S0", "M140 S0", "M107", "M84"}));
  EXPECT_LT(executed.size(), 30u);
}

TEST(Link, ProgressCountsLinesAndBytes) {
  FakeFirmware fw;
  const auto gcode = numbered_job(100);
  sp::Link link(fw, fast_options());
  ASSERT_FALSE(link.connect());
  sp::Job job(link, gcode);
  double last_percent = -1;
  bool monotonic = true;
  job.on_progress = [&](const sp::JobProgress& p) {
    monotonic = monotonic && p.percent >= last_percent;
    last_percent = p.percent;
  };
  ASSERT_FALSE(job.run());
  const auto p = job.progress();
  EXPECT_TRUE(monotonic);
  EXPECT_EQ(p.state, sp::JobState::finished);
  EXPECT_EQ(p.lines_done, gcode.commands.size());
  EXPECT_EQ(p.bytes_done, p.bytes_total);
  EXPECT_DOUBLE_EQ(p.percent, 100.0);
  EXPECT_GT(p.elapsed_s, 0.0);
}

TEST(GcodeFile, ReadErrorsNameTheFile) {
  const auto missing = sp::read_gcode_file("/nonexistent/job.gcode");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/nonexistent/job.gcode"), std::string::npos);
  const auto text = sp::gcode_from_text("; header\n\nG28 ; home\n  G1 X1\n", "t.gcode");
  EXPECT_EQ(text.commands, (std::vector<std::string>{"G28", "G1 X1"}));
  EXPECT_EQ(text.file_lines, (std::vector<std::size_t>{3, 4}));
}
