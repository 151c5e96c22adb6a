// `splitprint sim` over a real pseudo-terminal: the port, the symlink, numbered lines and oks,
// hosts closing and reopening the port, the executed log, a closed link, the wire's byte rate.

#include "sim_process.hpp"

#include <splitprint/printer/gcode_line.hpp>

#include <gtest/gtest.h>

namespace splitprint::test {
namespace {

using namespace std::chrono_literals;
using printer::format_numbered_line;

bool has_oks(const std::vector<std::string>& lines, std::size_t n) { return count_prefix(lines, "ok") >= n; }

TEST(SimPty, PrintsThePortAndLinksIt) {
  TempDir dir;
  const auto link = dir.path() / "printer";
  std::filesystem::path port;
  {
    SimProcess sim({"--link", link.string(), "--baud", "0"}, dir.path());
    port = sim.stdout_line(0);
    EXPECT_EQ(port.string().rfind("/dev/pts/", 0), 0u) << port;
    ASSERT_TRUE(std::filesystem::is_symlink(link));
    EXPECT_EQ(std::filesystem::read_symlink(link), port);
    EXPECT_EQ(sim.stop(), 0) << sim.error_output();
  }
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(link))) << "the link outlived the simulator";
}

TEST(SimPty, RefusesToReplaceAFileWithTheLink) {
  TempDir dir;
  const auto file = dir.path() / "not-a-link";
  { std::ofstream(file) << "keep me"; }
  std::string output;
  const int status = run_command(cli_path().string() + " sim --link " + file.string(), &output);
  EXPECT_NE(status, 0);
  EXPECT_NE(output.find("not a symlink"), std::string::npos) << output;
  EXPECT_EQ(read_text(file), "keep me");
}

TEST(SimPty, NumberedLinesAreAcknowledgedAndLoggedWithoutNumbers) {
  TempDir dir;
  const auto link = dir.path() / "printer";
  const auto log = dir.path() / "executed.log";
  SimProcess sim({"--link", link.string(), "--log", log.string(), "--speed", "1000"}, dir.path());
  sim.stdout_line(0);
  const int fd = open_port(link);
  ASSERT_GE(fd, 0);
  std::vector<std::string> sent;
  std::int64_t n = 1;
  for (int i = 0; i < 50; ++i) {
    const std::string command = "G1 X" + std::to_string(i) + " Y" + std::to_string(2 * i) + " F6000";
    ASSERT_TRUE(write_all(fd, format_numbered_line(n++, command) + "\n"));
    sent.push_back(command);
    const auto lines = read_lines_until(fd, [](const auto& l) { return has_oks(l, 1); }, 5s);
    ASSERT_EQ(count_prefix(lines, "ok"), 1u) << "line " << i;
  }
  // A corrupted line: Marlin's error and resend request, then the good line goes through.
  ASSERT_TRUE(write_all(fd, "N51 M400*1\n"));
  // As Marlin's flush_and_request_resend, the request comes with a plain `ok` for the refused line.
  auto lines = read_lines_until(fd, [](const auto& l) { return count_prefix(l, "Resend:") > 0 && has_oks(l, 1); }, 5s);
  EXPECT_EQ(count_prefix(lines, "Error:checksum mismatch, Last Line: 50"), 1u);
  EXPECT_EQ(count_prefix(lines, "Resend: 51"), 1u);
  EXPECT_EQ(lines.back(), "ok");
  ASSERT_TRUE(write_all(fd, format_numbered_line(51, "M400") + "\n"));
  sent.push_back("M400");
  lines = read_lines_until(fd, [](const auto& l) { return has_oks(l, 1); }, 5s);
  EXPECT_EQ(count_prefix(lines, "ok"), 1u);
  close(fd);
  EXPECT_EQ(sim.stop(), 0) << sim.error_output();
  EXPECT_EQ(read_lines(log), sent);
}

