#include <splitprint/printer/sim_pty.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

namespace splitprint::printer {
namespace {

using namespace std::chrono_literals;

// How often to look for a host while none has the port open (a pty master reports POLLHUP
// continuously then, so poll() cannot wait for the open).
constexpr SimTime kHostLookInterval = 10ms;
// The longest the loop sleeps, so that a stop request is seen promptly.
constexpr SimTime kMaxSleep = 50ms;

std::error_code last_error() { return {errno, std::generic_category()}; }

Error pty_error(const std::string& what) {
  return Error{last_error(), what + ": " + last_error().message()};
}

// A raw 8N1 line with no echo and no line editing, as a host sets its serial port; set before any
// host opens it, so that nothing the firmware writes is echoed back to it meanwhile.
std::error_code make_raw(int fd) {
  termios t{};
  if (tcgetattr(fd, &t) != 0) return last_error();
  cfmakeraw(&t);
  cfsetispeed(&t, B115200);
  cfsetospeed(&t, B115200);
  if (tcsetattr(fd, TCSANOW, &t) != 0) return last_error();
  return {};
}

struct NewPty {
  int master = -1;
  std::string path;
};

Result<NewPty> open_pty() {
  int master = -1;
  int slave = -1;
  char name[256] = {};
  if (openpty(&master, &slave, name, nullptr, nullptr) != 0) return pty_error("cannot open a pseudo-terminal");
  const std::error_code raw = make_raw(slave);
  close(slave);
  if (raw) {
    close(master);
    return Error{raw, "cannot set the pseudo-terminal to raw mode: " + raw.message()};
  }
  const int flags = fcntl(master, F_GETFL);
  if (flags < 0 || fcntl(master, F_SETFL, flags | O_NONBLOCK) != 0 || fcntl(master, F_SETFD, FD_CLOEXEC) != 0) {
    const Error e = pty_error("cannot configure the pseudo-terminal");
    close(master);
    return e;
  }
  return NewPty{master, name};
}

timespec to_timespec(SimTime d) {
  const auto ns = std::max<std::int64_t>(0, d.count());
  return timespec{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
}

}  // namespace

Result<SimPty> SimPty::open(std::optional<std::filesystem::path> link) {
  auto created = open_pty();
  if (!created) return created.error();
  SimPty pty;
  pty.master_ = created->master;
  pty.path_ = created->path;
  if (link) {
    std::error_code ec;
    const auto status = std::filesystem::symlink_status(*link, ec);
    if (!ec && std::filesystem::exists(status) && !std::filesystem::is_symlink(status))
      return Error{std::make_error_code(std::errc::file_exists),
                   "--link " + link->string() + " exists and is not a symlink; refusing to replace it"};
    pty.link_ = std::move(link);
    if (const auto e = pty.point_link()) {
      pty.link_.reset();  // not ours: leave whatever is there alone
      return Error{e, "cannot make the symlink: " + e.message()};
    }
  }
  return pty;
}

SimPty::SimPty(SimPty&& other) noexcept
    : master_(std::exchange(other.master_, -1)), path_(std::move(other.path_)), link_(std::move(other.link_)) {
  other.link_.reset();
}

SimPty& SimPty::operator=(SimPty&& other) noexcept {
  if (this != &other) {
    close_all();
    master_ = std::exchange(other.master_, -1);
    path_ = std::move(other.path_);
    link_ = std::move(other.link_);
    other.link_.reset();
  }
  return *this;
}

SimPty::~SimPty() { close_all(); }

void SimPty::close_all() {
  if (link_) {
    std::error_code ec;
    if (std::filesystem::read_symlink(*link_, ec) == path_ && !ec) std::filesystem::remove(*link_, ec);
    link_.reset();
  }
  if (master_ >= 0) close(master_);
  master_ = -1;
}

std::error_code SimPty::point_link() const {
  // A new symlink renamed over the old one: a host opening the link never finds it missing.
  const std::filesystem::path temporary = link_->string() + ".tmp" + std::to_string(getpid());
  std::error_code ec;
  std::filesystem::remove(temporary, ec);
  std::filesystem::create_symlink(path_, temporary, ec);
  if (ec) return ec;
  std::filesystem::rename(temporary, *link_, ec);
  if (ec) std::filesystem::remove(temporary, ec);
  return ec;
}

std::error_code SimPty::renew() {
  auto created = open_pty();
  if (!created) return created.error().code;
  const int old_master = std::exchange(master_, created->master);
  path_ = created->path;
  std::error_code ec;
  if (link_) ec = point_link();
  close(old_master);  // the old slave now reads end-of-file / EIO, as an unplugged adapter does
  return ec;
}

void SimPty::discard_unread_output() const {
  // The unread bytes sit in the slave's input queue, which only a slave descriptor can flush.
  const int slave = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (slave < 0) return;
  tcflush(slave, TCIFLUSH);
  close(slave);
}

std::error_code serve_sim(SimPrinter& printer, SimPty& pty, const volatile std::sig_atomic_t& stop,
                          const SimServeOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto now = [&] { return std::chrono::duration_cast<SimTime>(Clock::now() - start); };

  bool connected = false;
  std::string pending;  // firmware output the pty did not take yet
  printer.host_disconnected();

  auto drop_host = [&] {
    connected = false;
    pending.clear();
    printer.host_disconnected();
    pty.discard_unread_output();
  };

  char buffer[4096];
  while (stop == 0) {
    const SimTime t = now();
    printer.advance(t);
    if (auto executed = printer.take_executed(); !executed.empty() && options.on_executed)
      options.on_executed(executed);
    if (printer.take_close_request()) {
      if (const auto e = pty.renew()) return e;
      connected = false;
      pending.clear();
      if (options.on_renewed) options.on_renewed(pty.path());
    }
    pending += printer.take_output(t);
    if (!connected) pending.clear();
    while (!pending.empty()) {
      const ssize_t n = write(pty.master(), pending.data(), pending.size());
      if (n > 0) {
        pending.erase(0, static_cast<std::size_t>(n));
      } else if (n < 0 && errno == EINTR) {
        continue;
      } else {
        break;  // EAGAIN: the host is not reading; EIO: it left, seen below
      }
    }

    const SimTime wake = std::min(printer.next_event(), printer.next_output());
    SimTime sleep = std::clamp(wake - now(), SimTime{0}, kMaxSleep);
    if (!connected) sleep = std::min(sleep, kHostLookInterval);
    pollfd fd{pty.master(), static_cast<short>(POLLIN | (pending.empty() ? 0 : POLLOUT)), 0};
    if (!connected) {
      const timespec pause = to_timespec(sleep);
      nanosleep(&pause, nullptr);
      fd.events = POLLIN;
      if (poll(&fd, 1, 0) < 0 || (fd.revents & POLLHUP) != 0) continue;
      connected = true;
      printer.host_connected(now());
      if (options.reset_on_open) printer.reboot(now());
      continue;
    }
    const timespec timeout = to_timespec(sleep);
    const int ready = ppoll(&fd, 1, &timeout, nullptr);
    if (ready < 0) {
      if (errno == EINTR) continue;
      return last_error();
    }
    if ((fd.revents & POLLIN) != 0) {
      const ssize_t n = read(pty.master(), buffer, sizeof buffer);
      if (n > 0) {
        printer.receive(std::string_view(buffer, static_cast<std::size_t>(n)), now());
      } else if (n < 0 && errno != EAGAIN && errno != EINTR) {
        drop_host();
        continue;
      }
    }
    if ((fd.revents & (POLLHUP | POLLERR)) != 0 && (fd.revents & POLLIN) == 0) drop_host();
  }
  return {};
}

}  // namespace splitprint::printer
