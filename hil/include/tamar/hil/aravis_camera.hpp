// The camera driver on Aravis (USB3 Vision / GigE Vision, GenICam), and the stand-in that serves
// our own (rendered or recorded) frames through Aravis's fake camera.
//
// Network rule: enumeration only touches the interfaces named in AravisCameraOptions.interfaces.
// The GigE Vision interface broadcasts discovery on every network interface when asked to list
// devices; opening a camera by its IP address ("aravis:127.0.0.1") does not (checked with strace on
// Aravis 0.8.26: every datagram goes to that address). Tests use the in-process "Fake" interface,
// and the GigE Vision fake camera on loopback only (GigeCameraEmitter, opened by address).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "tamar/hil/render_ahead.hpp"
#include "tamar/hil/sources.hpp"

namespace tamar::hil {

enum class CameraPixelFormat { kMono8, kBayerRG8, kBayerGB8, kBayerGR8, kBayerBG8 };
enum class CameraTrigger { kFreeRunning, kSoftware, kHardware };
/// Which clock a frame's t_ns comes from.
enum class CameraStamp {
  kDeviceFitted,  ///< device timestamp mapped onto host CLOCK_MONOTONIC by a running-minimum offset
  kHost,          ///< host arrival (Aravis system timestamp, mapped realtime -> monotonic)
  kDevice,        ///< device timestamp as is (the fake camera carries simulation time)
};

struct AravisCameraOptions {
  std::string device_id;               ///< Aravis device id ("Fake_1", "PointGrey-1234567", an IP)
  std::vector<std::string> interfaces = {"USB3Vision"};  ///< enabled for enumeration; add "GigEVision" for GigE
  int width_px = 800, height_px = 600, offset_x_px = 0, offset_y_px = 0;  ///< ROI
  CameraPixelFormat pixel_format = CameraPixelFormat::kMono8;
  bool debayer_to_bgr = false;         ///< Bayer: deliver BGR (else the grey demosaic)
  double frame_rate_hz = 15.0;         ///< 0: leave the camera's setting
  double exposure_us = 0.0;            ///< 0: leave the camera's setting (auto or stored)
  CameraTrigger trigger = CameraTrigger::kFreeRunning;
  std::string hardware_trigger_line = "Line0";
  CameraStamp stamp = CameraStamp::kDeviceFitted;
  int n_buffers = 8;
  std::uint64_t frame_id_modulus = 65536;  ///< GigE Vision block ids are 16-bit; 0 = never wraps
  /// GigE Vision: the stream socket's receive buffer (bytes); 0 = 4 payloads, at least 2 MiB. A
  /// camera sends a frame as one burst of packets: a buffer smaller than a frame loses packets
  /// (the kernel caps it at net.core.rmem_max unless Aravis can use a packet socket, as root).
  int gige_socket_buffer_bytes = 0;
  void validate() const;               ///< throws std::invalid_argument naming the field
};

/// Counts gaps in a wrapping frame counter. Ids run 1..modulus-1 on GigE Vision (0 is
/// reserved) and 0..modulus-1 elsewhere; a wrap is a step backwards by more than half the range.
class FrameIdTracker {
 public:
  explicit FrameIdTracker(std::uint64_t modulus = 65536) : modulus_(modulus) {}
  /// Returns the unwrapped id of `raw_id`; adds to gaps()/missing() when frames were skipped.
  std::uint64_t update(std::uint64_t raw_id);
  std::uint64_t gaps() const { return gaps_; }
  std::uint64_t missing() const { return missing_; }
  std::uint64_t wraps() const { return wraps_; }

 private:
  std::uint64_t modulus_;
  bool have_ = false;
  std::uint64_t last_raw_ = 0, unwrapped_ = 0, gaps_ = 0, missing_ = 0, wraps_ = 0;
};

/// `aravis:ID`.
class AravisCameraSource : public CameraSource {
 public:
  /// Opens and configures the camera and starts acquisition. Throws std::runtime_error with
  /// Aravis's message (device not found, feature not writable...).
  explicit AravisCameraSource(const AravisCameraOptions& options);
  ~AravisCameraSource() override;
  AravisCameraSource(const AravisCameraSource&) = delete;
  AravisCameraSource& operator=(const AravisCameraSource&) = delete;

