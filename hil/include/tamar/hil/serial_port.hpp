// The serial port layer: a termios port configured raw (default 460800 baud, 8 data bits, no
// parity, 2 stop bits — the SiIMU02's line), reads bounded by poll() timeouts, writes that
// survive partial writes and EAGAIN, and a pseudo-terminal pair (openpty) that stands in for a
// port in tests and emitters. Framing never comes from VMIN: reads return whatever arrived.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace tamar::hil {

struct SerialOptions {
  int baud = 460800;          ///< one of the termios speeds (9600 ... 4000000)
  int data_bits = 8;          ///< 5..8
  int stop_bits = 2;          ///< 1 or 2 (SiIMU02: 2)
  char parity = 'N';          ///< 'N', 'E' or 'O'
  bool rtscts = false;        ///< hardware flow control (RTS/CTS)
  bool low_latency = true;    ///< ask the driver for ASYNC_LOW_LATENCY (FTDI: else 16 ms batches); best effort
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// "460800 8N2 rtscts" style summary.
std::string describe(const SerialOptions& o);

/// Applies `o` to an open terminal fd (cfmakeraw, CLOCAL|CREAD, VMIN=0 VTIME=0). Throws
/// std::runtime_error naming `what` and the failing call.
void configureTerminal(int fd, const SerialOptions& o, const std::string& what);

/// An open serial port (or pty slave). Move-only; closes on destruction.
class SerialPort {
 public:
  SerialPort() = default;
  /// Opens `path` (O_RDWR|O_NOCTTY|O_CLOEXEC|O_NONBLOCK) and configures it. Throws
  /// std::runtime_error naming the path and the reason.
  SerialPort(const std::string& path, const SerialOptions& options);
  ~SerialPort();
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  bool isOpen() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  const std::string& path() const { return path_; }

  /// Reads what is available, waiting at most `timeout_ms` for the first byte. Returns the number
  /// of bytes read (0 on timeout). Throws std::runtime_error on an I/O error or hang-up.
  std::size_t readSome(std::uint8_t* buf, std::size_t capacity, int timeout_ms);
  /// Writes all `n` bytes, waiting at most `timeout_ms` in total for the port to accept them.
  /// Returns the bytes written (< n only on timeout).
  std::size_t writeAll(const std::uint8_t* data, std::size_t n, int timeout_ms);

 private:
  int fd_ = -1;
  std::string path_;
};

/// Reads whatever is available on any fd within `timeout_ms` (0 on timeout); -1 on EOF/hang-up.
long readWithTimeout(int fd, std::uint8_t* buf, std::size_t capacity, int timeout_ms);
/// Writes all bytes to any non-blocking fd within `timeout_ms`; returns bytes written.
std::size_t writeAllWithTimeout(int fd, const std::uint8_t* data, std::size_t n, int timeout_ms);

/// A pseudo-terminal pair: the emitter holds the master, the driver opens slavePath(). The slave
/// is kept open by the pair too (so writes before the driver opens do not fail with EIO).
class PtyPair {
 public:
  /// Opens the pair and configures the slave side with `options` (ptys accept B460800, CSTOPB and
  /// CRTSCTS but do not pace the data). Throws std::runtime_error on failure.
  explicit PtyPair(const SerialOptions& options = {});
  ~PtyPair();
  PtyPair(const PtyPair&) = delete;
  PtyPair& operator=(const PtyPair&) = delete;

  int masterFd() const { return master_; }
  const std::string& slavePath() const { return slave_path_; }
  /// Closes the pair's own handle on the slave (after the reader opened it).
  void releaseSlave();

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_path_;
};

}  // namespace tamar::hil
