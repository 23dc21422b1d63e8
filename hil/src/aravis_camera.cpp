#include "tamar/hil/aravis_camera.hpp"

#include <arpa/inet.h>
#include <arv.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>

#include <algorithm>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <thread>
#include <ctime>

namespace tamar::hil {

void AravisCameraOptions::validate() const {
  if (device_id.empty()) throw std::invalid_argument("AravisCameraOptions.device_id: empty");
  if (width_px <= 0 || height_px <= 0) throw std::invalid_argument("AravisCameraOptions.width_px/height_px: must be > 0");
  if (offset_x_px < 0 || offset_y_px < 0) throw std::invalid_argument("AravisCameraOptions.offset_x_px/offset_y_px: must be >= 0");
  if (frame_rate_hz < 0.0) throw std::invalid_argument("AravisCameraOptions.frame_rate_hz: must be >= 0");
  if (exposure_us < 0.0) throw std::invalid_argument("AravisCameraOptions.exposure_us: must be >= 0");
  if (n_buffers < 2 || n_buffers > 256) throw std::invalid_argument("AravisCameraOptions.n_buffers: must be in [2, 256]");
  if (interfaces.empty()) throw std::invalid_argument("AravisCameraOptions.interfaces: name at least one");
  if (gige_socket_buffer_bytes < 0) throw std::invalid_argument("AravisCameraOptions.gige_socket_buffer_bytes: must be >= 0");
}

std::uint64_t FrameIdTracker::update(std::uint64_t raw_id) {
  if (!have_) {
    have_ = true;
    last_raw_ = raw_id;
    unwrapped_ = raw_id;
    return unwrapped_;
  }
  std::uint64_t step = 0;
  if (modulus_ == 0 || raw_id > last_raw_) {
    step = raw_id - last_raw_;
  } else {
    // Backwards: a wrap. GigE Vision skips block id 0, so 65535 -> 1 is a step of one.
    ++wraps_;
    const std::uint64_t first = (raw_id == 0) ? 0 : 1;
    step = (modulus_ - last_raw_) + (raw_id - first);
    if (first == 1 && raw_id == 0) step = modulus_ - last_raw_;
  }
  if (step > 1) {
    ++gaps_;
    missing_ += step - 1;
  }
  unwrapped_ += std::max<std::uint64_t>(step, 1);
  last_raw_ = raw_id;
  return unwrapped_;
}

namespace {

ArvPixelFormat arvFormat(CameraPixelFormat f) {
  switch (f) {
    case CameraPixelFormat::kMono8: return ARV_PIXEL_FORMAT_MONO_8;
    case CameraPixelFormat::kBayerRG8: return ARV_PIXEL_FORMAT_BAYER_RG_8;
    case CameraPixelFormat::kBayerGB8: return ARV_PIXEL_FORMAT_BAYER_GB_8;
    case CameraPixelFormat::kBayerGR8: return ARV_PIXEL_FORMAT_BAYER_GR_8;
    case CameraPixelFormat::kBayerBG8: return ARV_PIXEL_FORMAT_BAYER_BG_8;
  }
  return ARV_PIXEL_FORMAT_MONO_8;
}

/// OpenCV's Bayer codes are named after the second row's pattern: GenICam BayerRG = cv BayerBG.
int demosaicCode(ArvPixelFormat f, bool bgr) {
  switch (f) {
    case ARV_PIXEL_FORMAT_BAYER_RG_8: return bgr ? cv::COLOR_BayerBG2BGR : cv::COLOR_BayerBG2GRAY;
    case ARV_PIXEL_FORMAT_BAYER_GB_8: return bgr ? cv::COLOR_BayerGR2BGR : cv::COLOR_BayerGR2GRAY;
    case ARV_PIXEL_FORMAT_BAYER_GR_8: return bgr ? cv::COLOR_BayerGB2BGR : cv::COLOR_BayerGB2GRAY;
    case ARV_PIXEL_FORMAT_BAYER_BG_8: return bgr ? cv::COLOR_BayerRG2BGR : cv::COLOR_BayerRG2GRAY;
    default: return -1;
  }
}

void check(GError*& e, const std::string& what) {
  if (e) {
    const std::string msg = what + ": " + e->message;
    g_clear_error(&e);
    throw std::runtime_error(msg);
  }
}

}  // namespace

struct AravisCameraSource::Impl {
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  ArvFakeCamera* fake = nullptr;
  bool acquiring = false;
  std::size_t payload = 0;
  ~Impl() {
    if (camera && acquiring) arv_camera_stop_acquisition(camera, nullptr);
    if (stream) g_object_unref(stream);
    if (camera) g_object_unref(camera);
  }
};

AravisCameraSource::AravisCameraSource(const AravisCameraOptions& options)
    : impl_(std::make_unique<Impl>()), options_(options), ids_(options.frame_id_modulus) {
  options_.validate();
  // Enable exactly the requested interfaces before anything enumerates.
  for (unsigned i = 0; i < arv_get_n_interfaces(); ++i) {
    const std::string id = arv_get_interface_id(i);
    const bool want = std::find(options_.interfaces.begin(), options_.interfaces.end(), id) != options_.interfaces.end();
    if (!want) arv_disable_interface(id.c_str());
  }
  for (const auto& id : options_.interfaces) arv_enable_interface(id.c_str());
  GError* e = nullptr;
  const std::string who = "camera '" + options_.device_id + "'";
  impl_->camera = arv_camera_new(options_.device_id.c_str(), &e);
  if (!impl_->camera) {
    const std::string msg = e ? e->message : "not found";
    g_clear_error(&e);
    throw std::runtime_error(who + ": cannot open (" + msg + ")");
  }
  ArvDevice* dev = arv_camera_get_device(impl_->camera);
  if (ARV_IS_FAKE_DEVICE(dev)) impl_->fake = arv_fake_device_get_fake_camera(ARV_FAKE_DEVICE(dev));
  arv_camera_set_region(impl_->camera, options_.offset_x_px, options_.offset_y_px, options_.width_px, options_.height_px, &e);
  check(e, who + ": set ROI");
  int x = 0, y = 0, w = 0, h = 0;
  arv_camera_get_region(impl_->camera, &x, &y, &w, &h, &e);
  check(e, who + ": get ROI");
  if (w != options_.width_px || h != options_.height_px)
    throw std::runtime_error(who + ": ROI " + std::to_string(options_.width_px) + "x" + std::to_string(options_.height_px) +
                             " not accepted (camera set " + std::to_string(w) + "x" + std::to_string(h) + ")");
  arv_camera_set_pixel_format(impl_->camera, arvFormat(options_.pixel_format), &e);
  check(e, who + ": set pixel format");
  if (options_.frame_rate_hz > 0) {
    arv_camera_set_frame_rate(impl_->camera, options_.frame_rate_hz, &e);
    check(e, who + ": set frame rate");
  }
  if (options_.exposure_us > 0) {
    arv_camera_set_exposure_time(impl_->camera, options_.exposure_us, &e);
    check(e, who + ": set exposure");
  }
  switch (options_.trigger) {
    case CameraTrigger::kFreeRunning:
      arv_camera_clear_triggers(impl_->camera, &e);
      check(e, who + ": clear triggers");
      break;
    case CameraTrigger::kSoftware:
      arv_camera_set_trigger(impl_->camera, "Software", &e);
      check(e, who + ": software trigger");
      break;
    case CameraTrigger::kHardware:
      arv_camera_set_trigger(impl_->camera, options_.hardware_trigger_line.c_str(), &e);
      check(e, who + ": hardware trigger on " + options_.hardware_trigger_line);
      break;
  }
  impl_->payload = static_cast<std::size_t>(arv_camera_get_payload(impl_->camera, &e));
  check(e, who + ": payload");
  impl_->stream = arv_camera_create_stream(impl_->camera, nullptr, nullptr, &e);
  if (!impl_->stream) {
    const std::string msg = e ? e->message : "unknown";
    g_clear_error(&e);
    throw std::runtime_error(who + ": create stream: " + msg);
  }
  if (ARV_IS_GV_STREAM(impl_->stream)) {
    // A GigE camera sends each frame as one burst: the socket must hold a few whole frames.
    const std::size_t want = options_.gige_socket_buffer_bytes > 0
                                 ? static_cast<std::size_t>(options_.gige_socket_buffer_bytes)
                                 : std::max<std::size_t>(4 * impl_->payload, 2u << 20);
    g_object_set(impl_->stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED, "socket-buffer-size",
                 static_cast<gint>(want), nullptr);
  }
  for (int i = 0; i < options_.n_buffers; ++i) arv_stream_push_buffer(impl_->stream, arv_buffer_new(impl_->payload, nullptr));
  arv_camera_start_acquisition(impl_->camera, &e);
  check(e, who + ": start acquisition");
  impl_->acquiring = true;
}

AravisCameraSource::~AravisCameraSource() = default;

std::string AravisCameraSource::describe() const {
  return "aravis:" + options_.device_id + " (" + std::to_string(options_.width_px) + "x" + std::to_string(options_.height_px) + ")";
}

void* AravisCameraSource::fakeCamera() const { return impl_->fake; }

void AravisCameraSource::softwareTrigger() {
  GError* e = nullptr;
  arv_camera_software_trigger(impl_->camera, &e);
  check(e, "camera '" + options_.device_id + "': software trigger");
}

ReadStatus AravisCameraSource::next(CameraFrame& out, int timeout_ms) {
  const TimeNs deadline = monotonicNowNs() + static_cast<TimeNs>(timeout_ms) * 1'000'000;
  for (;;) {
    const TimeNs left_ns = deadline - monotonicNowNs();
    if (left_ns <= 0) {
      ++timeouts_;
      return ReadStatus::kTimeout;
    }
    ArvBuffer* b = arv_stream_timeout_pop_buffer(impl_->stream, static_cast<guint64>(left_ns / 1000));
    if (!b) {
      ++timeouts_;
      return ReadStatus::kTimeout;
    }
    struct Requeue {
      ArvStream* s;
      ArvBuffer* b;
      ~Requeue() { arv_stream_push_buffer(s, b); }
    } requeue{impl_->stream, b};
    const std::uint64_t raw_id = arv_buffer_get_frame_id(b);
    if (arv_buffer_get_status(b) != ARV_BUFFER_STATUS_SUCCESS) {
      ++bad_buffers_;
      ids_.update(raw_id);
      continue;
    }
    const int w = arv_buffer_get_image_width(b);
    const int h = arv_buffer_get_image_height(b);
    const ArvPixelFormat pf = arv_buffer_get_image_pixel_format(b);
    // The received size can read 0 (fake camera's custom fill): the image is w x h x 1 byte here.
    const std::size_t bytes = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    size_t size = 0;
    const void* data = arv_buffer_get_data(b, &size);
    if (!data || w <= 0 || h <= 0 || bytes > impl_->payload || ARV_PIXEL_FORMAT_BIT_PER_PIXEL(pf) != 8) {
      ++bad_buffers_;
      ids_.update(raw_id);
      continue;
    }
    const cv::Mat raw(h, w, CV_8UC1, const_cast<void*>(data));
    CameraFrame f;
    const int code = demosaicCode(pf, options_.debayer_to_bgr);
    if (code >= 0) cv::cvtColor(raw, f.image, code);
    else f.image = raw.clone();
    f.frame_id = ids_.update(raw_id);
    const std::uint64_t device_ns = arv_buffer_get_timestamp(b);
    if (delivered_ > 0 && device_ns == last_device_ns_) {
      // A device clock never repeats a stamp: this is a re-sent buffer (a fake camera's underrun).
      ++stale_stamps_;
      ++bad_buffers_;
      ids_.update(raw_id);
      continue;
    }
    // Aravis stamps system timestamps on CLOCK_REALTIME; map them onto the monotonic Tamar clock.
    const TimeNs host_ns = static_cast<TimeNs>(arv_buffer_get_system_timestamp(b)) - (realtimeNowNs() - monotonicNowNs());
    switch (options_.stamp) {
      case CameraStamp::kDevice: f.t_ns = static_cast<TimeNs>(device_ns); break;
      case CameraStamp::kHost: f.t_ns = host_ns; break;
      case CameraStamp::kDeviceFitted: {
        // Arrival is never before the exposure: the least (host - device) is the clock offset.
        const TimeNs off = host_ns - static_cast<TimeNs>(device_ns);
        device_to_host_ns_ = have_offset_ ? std::min(device_to_host_ns_, off) : off;
        have_offset_ = true;
        f.t_ns = static_cast<TimeNs>(device_ns) + device_to_host_ns_;
        break;
      }
    }
    GError* e = nullptr;
    const double exposure_us = arv_camera_get_exposure_time(impl_->camera, &e);
    if (e) g_clear_error(&e);
    else f.exposure_s = exposure_us * 1e-6;
    last_device_ns_ = device_ns;
    last_host_ns_ = host_ns;
    ++delivered_;
    out = std::move(f);
    return ReadStatus::kOk;
  }
}

SourceCounters AravisCameraSource::counters() const {
  SourceCounters c;
  c.delivered = delivered_;
  c.corrupt = bad_buffers_;
  c.dropped = ids_.missing();
  c.timeouts = timeouts_;
  c.detail = "frame-id gaps " + std::to_string(ids_.gaps()) + ", wraps " + std::to_string(ids_.wraps());
  if (stale_stamps_ > 0) c.detail += ", stale device stamps " + std::to_string(stale_stamps_);
  if (have_offset_) c.detail += ", device-to-host offset " + std::to_string(device_to_host_ns_) + " ns";
  if (impl_->stream) {
    guint64 completed = 0, failures = 0, underruns = 0;
    arv_stream_get_statistics(impl_->stream, &completed, &failures, &underruns);
    c.detail += ", aravis completed " + std::to_string(completed) + " failures " + std::to_string(failures) +
                " underruns " + std::to_string(underruns);
    if (ARV_IS_GV_STREAM(impl_->stream)) {
      guint64 resent = 0, missing = 0;
      arv_gv_stream_get_statistics(ARV_GV_STREAM(impl_->stream), &resent, &missing);
      c.detail += ", gvsp packets resent " + std::to_string(resent) + " missing " + std::to_string(missing);
    }
  }
  return c;
}

// ---------------------------------------------------------------- fake camera feeder

namespace {
void fillTrampoline(ArvBuffer* buffer, void* self, guint32, guint32, ArvPixelFormat) {
  static_cast<FakeCameraFeeder*>(self)->fill(buffer);
}
}  // namespace

FakeCameraFeeder::FakeCameraFeeder(void* fake_camera, int wait_for_frame_ms, bool stale_underruns)
    : camera_(fake_camera), wait_ms_(wait_for_frame_ms), stale_underruns_(stale_underruns) {
  if (!camera_ || !ARV_IS_FAKE_CAMERA(camera_)) throw std::invalid_argument("FakeCameraFeeder: not an ArvFakeCamera");
  g_object_ref(camera_);
  arv_fake_camera_set_fill_pattern(ARV_FAKE_CAMERA(camera_), fillTrampoline, this);
}

FakeCameraFeeder::~FakeCameraFeeder() {
  {
    std::lock_guard<std::mutex> lk(m_);
    detached_ = true;
  }
  cv_.notify_all();
  // Takes the camera's fill mutex: returns once no callback of ours is running.
  arv_fake_camera_set_fill_pattern(ARV_FAKE_CAMERA(camera_), nullptr, nullptr);
  g_object_unref(camera_);
}

void FakeCameraFeeder::push(const CameraFrame& frame, TimeNs due_ns) {
  if (frame.image.type() != CV_8UC1) throw std::invalid_argument("FakeCameraFeeder::push: image must be CV_8UC1");
  {
    std::lock_guard<std::mutex> lk(m_);
    queue_.push_back({CameraFrame{frame.t_ns, frame.frame_id, frame.exposure_s, frame.image.clone()}, due_ns});
  }
  cv_.notify_all();
}

std::size_t FakeCameraFeeder::dropQueued() {
  std::lock_guard<std::mutex> lk(m_);
  const std::size_t n = queue_.size();
  queue_.clear();
  return n;
}

std::uint64_t FakeCameraFeeder::late() const {
  std::lock_guard<std::mutex> lk(m_);
  return late_;
}

std::uint64_t FakeCameraFeeder::fills() const {
  std::lock_guard<std::mutex> lk(m_);
  return fills_;
}

std::size_t FakeCameraFeeder::queued() const {
  std::lock_guard<std::mutex> lk(m_);
  return queue_.size();
}

std::size_t FakeCameraFeeder::dropDueBefore(TimeNs t_ns) {
  std::lock_guard<std::mutex> lk(m_);
  std::size_t n = 0;
  while (!queue_.empty() && queue_.front().due_ns > 0 && queue_.front().due_ns < t_ns) {
    queue_.pop_front();
    ++n;
  }
  return n;
}

void FakeCameraFeeder::stopDelivery() {
  // The fake stream thread is held inside the fill callback: the camera produces nothing more
  // (as a camera whose cable is pulled) until the feeder is destroyed.
  {
    std::lock_guard<std::mutex> lk(m_);
    stopped_ = true;
  }
  cv_.notify_all();
}

std::uint64_t FakeCameraFeeder::served() const {
  std::lock_guard<std::mutex> lk(m_);
  return served_;
}

std::uint64_t FakeCameraFeeder::underruns() const {
  std::lock_guard<std::mutex> lk(m_);
  return underruns_;
}

void FakeCameraFeeder::fill(void* arv_buffer) {
  auto* b = static_cast<ArvBuffer*>(arv_buffer);
  std::unique_lock<std::mutex> lk(m_);
  ++fills_;
  if (stopped_) {
    // Bounded, so a camera torn down before its feeder still stops within 10 s.
    cv_.wait_for(lk, std::chrono::seconds(10), [this] { return detached_; });
    ++underruns_;
    return;
  }
  cv_.wait_for(lk, std::chrono::milliseconds(wait_ms_), [this] { return detached_ || !queue_.empty(); });
  if (detached_ || queue_.empty()) {
    ++underruns_;
    // The buffer goes out anyway: give it the last timestamp so the driver sees a stale re-send.
    if (stale_underruns_ && served_ > 0) arv_buffer_set_timestamp(b, static_cast<guint64>(last_timestamp_ns_));
    return;
  }
  CameraFrame f = std::move(queue_.front().frame);
  const TimeNs due = queue_.front().due_ns;
  queue_.pop_front();
  if (due > 0) {
    // Not before it is due (bounded: a due time far ahead is a caller's error, not a hang).
    const TimeNs wait_ns = std::min<TimeNs>(due - monotonicNowNs(), kNsPerSecond);
    if (wait_ns > 0) cv_.wait_for(lk, std::chrono::nanoseconds(wait_ns), [this] { return detached_; });
    if (monotonicNowNs() > due + 5'000'000) ++late_;
  }
  const int w = arv_buffer_get_image_width(b);
  const int h = arv_buffer_get_image_height(b);
  size_t size = 0;
  auto* dst = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(b, &size)));
  if (!dst || w != f.image.cols || h != f.image.rows) {
    ++underruns_;
    return;
  }
  for (int r = 0; r < h; ++r) std::memcpy(dst + static_cast<std::size_t>(r) * static_cast<std::size_t>(w), f.image.ptr(r), static_cast<std::size_t>(w));
  arv_buffer_set_timestamp(b, static_cast<guint64>(f.t_ns));
  last_timestamp_ns_ = static_cast<std::uint64_t>(f.t_ns);
  ++served_;
}

