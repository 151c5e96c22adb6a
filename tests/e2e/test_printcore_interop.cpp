// Interoperability with a host nobody here wrote: Debian's printrun `printcore` prints a cut of a
// real PrusaSlicer job on `splitprint sim` at 115200 baud, and the simulator's executed log must
// hold exactly the file's commands, in order, once each.

#include "sim_process.hpp"

#include <splitprint/printer/gcode_line.hpp>

#include <gtest/gtest.h>

namespace splitprint::test {
namespace {

// printcore ships in Debian's `printcore` package (pulled in by `printrun`); ask dpkg where.
std::string find_printcore() {
  std::string listing;
  run_command("dpkg -L printcore printrun 2>/dev/null", &listing);
  std::istringstream in(listing);
  for (std::string line; std::getline(in, line);)
    if (line.size() >= 14 && line.compare(line.size() - 14, 14, "/bin/printcore") == 0) return line;
  return {};
}

// The first `count` lines of a shared job, written to `out`; returns the commands in them.
std::vector<std::string> cut_job(const std::filesystem::path& job, std::size_t count, const std::filesystem::path& out) {
  std::ifstream in(job);
  std::ofstream cut(out);
  std::vector<std::string> commands;
  std::string line;
  for (std::size_t i = 0; i < count && std::getline(in, line); ++i) {
    cut << line << '\n';
    if (auto command = printer::strip_gcode_line(line); !command.empty()) commands.push_back(std::move(command));
  }
  return commands;
}

TEST(PrintcoreInterop, PrintsAJobCutAndTheExecutedLogMatches) {
  const std::string printcore = find_printcore();
  ASSERT_FALSE(printcore.empty()) << "printcore not found: install Debian's printrun";
  const auto job = shared_path("gcode/fandisk-40mm.gcode");
  ASSERT_TRUE(std::filesystem::exists(job)) << job;

  TempDir dir;
  const auto cut = dir.path() / "cut.gcode";
  // The start G-code (heating, homing) and the first layers: ~2000 lines.
  const auto commands = cut_job(job, 2000, cut);
  ASSERT_GT(commands.size(), 1500u);
  for (const auto& c : commands) ASSERT_TRUE(c.rfind("M105", 0) != 0 && c.rfind("M110", 0) != 0) << c;

  const auto link = dir.path() / "printer";
  const auto log = dir.path() / "executed.log";
  SimProcess sim({"--link", link.string(), "--baud", "115200", "--speed", "1000", "--log", log.string()}, dir.path());
  sim.stdout_line(0);
  std::string output;
  const int status = run_command("/usr/bin/python3 " + printcore + " -b 115200 -s " + link.string() + " " +
                                     cut.string() + " 2>&1",
                                 &output);
  EXPECT_EQ(status, 0) << output;
  // printcore returns once the last line is sent; give the firmware a moment to take it.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(sim.stop(), 0) << sim.error_output();

  // printcore adds its own housekeeping (M105 while connecting, M110 around the job).
  std::vector<std::string> executed;
  for (auto& c : read_lines(log))
    if (c != "M105" && c.rfind("M110", 0) != 0) executed.push_back(c);
  ASSERT_EQ(executed.size(), commands.size()) << output;
  for (std::size_t i = 0; i < commands.size(); ++i) ASSERT_EQ(executed[i], commands[i]) << "command " << i;
}

}  // namespace
}  // namespace splitprint::test
