// End to end over real ptys: `splitprint print` streams cuts of the shared PrusaSlicer G-code to
// `splitprint sim` under each fault type and a mix, with plain `ok` and with ADVANCED_OK; the
// simulator's --log of executed commands must equal the file's commands exactly (the link's own
// M115/M110/M105 taken out). Also over TCP through a ser2net-like bridge, with a dropped connection.
// The wire runs at 250000 baud (a common Marlin rate) and physical time 1000 times faster, so that
// each run takes one to three seconds.

#include "paths.hpp"

#include <splitprint/printer/job.hpp>

#include <gtest/gtest.h>

#include "sim_process.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <thread>

namespace sp = splitprint::printer;
namespace fs = std::filesystem;
using splitprint::test::cli_path;
using splitprint::test::read_lines;
using splitprint::test::run_command;
using splitprint::test::shared_path;
using splitprint::test::TempDir;

namespace {

// The first `lines` lines of a shared G-code file, written into `dir`.
fs::path cut_of(const std::string& name, std::size_t lines, const fs::path& dir) {
  std::ifstream in(shared_path("gcode/" + name));
  const fs::path out_path = dir / ("cut-" + name);
  std::ofstream out(out_path);
  std::string line;
  for (std::size_t i = 0; i < lines && std::getline(in, line); ++i) out << line << '\n';
  return out_path;
}

// A `splitprint sim` child process (arguments split at blanks), stopped when the object dies.
class Simulator {
 public:
  Simulator(const fs::path& dir, const std::string& arguments)
      : link_(dir / "printer"), log_(dir / "sim.log"), process_(sim_arguments(arguments), dir) {
    process_.stdout_line(0);  // the pty path: the simulator is ready
  }
  void stop() { process_.stop(); }
  const fs::path& link() const { return link_; }
  std::vector<std::string> executed() const { return read_lines(log_); }

 private:
  std::vector<std::string> sim_arguments(const std::string& arguments) const {
    std::vector<std::string> args{"--link", link_.string(), "--log", log_.string()};
    std::istringstream words(arguments);
    for (std::string word; words >> word;) args.push_back(word);
    return args;
  }

