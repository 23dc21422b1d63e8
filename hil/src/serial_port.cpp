#include "tamar/hil/serial_port.hpp"

#include <fcntl.h>
#include <linux/serial.h>
#include <poll.h>
#include <pty.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace tamar::hil {
namespace {

std::string errnoText() { return std::strerror(errno); }

speed_t speedFor(int baud) {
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
    case 2000000: return B2000000;
    case 3000000: return B3000000;
    case 4000000: return B4000000;
    default: return 0;
  }
}

std::int64_t nowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

void SerialOptions::validate() const {
  if (speedFor(baud) == 0) throw std::invalid_argument("SerialOptions.baud: unsupported speed " + std::to_string(baud));
  if (data_bits < 5 || data_bits > 8) throw std::invalid_argument("SerialOptions.data_bits: must be 5..8");
  if (stop_bits != 1 && stop_bits != 2) throw std::invalid_argument("SerialOptions.stop_bits: must be 1 or 2");
  if (parity != 'N' && parity != 'E' && parity != 'O')
    throw std::invalid_argument("SerialOptions.parity: must be N, E or O");
}

std::string describe(const SerialOptions& o) {
  std::string s = std::to_string(o.baud) + " " + std::to_string(o.data_bits) + o.parity + std::to_string(o.stop_bits);
  if (o.rtscts) s += " rtscts";
  return s;
}

void configureTerminal(int fd, const SerialOptions& o, const std::string& what) {
  o.validate();
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) throw std::runtime_error(what + ": tcgetattr: " + errnoText());
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSIZE);
  switch (o.data_bits) {
    case 5: tio.c_cflag |= CS5; break;
    case 6: tio.c_cflag |= CS6; break;
    case 7: tio.c_cflag |= CS7; break;
    default: tio.c_cflag |= CS8; break;
  }
  if (o.stop_bits == 2) tio.c_cflag |= CSTOPB; else tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB);
  tio.c_cflag &= ~static_cast<tcflag_t>(PARENB | PARODD);
  if (o.parity == 'E') tio.c_cflag |= PARENB;
  if (o.parity == 'O') tio.c_cflag |= PARENB | PARODD;
  if (o.rtscts) tio.c_cflag |= CRTSCTS; else tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS);
  tio.c_cc[VMIN] = 0;  // framing comes from the byte stream, never from VMIN
  tio.c_cc[VTIME] = 0;
  const speed_t sp = speedFor(o.baud);
  if (cfsetispeed(&tio, sp) != 0 || cfsetospeed(&tio, sp) != 0)
    throw std::runtime_error(what + ": cfsetspeed " + std::to_string(o.baud) + ": " + errnoText());
  if (tcsetattr(fd, TCSANOW, &tio) != 0) throw std::runtime_error(what + ": tcsetattr: " + errnoText());
  if (o.low_latency) {
    // Best effort: FTDI adapters batch for 16 ms without it; ptys answer ENOTTY.
    serial_struct ss{};
    if (ioctl(fd, TIOCGSERIAL, &ss) == 0) {
      ss.flags |= ASYNC_LOW_LATENCY;
      (void)ioctl(fd, TIOCSSERIAL, &ss);
    }
  }
}

SerialPort::SerialPort(const std::string& path, const SerialOptions& options) : path_(path) {
  options.validate();
  fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
  if (fd_ < 0) throw std::runtime_error("serial port '" + path + "': open: " + errnoText());
  try {
    configureTerminal(fd_, options, "serial port '" + path + "'");
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

SerialPort::SerialPort(SerialPort&& other) noexcept : fd_(other.fd_), path_(std::move(other.path_)) { other.fd_ = -1; }

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    path_ = std::move(other.path_);
    other.fd_ = -1;
  }
  return *this;
}

long readWithTimeout(int fd, std::uint8_t* buf, std::size_t capacity, int timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  const std::int64_t deadline = nowMs() + timeout_ms;
  for (;;) {
    const int left = static_cast<int>(std::max<std::int64_t>(0, deadline - nowMs()));
    const int r = ::poll(&p, 1, left);
    if (r < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("poll: ") + errnoText());
    }
    if (r == 0) return 0;
    const ssize_t n = ::read(fd, buf, capacity);
    if (n > 0) return n;
    if (n == 0) return -1;  // EOF
    if (errno == EAGAIN || errno == EINTR) {
      if (left == 0) return 0;
      continue;
    }
    if (errno == EIO) return -1;  // pty master with no slave, or device gone
    throw std::runtime_error(std::string("read: ") + errnoText());
  }
}

std::size_t writeAllWithTimeout(int fd, const std::uint8_t* data, std::size_t n, int timeout_ms) {
  std::size_t done = 0;
  const std::int64_t deadline = nowMs() + timeout_ms;
  while (done < n) {
    const ssize_t w = ::write(fd, data + done, n - done);  // writes can be partial
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno != EAGAIN && errno != EINTR) throw std::runtime_error(std::string("write: ") + errnoText());
    const std::int64_t left = deadline - nowMs();
    if (left <= 0) break;
    pollfd p{fd, POLLOUT, 0};
    (void)::poll(&p, 1, static_cast<int>(std::min<std::int64_t>(left, 50)));
  }
  return done;
}

std::size_t SerialPort::readSome(std::uint8_t* buf, std::size_t capacity, int timeout_ms) {
  if (fd_ < 0) throw std::runtime_error("serial port '" + path_ + "': not open");
  long n = 0;
  try {
    n = readWithTimeout(fd_, buf, capacity, timeout_ms);
  } catch (const std::exception& e) {
    throw std::runtime_error("serial port '" + path_ + "': " + e.what());
  }
  if (n < 0) throw std::runtime_error("serial port '" + path_ + "': hang-up (device gone or writer closed)");
  return static_cast<std::size_t>(n);
}

std::size_t SerialPort::writeAll(const std::uint8_t* data, std::size_t n, int timeout_ms) {
  if (fd_ < 0) throw std::runtime_error("serial port '" + path_ + "': not open");
  return writeAllWithTimeout(fd_, data, n, timeout_ms);
}

PtyPair::PtyPair(const SerialOptions& options) {
  char name[256] = {0};
  if (openpty(&master_, &slave_, name, nullptr, nullptr) != 0)
    throw std::runtime_error(std::string("openpty: ") + errnoText());
  slave_path_ = name;
  (void)fcntl(master_, F_SETFD, FD_CLOEXEC);
  (void)fcntl(slave_, F_SETFD, FD_CLOEXEC);
  const int fl = fcntl(master_, F_GETFL);
  (void)fcntl(master_, F_SETFL, fl | O_NONBLOCK);
  try {
    configureTerminal(slave_, options, "pty '" + slave_path_ + "'");
    // The master side must pass bytes through untouched too.
    termios tio{};
    if (tcgetattr(master_, &tio) == 0) {
      cfmakeraw(&tio);
      (void)tcsetattr(master_, TCSANOW, &tio);
    }
  } catch (...) {
    ::close(master_);
    ::close(slave_);
    throw;
  }
}

PtyPair::~PtyPair() {
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
}

void PtyPair::releaseSlave() {
  if (slave_ >= 0) ::close(slave_);
  slave_ = -1;
}

}  // namespace tamar::hil