// ---------------------------------------------------------------- GigE Vision camera emitter

void GigeCameraEmitterOptions::validate() const {
  if (interface_address.empty()) throw std::invalid_argument("GigeCameraEmitterOptions.interface_address: empty");
  if (serial_number.empty() || serial_number.size() > 15)
    throw std::invalid_argument("GigeCameraEmitterOptions.serial_number: 1 to 15 characters");
  if (!(trigger_poll_hz >= 1.0 && trigger_poll_hz <= 1000.0))
    throw std::invalid_argument("GigeCameraEmitterOptions.trigger_poll_hz: must be in [1, 1000]");
  if (lead_ms < 0 || lead_ms > 1000) throw std::invalid_argument("GigeCameraEmitterOptions.lead_ms: must be in [0, 1000]");
  if (first_lead_ms < lead_ms || first_lead_ms > 1000)
    throw std::invalid_argument("GigeCameraEmitterOptions.first_lead_ms: must be in [lead_ms, 1000]");
}

struct GigeCameraEmitter::Impl {
  ArvGvFakeCamera* gv = nullptr;
  ArvFakeCamera* fake = nullptr;
  std::unique_ptr<FakeCameraFeeder> feeder;
  std::thread thread;
  ~Impl() {
    feeder.reset();  // detaches the fill hook before the camera goes
    if (gv) g_object_unref(gv);
  }
};

