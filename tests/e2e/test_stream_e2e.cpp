// End to end over real ptys: `splitprint print` streams cuts of the shared PrusaSlicer G-code to
// `splitprint sim` under each fault type and a mix; the simulator's --log of executed commands must
// equal the file's commands exactly (the link's own M115/M110/M105 taken out).

#include "paths.hpp"

#include <splitprint/printer/job.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <sstream>
#include <thread>

namespace sp = splitprint::printer;
namespace fs = std::filesystem;
using splitprint::test::cli_path;
using splitprint::test::run_command;
using splitprint::test::shared_path;
using splitprint::test::TempDir;

namespace {

std::vector<std::string> read_lines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// The first `lines` lines of a shared G-code file, written into `dir`.
fs::path cut_of(const std::string& name, std::size_t lines, const fs::path& dir) {
  std::ifstream in(shared_path("gcode/" + name));
  const fs::path out_path = dir / ("cut-" + name);
  std::ofstream out(out_path);
  std::string line;
  for (std::size_t i = 0; i < lines && std::getline(in, line); ++i) out << line << '\n';
  return out_path;
}

// A `splitprint sim` in the background, stopped (SIGINT) when the object dies.
class Simulator {
 public:
  Simulator(const fs::path& dir, const std::string& arguments) : link_(dir / "printer"), log_(dir / "sim.log") {
    const fs::path out = dir / "sim.out";
    std::string pid_text;
    const std::string command = cli_path().string() + " sim --link " + link_.string() + " --log " + log_.string() + " " +
                                arguments + " >" + out.string() + " 2>" + (dir / "sim.err").string() + " & echo $!";
    run_command(command, &pid_text);
    pid_ = std::stoi(pid_text);
    for (int i = 0; i < 200 && read_lines(out).empty(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ~Simulator() { stop(); }
  void stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGINT);
    for (int i = 0; i < 100 && ::kill(pid_, 0) == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    pid_ = -1;
  }
  const fs::path& link() const { return link_; }
  std::vector<std::string> executed() const { return read_lines(log_); }

 private:
  fs::path link_, log_;
  int pid_ = -1;
};

std::vector<std::string> job_commands(const std::vector<std::string>& executed) {
  std::vector<std::string> out;
  for (const auto& c : executed)
    if (c != "M115" && c != "M105" && c.rfind("M110", 0) != 0) out.push_back(c);
  return out;
}

struct Outcome {
  int exit_code;
  std::string output;
  std::vector<std::string> executed;
  std::vector<std::string> expected;
};

Outcome stream(const std::string& file, std::size_t lines, const std::string& sim_arguments,
               const std::string& print_arguments = "--buffer 4 --timeout 0.5") {
  TempDir dir;
  const fs::path gcode = lines ? cut_of(file, lines, dir.path()) : shared_path("gcode/" + file);
  const auto expected = sp::read_gcode_file(gcode);
  EXPECT_TRUE(expected.ok());
  Simulator sim(dir.path(), sim_arguments);
  Outcome o;
  o.exit_code = run_command(cli_path().string() + " print " + gcode.string() + " --port " + sim.link().string() +
                                " --quiet " + print_arguments,
                            &o.output);
  sim.stop();
  o.executed = job_commands(sim.executed());
  if (expected.ok()) o.expected = expected->commands;
  return o;
}

constexpr const char* fast_sim = "--baud 0 --speed 1000";

}  // namespace

TEST(StreamE2e, CleanLinkPlainOk) {
  const auto o = stream("fandisk-40mm.gcode", 3000, fast_sim);
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_EQ(o.executed, o.expected);
}

TEST(StreamE2e, CleanLinkAdvancedOk) {
  const auto o = stream("homer-60mm-support.gcode", 3000, std::string(fast_sim) + " --advanced-ok", "--timeout 0.5");
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("ADVANCED_OK"), std::string::npos) << o.output;
  EXPECT_EQ(o.executed, o.expected);
}

class StreamUnderFault : public ::testing::TestWithParam<const char*> {};

TEST_P(StreamUnderFault, ExecutesEveryCommandOnceInOrder) {
  for (const char* ok_mode : {"", " --advanced-ok"}) {
    const auto o = stream("fandisk-40mm.gcode", 2500,
                          std::string(fast_sim) + ok_mode + " --seed 7 --faults " + GetParam(),
                          *ok_mode ? "--timeout 0.5" : "--buffer 4 --timeout 0.5");
    ASSERT_EQ(o.exit_code, 0) << GetParam() << ok_mode << "\n" << o.output;
    EXPECT_EQ(o.executed, o.expected) << GetParam() << ok_mode;
  }
}

INSTANTIATE_TEST_SUITE_P(Faults, StreamUnderFault,
                         ::testing::Values("corrupt=0.03", "drop-ok=0.01", "dup-ok=0.02", "spurious-resend=0.02",
                                           "busy=0.002:0.7", "slow=0.005:0.3", "wait=0.2", "close-at=700",
                                           "hang-at=900:1.2",
                                           "corrupt=0.02,drop-ok=0.005,dup-ok=0.005,spurious-resend=0.005,"
                                           "busy=0.001:0.5,slow=0.002:0.3,close-at=1500"));

TEST(StreamE2e, ResetMidJobFailsAndStopsStreaming) {
  const auto o = stream("fandisk-40mm.gcode", 2500, std::string(fast_sim) + " --faults reset-at=800");
  EXPECT_NE(o.exit_code, 0);
  EXPECT_NE(o.output.find("restarted"), std::string::npos) << o.output;
  // What ran before the reset is a prefix of the job; nothing was streamed after it.
  ASSERT_LE(o.executed.size(), o.expected.size());
  EXPECT_LT(o.executed.size(), 810u);
  EXPECT_TRUE(std::equal(o.executed.begin(), o.executed.end(), o.expected.begin()));
}

TEST(StreamE2e, ThermalRunawayFailsTheJob) {
  const auto o = stream("fandisk-40mm.gcode", 2500, std::string(fast_sim) + " --faults runaway-at=300");
  EXPECT_NE(o.exit_code, 0);
  EXPECT_NE(o.output.find("halted"), std::string::npos) << o.output;
}

TEST(StreamE2e, HostActionCancel) {
  const auto o = stream("fandisk-40mm.gcode", 2500, std::string(fast_sim) + " --faults action-at=500:cancel");
  EXPECT_NE(o.exit_code, 0);
  EXPECT_NE(o.output.find("cancelled"), std::string::npos) << o.output;
  ASSERT_GE(o.executed.size(), 4u);
  EXPECT_EQ(o.executed.back(), "M84");
}

TEST(StreamE2e, MissingPortFailsWithTheReason) {
  TempDir dir;
  std::string output;
  const auto gcode = cut_of("fandisk-40mm.gcode", 50, dir.path());
  const int code = run_command(cli_path().string() + " print " + gcode.string() + " --port /nonexistent/tty", &output);
  EXPECT_NE(code, 0);
  EXPECT_NE(output.find("/nonexistent/tty"), std::string::npos) << output;
}
