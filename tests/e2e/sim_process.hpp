#pragma once
// Runs `splitprint sim` as a child process for end-to-end tests, and opens its port the way a host
// opens a serial port (termios, raw).

#include "paths.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <poll.h>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <termios.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace splitprint::test {

inline std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::vector<std::string> read_lines(const std::filesystem::path& file) {
  std::vector<std::string> lines;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

class SimProcess {
 public:
  // Starts `splitprint sim <args>` with stdout and stderr in files of `dir`.
  SimProcess(const std::vector<std::string>& args, const std::filesystem::path& dir)
      : stdout_(dir / "sim-stdout.txt"), stderr_(dir / "sim-stderr.txt") {
    const std::string cli = cli_path().string();
    std::vector<std::string> argv_strings{cli, "sim"};
    argv_strings.insert(argv_strings.end(), args.begin(), args.end());
    pid_ = fork();
    if (pid_ == 0) {
      const int out = ::open(stdout_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = ::open(stderr_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(out, STDOUT_FILENO);
      dup2(err, STDERR_FILENO);
      std::vector<char*> argv;
      for (auto& s : argv_strings) argv.push_back(s.data());
      argv.push_back(nullptr);
      execv(cli.c_str(), argv.data());
      _exit(127);
    }
  }
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;
  ~SimProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }

  // The n-th line of the simulator's stdout (0: the port path), waiting up to `timeout` for it.
  std::string stdout_line(std::size_t n, std::chrono::milliseconds timeout = std::chrono::milliseconds(10000)) const {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      const std::string text = read_text(stdout_);
      std::istringstream in(text);
      std::string line;
      for (std::size_t i = 0; std::getline(in, line); ++i)
        if (i == n && in) return line;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ADD_FAILURE() << "splitprint sim printed no line " << n << "; stderr: " << read_text(stderr_);
    return {};
  }

  // SIGTERM, then the exit status (-1 if it did not exit normally).
  int stop() {
    if (pid_ <= 0) return -1;
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  std::string error_output() const { return read_text(stderr_); }

 private:
  std::filesystem::path stdout_;
  std::filesystem::path stderr_;
  pid_t pid_ = -1;
};

// Opens a port as a host does: read/write, no controlling terminal, raw 8N1 at 115200.
inline int open_port(const std::filesystem::path& port) {
  const int fd = ::open(port.c_str(), O_RDWR | O_NOCTTY);
  if (fd < 0) return fd;
  termios t{};
  tcgetattr(fd, &t);
  cfmakeraw(&t);
  cfsetispeed(&t, B115200);
  cfsetospeed(&t, B115200);
  tcsetattr(fd, TCSANOW, &t);
  return fd;
}

inline bool write_all(int fd, const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = write(fd, bytes.data() + done, bytes.size() - done);
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

// Reads lines from the port until `done(lines)` or the timeout; returns every line read. Stops
// early when the port reports end of file or an error (a closed link).
template <class Done>
std::vector<std::string> read_lines_until(int fd, Done done, std::chrono::milliseconds timeout,
                                          bool* closed = nullptr) {
  std::vector<std::string> lines;
  std::string partial;
  const auto end = std::chrono::steady_clock::now() + timeout;
  if (closed != nullptr) *closed = false;
  while (!done(lines) && std::chrono::steady_clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 10) <= 0) continue;
    char buffer[1024];
    const ssize_t n = read(fd, buffer, sizeof buffer);
    if (n <= 0) {
      if (closed != nullptr) *closed = true;
      break;
    }
    partial.append(buffer, static_cast<std::size_t>(n));
    for (std::size_t eol; (eol = partial.find('\n')) != std::string::npos;) {
      lines.push_back(partial.substr(0, eol));
      partial.erase(0, eol + 1);
    }
  }
  return lines;
}

inline std::size_t count_prefix(const std::vector<std::string>& lines, const std::string& prefix) {
  std::size_t n = 0;
  for (const auto& l : lines) n += l.rfind(prefix, 0) == 0;
  return n;
}

}  // namespace splitprint::test
