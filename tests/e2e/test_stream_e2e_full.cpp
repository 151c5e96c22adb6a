// One full shared G-code file (about 45k lines) streamed at 250000 baud with the sim's physical
// time sped up and a mix of faults; the executed log must equal the file's commands exactly.
// About a minute and a half: labelled slow.

#include "paths.hpp"

#include <splitprint/printer/job.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <thread>

namespace sp = splitprint::printer;
namespace fs = std::filesystem;
using splitprint::test::cli_path;
using splitprint::test::run_command;
using splitprint::test::shared_path;
using splitprint::test::TempDir;

TEST(StreamE2eFull, FandiskUnderMixedFaults) {
  TempDir dir;
  const fs::path gcode = shared_path("gcode/fandisk-40mm.gcode");
  const auto expected = sp::read_gcode_file(gcode);
  ASSERT_TRUE(expected.ok());
  const fs::path link = dir.path() / "printer", log = dir.path() / "sim.log", out = dir.path() / "sim.out";
  std::string pid_text;
  run_command(cli_path().string() + " sim --link " + link.string() + " --log " + log.string() +
                  " --baud 250000 --speed 1000 --advanced-ok --seed 3 --faults corrupt=0.01,drop-ok=0.002,dup-ok=0.002,"
                  "spurious-resend=0.002,close-at=20000 >" + out.string() + " 2>/dev/null & echo $!",
              &pid_text);
  const int pid = std::stoi(pid_text);
  for (int i = 0; i < 200 && fs::file_size(out) == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::string output;
  const int code = run_command(cli_path().string() + " print " + gcode.string() + " --port " + link.string() +
                                   " --quiet --timeout 0.5", &output);
  ::kill(pid, SIGINT);
  for (int i = 0; i < 100 && ::kill(pid, 0) == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_EQ(code, 0) << output;
  std::vector<std::string> executed;
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);)
    if (line != "M115" && line != "M105" && line.rfind("M110", 0) != 0) executed.push_back(line);
  EXPECT_EQ(executed, expected->commands);
}
