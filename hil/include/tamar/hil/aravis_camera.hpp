// The camera driver on Aravis (USB3 Vision / GigE Vision, GenICam), and the stand-in that serves
// our own (rendered or recorded) frames through Aravis's fake camera.
//
// Network rule: enumeration only touches the interfaces named in AravisCameraOptions.interfaces.
// The GigE Vision interface broadcasts discovery on every network interface, so it is off unless
// asked for; tests use only the in-process "Fake" interface.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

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
  std::uint64_t last_device_ns_ = 0;
  TimeNs last_host_ns_ = 0;
  bool have_offset_ = false;
  TimeNs device_to_host_ns_ = 0;
};

/// Serves our frames through a fake camera's fill-pattern hook: each buffer the camera fills gets
/// the next queued image (pixels copied exactly) and its t_ns as device timestamp. When the
/// queue is empty the callback waits (bounded) for one; stopDelivery() holds the fake camera's
/// stream thread so it stops producing frames (the "camera stops" case). Destroy the feeder
/// before the camera source.
class FakeCameraFeeder {
 public:
  /// `fake_camera` is an ArvFakeCamera* (AravisCameraSource::fakeCamera()).
  explicit FakeCameraFeeder(void* fake_camera, int wait_for_frame_ms = 2000);
  ~FakeCameraFeeder();
  FakeCameraFeeder(const FakeCameraFeeder&) = delete;
  FakeCameraFeeder& operator=(const FakeCameraFeeder&) = delete;
  /// Queues a CV_8UC1 image of the camera's ROI size (t_ns >= 0).
  void push(const CameraFrame& frame);
  void stopDelivery();
  std::uint64_t served() const;
  std::uint64_t underruns() const;  ///< buffers filled while no frame was queued (left unchanged)

  /// Called by Aravis's fake stream thread (public for the C callback trampoline).
  void fill(void* arv_buffer);

 private:
  void* camera_;
  int wait_ms_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  std::deque<CameraFrame> queue_;
  bool detached_ = false;
  bool stopped_ = false;
  std::uint64_t served_ = 0, underruns_ = 0;
};

}  // namespace tamar::hil