GigeCameraEmitter::GigeCameraEmitter(const GigeCameraEmitterOptions& options)
    : impl_(std::make_unique<Impl>()), options_(options) {
  options_.validate();
  {
    // Aravis reports a busy GVCP port only as a warning and runs deaf: check it first.
    const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(3956);
    const bool numeric = ::inet_pton(AF_INET, options_.interface_address.c_str(), &a.sin_addr) == 1;
    const bool busy = fd >= 0 && numeric && ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 && errno == EADDRINUSE;
    if (fd >= 0) ::close(fd);
    if (busy)
      throw std::runtime_error("GigE camera emitter on '" + options_.interface_address +
                               "': GVCP port 3956 is in use (another emitted or fake GigE camera on this address)");
  }
  impl_->gv = arv_gv_fake_camera_new(options_.interface_address.c_str(), options_.serial_number.c_str());
  if (!impl_->gv || !arv_gv_fake_camera_is_running(impl_->gv))
    throw std::runtime_error("GigE camera emitter on '" + options_.interface_address +
                             "': cannot listen (no such local address, or GVCP port 3956 in use by another camera)");
  impl_->fake = arv_gv_fake_camera_get_fake_camera(impl_->gv);
  arv_fake_camera_set_trigger_frequency(impl_->fake, options_.trigger_poll_hz);
  // Short wait: in trigger mode the frame is always queued before its trigger.
  impl_->feeder = std::make_unique<FakeCameraFeeder>(impl_->fake, 5, true);
}