  std::string describe() const override;
  /// A camera that stops delivering gives kTimeout after `timeout_ms` (counted), never a hang.
  ReadStatus next(CameraFrame& out, int timeout_ms) override;
  SourceCounters counters() const override;
  /// Issues one software trigger (CameraTrigger::kSoftware).
  void softwareTrigger();
  /// The fake camera behind an in-process "Fake" device (ArvFakeCamera*), else nullptr.
  void* fakeCamera() const;
  /// Device and host (monotonic) timestamps of the last delivered frame.
  std::uint64_t lastDeviceTimestampNs() const { return last_device_ns_; }
  TimeNs lastHostTimestampNs() const { return last_host_ns_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  AravisCameraOptions options_;
  FrameIdTracker ids_;
  std::uint64_t delivered_ = 0, bad_buffers_ = 0, timeouts_ = 0;
  std::uint64_t stale_stamps_ = 0;  ///< buffers repeating the previous device timestamp (rejected)
  std::uint64_t last_device_ns_ = 0;
  TimeNs last_host_ns_ = 0;
  bool have_offset_ = false;
  TimeNs device_to_host_ns_ = 0;
};

/// Serves our frames through a fake camera's fill-pattern hook: each buffer the camera fills gets
/// the next queued image (pixels copied exactly) and its t_ns as device timestamp. When the
/// queue is empty the callback waits (bounded) for one; stopDelivery() holds the fake camera's
/// stream thread so it stops producing frames (the "camera stops" case). Destroy the feeder
/// before the camera source. A frame pushed with a due time (host CLOCK_MONOTONIC) is held in the
/// callback until then, so it leaves the camera no earlier than it was taken. With
/// `stale_underruns`, an underrun (no frame queued) re-sends the previous device timestamp, which
/// the driver rejects as stale (else it goes out with the fake camera's own stamp).
class FakeCameraFeeder {
 public:
  /// `fake_camera` is an ArvFakeCamera* (AravisCameraSource::fakeCamera()).
  explicit FakeCameraFeeder(void* fake_camera, int wait_for_frame_ms = 2000, bool stale_underruns = false);
  ~FakeCameraFeeder();
  FakeCameraFeeder(const FakeCameraFeeder&) = delete;
  FakeCameraFeeder& operator=(const FakeCameraFeeder&) = delete;
  /// Queues a CV_8UC1 image of the camera's ROI size (t_ns >= 0); `due_ns` > 0: hold it until then.
  void push(const CameraFrame& frame, TimeNs due_ns = 0);
  /// Drops every queued frame; returns how many.
  std::size_t dropQueued();
  void stopDelivery();
  std::uint64_t served() const;
  std::uint64_t underruns() const;  ///< buffers filled while no frame was queued (left unchanged)
  std::uint64_t late() const;       ///< frames with a due time filled more than 5 ms after it
  std::uint64_t fills() const;      ///< fill callbacks entered (served + underruns + one in progress)
  std::size_t queued() const;
  /// Drops queued frames due before `t_ns` (host CLOCK_MONOTONIC); returns how many.
  std::size_t dropDueBefore(TimeNs t_ns);

  /// Called by Aravis's fake stream thread (public for the C callback trampoline).
  void fill(void* arv_buffer);

 private:
  void* camera_;
  int wait_ms_;
  bool stale_underruns_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  struct Queued {
    CameraFrame frame;
    TimeNs due_ns;
  };
  std::deque<Queued> queue_;
  bool detached_ = false;
  bool stopped_ = false;
  std::uint64_t served_ = 0, underruns_ = 0, late_ = 0, fills_ = 0;
  std::uint64_t last_timestamp_ns_ = 0;
};

struct GigeCameraEmitterOptions {
  /// Local interface address (or name) the camera listens on: loopback only by default. GVCP
  /// port 3956 on it must be free (one emitted GigE camera per address).
  std::string interface_address = "127.0.0.1";
  std::string serial_number = "TAMAR-SIM";
  double trigger_poll_hz = 50.0;  ///< how often the fake camera looks at its trigger (it spins < 1 ms per look)
  int lead_ms = 30;               ///< a frame is queued and triggered this long before it is due...
  int first_lead_ms = 150;        ///< ...the first one earlier: the camera polls at 10 Hz until it streams
  int max_late_ms = 1000;         ///< a frame not sent this long after due is dropped (counted)
  void validate() const;          ///< throws std::invalid_argument naming the field
};

/// Our frames served as a GigE Vision camera on the network (Aravis's fake GigE camera: real GVCP
/// control and GVSP stream over UDP). The client must run it in software-trigger mode
/// (TriggerSource "Software", `tamar hil --camera-trigger Software`): the emitter plays the trigger
/// line and triggers each frame shortly before its due time, so the camera sends exactly our
/// frames, each no earlier than due (the fill callback holds it until then) and none in between.
/// A camera thread starved by a loaded machine sends late, never drops; a frame still queued
/// `max_late_ms` after it was due (client not acquiring) is dropped, counted, and a trigger the
/// camera has not taken `max_late_ms` after it was set (client not acquiring) is given up: the
/// emitter finishes on time whether or not anybody reads it.
class GigeCameraEmitter {
 public:
  /// Starts listening; throws std::runtime_error when the address or GVCP port is unusable.
  explicit GigeCameraEmitter(const GigeCameraEmitterOptions& options = {});
  ~GigeCameraEmitter();
  GigeCameraEmitter(const GigeCameraEmitter&) = delete;
  GigeCameraEmitter& operator=(const GigeCameraEmitter&) = delete;

  /// What a client opens: `aravis:` + deviceId() (the camera's IP address).
  std::string deviceId() const;
  /// Serves `frames` (CV_8UC1, due times increasing) from `start_ns` on host CLOCK_MONOTONIC.
  void start(std::vector<PacedFrame> frames, TimeNs start_ns);
  /// Serves the frames a producer puts into `ring` (render ahead), as they come due, with device
  /// timestamp frame.t_ns + `device_offset_ns`; a frame that reaches the ring after its trigger
  /// instant is sent as soon as it can be (late: counted by the producer and in Stats::late).
  /// Ends when the ring has ended (finished and empty).
  void start(std::shared_ptr<FrameRing> ring, TimeNs start_ns, TimeNs device_offset_ns = 0);
  /// True once every frame was triggered and the last one sent (or 2 s passed without it).
  bool finished() const { return finished_.load(); }
  void stop();
  void join();
  struct Stats {
    std::uint64_t triggered = 0;  ///< frames queued and triggered
    std::uint64_t served = 0;     ///< frames the camera sent
    std::uint64_t not_taken = 0;  ///< dropped: still queued max_late_ms after due (client not acquiring)
    std::uint64_t underruns = 0;  ///< camera fills without a frame (client running it free: junk frames sent)
    std::uint64_t late = 0;       ///< sent more than 5 ms after due
    std::uint64_t triggers_abandoned = 0;  ///< triggers the camera never took (client not acquiring)
  };
  Stats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  GigeCameraEmitterOptions options_;
  std::atomic<bool> stop_{false}, finished_{false};
  std::atomic<std::uint64_t> triggered_{0}, not_taken_{0}, abandoned_{0};
};

}  // namespace tamar::hil