  fs::path link_, log_;
  splitprint::test::SimProcess process_;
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

// Streams the first `lines` lines of `file` (all when 0) to a simulator started with
// `sim_arguments`; `port` replaces the simulator's link path as the print's --port when given.
Outcome stream(const std::string& file, std::size_t lines, const std::string& sim_arguments,
               const std::string& print_arguments = "--buffer 4 --timeout 0.5",
               const std::function<std::string(const fs::path& link)>& port = {}) {
  TempDir dir;
  const fs::path gcode = lines ? cut_of(file, lines, dir.path()) : shared_path("gcode/" + file);
  const auto expected = sp::read_gcode_file(gcode);
  EXPECT_TRUE(expected.ok());
  Simulator sim(dir.path(), sim_arguments);
  Outcome o;
  const std::string address = port ? port(sim.link()) : sim.link().string();
  o.exit_code = run_command(cli_path().string() + " print " + gcode.string() + " --port " + address + " --quiet " +
                                print_arguments,
                            &o.output);
  sim.stop();
  o.executed = job_commands(sim.executed());
  if (expected.ok()) o.expected = expected->commands;
  return o;
}

constexpr const char* fast_sim = "--baud 250000 --speed 1000";
constexpr std::size_t cut_lines = 700;  // about 600 commands

// A ser2net-like bridge: listens on a loopback TCP port and relays bytes between one client at a
// time and the simulator's pty (kept open throughout, as ser2net keeps the serial port). With
// `drop_after` > 0 it closes the first client once that many bytes came from it: a lost network
// link, after which the host must connect again.
class TcpBridge {
 public:
  TcpBridge(const fs::path& pty, std::size_t drop_after) : drop_after_(drop_after) {
    listener_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof address;
    if (::bind(listener_, reinterpret_cast<sockaddr*>(&address), length) != 0 || ::listen(listener_, 2) != 0 ||
        ::getsockname(listener_, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
      ADD_FAILURE() << "cannot listen on a loopback port";
      return;
    }
    port_ = ntohs(address.sin_port);
    pty_ = splitprint::test::open_port(pty);
    EXPECT_GE(pty_, 0) << pty;
    relay_ = std::thread([this] { run(); });
  }
  ~TcpBridge() {
    stop_ = true;
    if (relay_.joinable()) relay_.join();
    if (pty_ >= 0) ::close(pty_);
    if (listener_ >= 0) ::close(listener_);
  }
  std::string address() const { return "tcp://127.0.0.1:" + std::to_string(port_); }
  int connections() const { return connections_; }

 private:
  void run() {
    int client = -1;
    std::size_t from_client = 0;
    while (!stop_) {
      std::vector<pollfd> fds{{listener_, POLLIN, 0}, {pty_, POLLIN, 0}};
      if (client >= 0) fds.push_back({client, POLLIN, 0});
      if (::poll(fds.data(), fds.size(), 20) <= 0) continue;
      if ((fds[0].revents & POLLIN) != 0) {
        if (client >= 0) ::close(client);
        client = ::accept(listener_, nullptr, nullptr);
        ++connections_;
        continue;
      }
      char buffer[512];
      if ((fds[1].revents & POLLIN) != 0) {
        const ssize_t n = ::read(pty_, buffer, sizeof buffer);
        if (n > 0 && client >= 0) splitprint::test::write_all(client, std::string(buffer, static_cast<std::size_t>(n)));
      }
      if (client >= 0 && (fds[2].revents & (POLLIN | POLLHUP)) != 0) {
        const ssize_t n = ::read(client, buffer, sizeof buffer);
        if (n <= 0) {
          ::close(client);
          client = -1;
          continue;
        }
        splitprint::test::write_all(pty_, std::string(buffer, static_cast<std::size_t>(n)));
        from_client += static_cast<std::size_t>(n);
        if (drop_after_ > 0 && connections_ == 1 && from_client >= drop_after_) {
          ::close(client);
          client = -1;
        }
      }
    }
    if (client >= 0) ::close(client);
  }

  std::size_t drop_after_;
  int listener_ = -1;
  int pty_ = -1;
  int port_ = 0;
  std::atomic<int> connections_{0};
  std::atomic<bool> stop_{false};
  std::thread relay_;
};

}  // namespace

TEST(StreamE2e, CleanLinkPlainOk) {
  const auto o = stream("fandisk-40mm.gcode", cut_lines, fast_sim);
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("4 in flight"), std::string::npos) << o.output;
  EXPECT_EQ(o.executed, o.expected);
}

TEST(StreamE2e, CleanLinkAdvancedOk) {
  const auto o = stream("homer-60mm-support.gcode", cut_lines, std::string(fast_sim) + " --advanced-ok", "--timeout 0.5");
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("4 in flight (ADVANCED_OK)"), std::string::npos) << o.output;
  EXPECT_EQ(o.executed, o.expected);
}

TEST(StreamE2e, NoBufferInformationKeepsOneLineInFlight) {
  const auto o = stream("fandisk-40mm.gcode", 300, fast_sim, "--timeout 0.5");
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("1 in flight"), std::string::npos) << o.output;
  EXPECT_EQ(o.executed, o.expected);
}

struct FaultCase {
  const char* faults;
  bool advanced_ok;
};

std::string case_name(const ::testing::TestParamInfo<FaultCase>& info) {
  std::string name;
  for (const char* c = info.param.faults; *c; ++c) name += std::isalnum(static_cast<unsigned char>(*c)) ? *c : '_';
  return name + (info.param.advanced_ok ? "_advanced_ok" : "_plain_ok");
}

class StreamUnderFault : public ::testing::TestWithParam<FaultCase> {};

TEST_P(StreamUnderFault, ExecutesEveryCommandOnceInOrder) {
  const FaultCase& c = GetParam();
  const std::string timeout = std::string(c.faults).rfind("busy", 0) == 0 ? " --timeout 2.2" : " --timeout 0.5";
  const auto o = stream("fandisk-40mm.gcode", cut_lines,
                        std::string(fast_sim) + (c.advanced_ok ? " --advanced-ok" : "") + " --seed 7 --faults " + c.faults,
                        (c.advanced_ok ? "" : "--buffer 4") + timeout);
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_EQ(o.executed, o.expected);
}