GigeCameraEmitter::~GigeCameraEmitter() {
  stop();
  join();
}

std::string GigeCameraEmitter::deviceId() const { return options_.interface_address; }

void GigeCameraEmitter::start(std::vector<PacedFrame> frames, TimeNs start_ns) {
  for (const auto& f : frames)
    if (f.frame.image.type() != CV_8UC1) throw std::invalid_argument("GigeCameraEmitter::start: frames must be CV_8UC1");
  auto ring = std::make_shared<FrameRing>(std::max<std::size_t>(frames.size(), 1));
  for (auto& f : frames) ring->push(std::move(f));
  ring->finish();
  start(std::move(ring), start_ns);
}

void GigeCameraEmitter::start(std::shared_ptr<FrameRing> ring, TimeNs start_ns, TimeNs device_offset_ns) {
  if (impl_->thread.joinable()) throw std::logic_error("GigeCameraEmitter::start: already running");
  if (!ring) throw std::invalid_argument("GigeCameraEmitter::start: no ring");
  stop_ = false;
  finished_ = false;
  impl_->thread = std::thread([this, ring = std::move(ring), start_ns, device_offset_ns]() {
    FakeCameraFeeder& feeder = *impl_->feeder;
    auto leadNs = [this](std::uint64_t i) {
      return static_cast<TimeNs>(i == 0 ? options_.first_lead_ms : options_.lead_ms) * 1'000'000;
    };
    const TimeNs max_late_ns = static_cast<TimeNs>(options_.max_late_ms) * 1'000'000;
    std::uint64_t next = 0;   // frames taken from the ring
    std::uint64_t armed = 0;  // triggers set; each one makes the camera call fill once
    TimeNs armed_at = 0;      // when the last trigger was set
    for (;;) {
      if (stop_.load()) break;
      const TimeNs now = monotonicNowNs();
      for (auto due = ring->frontDue(); due && now >= start_ns + *due - leadNs(next); due = ring->frontDue()) {
        PacedFrame f;
        if (!ring->pop(f)) break;
        if (f.frame.image.type() != CV_8UC1) {  // the producer's error: counted, never sent
          ++triggered_;
          ++not_taken_;
          continue;
        }
        f.frame.t_ns += device_offset_ns;
        feeder.push(f.frame, start_ns + f.due_ns);
        ++next;
        ++triggered_;
      }
      not_taken_ += feeder.dropDueBefore(now - max_late_ns);
      // One trigger per queued frame, set only when the camera has taken the previous one (the
      // register reads 0 from its acknowledgement, the fill count catches up when its fill runs).
      guint32 pending = 0;
      arv_fake_camera_read_register(impl_->fake, ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE, &pending);
      if (pending == 0 && feeder.fills() >= armed && feeder.queued() > 0) {
        arv_fake_camera_write_register(impl_->fake, ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE, 1);
        armed = feeder.fills() + 1;
        armed_at = now;
      }
      // A trigger nobody took (the client is not acquiring) does not hold the end.
      const bool outstanding = feeder.fills() < armed && now - armed_at <= max_late_ns;
      if (ring->ended() && feeder.queued() == 0 && !outstanding) {
        if (feeder.fills() < armed) ++abandoned_;
        break;
      }
      // Sleep to the next arming instant, at most 2 ms (the camera may take its trigger any time).
      TimeNs wake = now + 2'000'000;
      if (const auto due = ring->frontDue()) wake = std::min(wake, start_ns + *due - leadNs(next));
      if (wake > now) {
        timespec ts{static_cast<time_t>(wake / kNsPerSecond), static_cast<long>(wake % kNsPerSecond)};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      }
    }
    // The last fill may still be holding its frame until due.
    const TimeNs give_up = monotonicNowNs() + 2 * kNsPerSecond;
    while (!stop_.load() && monotonicNowNs() < give_up && feeder.served() + not_taken_.load() < triggered_.load())
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    finished_ = true;
  });
}

void GigeCameraEmitter::stop() { stop_ = true; }

void GigeCameraEmitter::join() {
  if (impl_->thread.joinable()) impl_->thread.join();
}

GigeCameraEmitter::Stats GigeCameraEmitter::stats() const {
  Stats s;
  s.triggered = triggered_.load();
  s.not_taken = not_taken_.load();
  s.served = impl_->feeder->served();
  s.underruns = impl_->feeder->underruns();
  s.late = impl_->feeder->late();
  s.triggers_abandoned = abandoned_.load();
  return s;
}

}  // namespace tamar::hil