TEST(SimPty, SurvivesTheHostClosingAndReopening) {
  TempDir dir;
  const auto link = dir.path() / "printer";
  SimProcess sim({"--link", link.string(), "--baud", "0", "--faults", "wait=0.05"}, dir.path());
  sim.stdout_line(0);
  for (int session = 0; session < 3; ++session) {
    const int fd = open_port(link);
    ASSERT_GE(fd, 0);
    // The firmware says `wait` while idle; a new session must not see the last session's output.
    const auto greeting = read_lines_until(fd, [](const auto& l) { return !l.empty(); }, 5s);
    ASSERT_FALSE(greeting.empty());
    EXPECT_EQ(greeting.front(), "wait") << "session " << session << " saw stale output";
    ASSERT_TRUE(write_all(fd, format_numbered_line(session + 1, "G92 E" + std::to_string(session)) + "\n"));
    const auto lines = read_lines_until(fd, [](const auto& l) { return has_oks(l, 1); }, 5s);
    EXPECT_EQ(count_prefix(lines, "ok"), 1u) << "session " << session;
    EXPECT_EQ(count_prefix(lines, "Error"), 0u) << "the line number must have survived the reopen";
    std::this_thread::sleep_for(200ms);  // let more `wait`s pile up unread before closing
    close(fd);
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(sim.stop(), 0) << sim.error_output();
}

TEST(SimPty, ResetOnOpenSendsStart) {
  TempDir dir;
  const auto link = dir.path() / "printer";
  SimProcess sim({"--link", link.string(), "--reset-on-open"}, dir.path());
  sim.stdout_line(0);
  for (int session = 0; session < 2; ++session) {
    const int fd = open_port(link);
    ASSERT_GE(fd, 0);
    const auto lines = read_lines_until(fd, [](const auto& l) { return count_prefix(l, "start") > 0; }, 5s);
    EXPECT_EQ(count_prefix(lines, "start"), 1u) << "session " << session;
    close(fd);
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(sim.stop(), 0);
}

TEST(SimPty, ClosedLinkComesBackBehindTheLink) {
  TempDir dir;
  const auto link = dir.path() / "printer";
  const auto log = dir.path() / "executed.log";
  SimProcess sim({"--link", link.string(), "--baud", "0", "--log", log.string(), "--faults", "close-at=3"},
                 dir.path());
  const std::string first_port = sim.stdout_line(0);
  int fd = open_port(link);
  ASSERT_GE(fd, 0);
  bool closed = false;
  for (int n = 1; n <= 3; ++n) ASSERT_TRUE(write_all(fd, format_numbered_line(n, "G92 E" + std::to_string(n)) + "\n"));
  read_lines_until(fd, [](const auto&) { return false; }, 3s, &closed);
  EXPECT_TRUE(closed) << "the port should have gone dead after command 3";
  close(fd);
  const std::string second_port = sim.stdout_line(1);
  EXPECT_NE(second_port, first_port);
  EXPECT_EQ(std::filesystem::read_symlink(link).string(), second_port);
  fd = open_port(link);
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(write_all(fd, format_numbered_line(4, "G92 E4") + "\n"));
  const auto lines = read_lines_until(fd, [](const auto& l) { return has_oks(l, 1); }, 5s);
  EXPECT_EQ(count_prefix(lines, "ok"), 1u);
  close(fd);
  EXPECT_EQ(sim.stop(), 0);
  EXPECT_EQ(read_lines(log), (std::vector<std::string>{"G92 E1", "G92 E2", "G92 E3", "G92 E4"}));
}

TEST(SimPty, LinesCrossTheWireNoFasterThanTheBaudRate) {
  TempDir dir;
  const auto link = dir.path() / "printer";
  SimProcess sim({"--link", link.string(), "--baud", "9600", "--bufsize", "8", "--speed", "1000"}, dir.path());
  sim.stdout_line(0);
  const int fd = open_port(link);
  ASSERT_GE(fd, 0);
  std::string burst;
  for (int n = 1; n <= 8; ++n) burst += format_numbered_line(n, "G92 E" + std::to_string(n)) + "\n";
  const auto start = std::chrono::steady_clock::now();
  ASSERT_TRUE(write_all(fd, burst));
  const auto lines = read_lines_until(fd, [](const auto& l) { return has_oks(l, 8); }, 10s);
  const auto took = std::chrono::steady_clock::now() - start;
  ASSERT_EQ(count_prefix(lines, "ok"), 8u);
  // 960 bytes a second, both ways at once: the burst in, then the last `ok\n` out.
  const double wire_seconds = (burst.size() + 3) / 960.0;
  EXPECT_GE(std::chrono::duration<double>(took).count(), wire_seconds * 0.95);
  close(fd);
  EXPECT_EQ(sim.stop(), 0);
}

}  // namespace
}  // namespace splitprint::test