// One focused run per fault kind, and a mix of all of them. Faults that touch what the `ok`s mean
// run with plain `ok` and with ADVANCED_OK; the others do not depend on it.
std::vector<FaultCase> fault_cases() {
  std::vector<FaultCase> cases;
  for (const char* faults : {"corrupt=0.03", "drop-ok=0.01", "dup-ok=0.02", "spurious-resend=0.01",
                             "corrupt=0.02,drop-ok=0.005,dup-ok=0.005,spurious-resend=0.005,busy=0.001:0.5,"
                             "slow=0.002:0.3,close-at=450"})
    for (const bool advanced : {false, true}) cases.push_back({faults, advanced});
  // busy: one stall longer than Marlin's 2 s keepalive, so `busy:` lines must extend the timeout.
  for (const char* faults : {"busy=0.002:2.2", "slow=0.005:0.3", "wait=0.2", "close-at=300", "hang-at=400:1.2"})
    cases.push_back({faults, false});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Faults, StreamUnderFault, ::testing::ValuesIn(fault_cases()), case_name);

TEST(StreamE2e, LostLinkReconnectsWithoutLosingThePosition) {
  // The pty goes away after the 300th command and a new one takes over the link path.
  const auto o = stream("fandisk-40mm.gcode", cut_lines, std::string(fast_sim) + " --faults close-at=300");
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("1 reconnects"), std::string::npos) << o.output;
  EXPECT_EQ(o.executed, o.expected);
}

TEST(StreamE2e, TcpThroughASerialBridge) {
  std::unique_ptr<TcpBridge> bridge;
  const auto o = stream("fandisk-40mm.gcode", cut_lines, std::string(fast_sim) + " --advanced-ok", "--timeout 0.5",
                        [&](const fs::path& link) {
                          bridge = std::make_unique<TcpBridge>(link, 0);
                          return bridge->address();
                        });
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_EQ(bridge->connections(), 1);
  EXPECT_EQ(o.executed, o.expected);
  bridge.reset();
}

TEST(StreamE2e, DroppedTcpConnectionReconnectsWithoutLosingThePosition) {
  std::unique_ptr<TcpBridge> bridge;
  const auto o = stream("fandisk-40mm.gcode", cut_lines, fast_sim, "--buffer 4 --timeout 0.5",
                        [&](const fs::path& link) {
                          bridge = std::make_unique<TcpBridge>(link, 8000);  // about a third of the job
                          return bridge->address();
                        });
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_EQ(bridge->connections(), 2);
  EXPECT_NE(o.output.find("1 reconnects"), std::string::npos) << o.output;
  EXPECT_EQ(o.executed, o.expected);
  bridge.reset();
}

TEST(StreamE2e, ResetMidJobFailsAndStopsStreaming) {
  const auto o = stream("fandisk-40mm.gcode", cut_lines, std::string(fast_sim) + " --faults reset-at=400");
  EXPECT_NE(o.exit_code, 0);
  EXPECT_NE(o.output.find("restarted"), std::string::npos) << o.output;
  // What ran before the reset is a prefix of the job; nothing was streamed after it (the reset
  // loses what was buffered, so fewer than 400 job commands may have run).
  ASSERT_LE(o.executed.size(), o.expected.size());
  EXPECT_LE(o.executed.size(), 400u);
  EXPECT_TRUE(std::equal(o.executed.begin(), o.executed.end(), o.expected.begin()));
}

TEST(StreamE2e, ThermalRunawayFailsTheJob) {
  const auto o = stream("fandisk-40mm.gcode", cut_lines, std::string(fast_sim) + " --faults runaway-at=300");
  EXPECT_NE(o.exit_code, 0);
  EXPECT_NE(o.output.find("halted"), std::string::npos) << o.output;
}

TEST(StreamE2e, HostActionCancel) {
  const auto o = stream("fandisk-40mm.gcode", cut_lines, std::string(fast_sim) + " --faults action-at=400:cancel");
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
