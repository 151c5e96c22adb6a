#include <splitprint/printer/errors.hpp>
#include <splitprint/printer/transport.hpp>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <libserialport.h>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <mutex>
#include <optional>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

namespace splitprint::printer {
namespace {

std::error_code io_failure() { return make_error_code(Errc::io_error); }
std::error_code lost() { return make_error_code(Errc::link_lost); }

// Reading and writing a file descriptor with poll(): the part all three transports share.
class FdTransport : public Transport {
 public:
  bool is_open() const override { return fd_ >= 0; }

  std::error_code write(std::string_view bytes) override {
    std::lock_guard lock(write_mutex_);
    if (fd_ < 0) return lost();
    while (!bytes.empty()) {
      const ssize_t n = is_socket_ ? ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL)
                                   : ::write(fd_, bytes.data(), bytes.size());
      if (n > 0) {
        bytes.remove_prefix(static_cast<std::size_t>(n));
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        pollfd p{fd_, POLLOUT, 0};
        if (::poll(&p, 1, 1000) < 0 && errno != EINTR) return io_failure();
        if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) return lost();
        continue;
      }
      return (errno == EIO || errno == EPIPE || errno == ECONNRESET) ? lost() : io_failure();
    }
    return {};
  }

  std::error_code read(std::string& out, std::chrono::milliseconds timeout) override {
    if (fd_ < 0) return lost();
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(timeout.count()));
    if (ready < 0) return errno == EINTR ? std::error_code{} : io_failure();
    if (ready == 0) return {};
    char buffer[4096];
    const ssize_t n = ::read(fd_, buffer, sizeof buffer);
    if (n > 0) {
      out.append(buffer, static_cast<std::size_t>(n));
      return {};
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return {};
    return lost();  // EOF, EIO on a pty whose master closed, POLLHUP
  }

 protected:
  int fd_ = -1;
  bool is_socket_ = false;
  std::mutex write_mutex_;
};

std::optional<speed_t> termios_speed(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 921600: return B921600;
    case 1000000: return B1000000;
    default: return std::nullopt;
  }
}

// A device path: a serial port through libserialport, or, when libserialport refuses it (ptys,
// other terminals), the same path configured raw through termios.
class DeviceTransport : public FdTransport {
 public:
  DeviceTransport(std::string path, int baud) : path_(std::move(path)), baud_(baud) {}
  ~DeviceTransport() override { close(); }

  Error open() override {
    close();
    if (open_with_libserialport()) return {};
    return open_with_termios();
  }

  void close() override {
    std::lock_guard lock(write_mutex_);
    if (port_) {
      sp_close(port_);
      sp_free_port(port_);
      port_ = nullptr;
    } else if (fd_ >= 0) {
      ::close(fd_);
    }
    fd_ = -1;
  }

  std::string name() const override { return path_; }

 private:
  bool open_with_libserialport() {
    sp_port* port = nullptr;
    if (sp_get_port_by_name(path_.c_str(), &port) != SP_OK) return false;
    if (sp_open(port, SP_MODE_READ_WRITE) != SP_OK) {
      sp_free_port(port);
      return false;
    }
    int fd = -1;
    const bool configured = sp_set_baudrate(port, baud_) == SP_OK && sp_set_bits(port, 8) == SP_OK &&
                            sp_set_parity(port, SP_PARITY_NONE) == SP_OK &&
                            sp_set_stopbits(port, 1) == SP_OK &&
                            sp_set_flowcontrol(port, SP_FLOWCONTROL_NONE) == SP_OK &&
                            sp_get_port_handle(port, &fd) == SP_OK;
    if (!configured) {
      sp_close(port);
      sp_free_port(port);
      return false;
    }
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
    port_ = port;
    fd_ = fd;
    return true;
  }

  Error failed(const std::string& reason) const {
    return make_error(Errc::open_failed, "cannot open " + path_ + ": " + reason);
  }

  Error open_with_termios() {
    const int fd = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return failed(std::strerror(errno));
    termios tio{};
    if (!::isatty(fd) || ::tcgetattr(fd, &tio) != 0) {
      ::close(fd);
      return failed("not a serial port or terminal");
    }
    ::cfmakeraw(&tio);
    tio.c_cflag |= CLOCAL | CREAD;
    if (const auto speed = termios_speed(baud_)) {
      ::cfsetispeed(&tio, *speed);
      ::cfsetospeed(&tio, *speed);
    }
    tio.c_cc[VMIN] = 0;
    tio.c_cc[VTIME] = 0;
    if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
      const std::string reason = std::strerror(errno);
      ::close(fd);
      return failed(reason);
    }
    fd_ = fd;
    return {};
  }

  std::string path_;
  int baud_;
  sp_port* port_ = nullptr;
};

// `tcp://host:port`, e.g. ser2net or ESP3D. Boost.Asio resolves and connects (with a timeout);
// the connected socket is then read with poll() like the other transports.
class TcpTransport : public FdTransport {
 public:
  TcpTransport(std::string host, std::string port) : host_(std::move(host)), port_(std::move(port)) {}
  ~TcpTransport() override { close(); }

  Error open() override {
    close();
    namespace ip = boost::asio::ip;
    boost::asio::io_context io;
    ip::tcp::resolver resolver(io);
    boost::system::error_code ec;
    const auto endpoints = resolver.resolve(host_, port_, ec);
    if (ec) return failed("cannot resolve " + host_ + ": " + ec.message());
    auto socket = std::make_unique<ip::tcp::socket>(io);
    boost::system::error_code connect_ec = boost::asio::error::timed_out;
    boost::asio::async_connect(*socket, endpoints,
                               [&](const boost::system::error_code& e, const ip::tcp::endpoint&) { connect_ec = e; });
    io.run_for(std::chrono::seconds(5));
    if (connect_ec) return failed(connect_ec.message());
    socket->set_option(ip::tcp::no_delay(true), ec);
    const int fd = ::dup(socket->native_handle());
    if (fd < 0) return failed(std::strerror(errno));
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
    std::lock_guard lock(write_mutex_);
    fd_ = fd;
    is_socket_ = true;
    return {};
  }

  void close() override {
    std::lock_guard lock(write_mutex_);
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

  std::string name() const override { return "tcp://" + host_ + ":" + port_; }

 private:
  Error failed(const std::string& reason) const {
    return make_error(Errc::open_failed, "cannot connect to " + name() + ": " + reason);
  }

  std::string host_, port_;
};

}  // namespace

Result<std::unique_ptr<Transport>> make_transport(const std::string& address, int baud) {
  const std::string_view tcp_prefix = "tcp://";
  if (address.rfind(tcp_prefix, 0) == 0) {
    const std::string rest = address.substr(tcp_prefix.size());
    const auto colon = rest.rfind(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == rest.size())
      return make_error(Errc::open_failed, "\"" + address + "\" is not a tcp://host:port address");
    return std::unique_ptr<Transport>(std::make_unique<TcpTransport>(rest.substr(0, colon), rest.substr(colon + 1)));
  }
  return std::unique_ptr<Transport>(std::make_unique<DeviceTransport>(address, baud));
}

std::error_code list_serial_ports(std::vector<SerialPortInfo>& out) {
  out.clear();
  sp_port** ports = nullptr;
  if (sp_list_ports(&ports) != SP_OK) return make_error_code(Errc::io_error);
  for (sp_port** p = ports; *p; ++p) {
    SerialPortInfo info;
    info.name = sp_get_port_name(*p);
    if (const char* description = sp_get_port_description(*p)) info.description = description;
    switch (sp_get_port_transport(*p)) {
      case SP_TRANSPORT_USB:
        info.transport = "usb";
        sp_get_port_usb_vid_pid(*p, &info.usb_vendor, &info.usb_product);
        break;
      case SP_TRANSPORT_BLUETOOTH: info.transport = "bluetooth"; break;
      default: info.transport = "native"; break;
    }
    out.push_back(std::move(info));
  }
  sp_free_port_list(ports);
  return {};
}

}  // namespace splitprint::printer
