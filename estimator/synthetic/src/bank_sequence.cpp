#include "tamar/synthetic/bank_sequence.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

namespace tamar::synthetic {
namespace {

struct Motion {
  const BankSequenceOptions& o;
  double along(double t) const {  // distance travelled (m)
    if (o.speed_change_at_s < 0.0 || t <= o.speed_change_at_s) return o.speed_mps * t;
    return o.speed_mps * o.speed_change_at_s + o.speed_mps * o.speed_change_factor * (t - o.speed_change_at_s);
  }
  double speed(double t) const {
    return o.speed_change_at_s >= 0.0 && t > o.speed_change_at_s ? o.speed_mps * o.speed_change_factor : o.speed_mps;
  }
  Eigen::Vector3d position(double t) const {
    Eigen::Vector3d p(along(t), 0.3 * std::sin(0.2 * t), o.camera_height_m + 0.05 * std::sin(2.0 * M_PI * 0.3 * t));
    if (o.crab_change_deg != 0.0 && o.speed_change_at_s >= 0.0 && t > o.speed_change_at_s) {
      // The distance since the change, turned by the crab change about z (the heading holds).
      const double s = along(t) - along(o.speed_change_at_s), c = o.crab_change_deg * M_PI / 180.0;
      p.x() = along(o.speed_change_at_s) + s * std::cos(c);
      p.y() += s * std::sin(c);
    }
    return p;
  }
  Eigen::Matrix3d R_world_imu(double t) const {
    const double roll = o.roll_amplitude_rad * std::sin(2.0 * M_PI * 0.25 * t);
    const double pitch = o.pitch_amplitude_rad * std::sin(2.0 * M_PI * 0.4 * t + 1.0);
    const double yaw = o.yaw_amplitude_rad * std::sin(2.0 * M_PI * 0.1 * t + 2.0);
    return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
        .toRotationMatrix();
  }
};

// Camera to port: x forward (image right), y down, z to port.
Eigen::Matrix3d cameraInImu() {
  Eigen::Matrix3d R_imu_cam;
  R_imu_cam.col(0) = Eigen::Vector3d::UnitX();
  R_imu_cam.col(1) = -Eigen::Vector3d::UnitZ();
  R_imu_cam.col(2) = Eigen::Vector3d::UnitY();
  return R_imu_cam;
}

}  // namespace

void BankSequenceOptions::validate() const {
  auto bad = [](const char* f, const char* why) {
    throw std::invalid_argument(std::string("BankSequenceOptions.") + f + " " + why);
  };
  if (!(duration_s > 0.0)) bad("duration_s", "must be > 0");
  if (!(frame_rate_hz > 0.0) || !(imu_rate_hz >= frame_rate_hz) || !(gps_rate_hz > 0.0)) bad("rates", "must be > 0, imu >= frame");
  if (!(speed_mps > 0.0)) bad("speed_mps", "must be > 0");
  if (!(speed_change_factor > 0.0)) bad("speed_change_factor", "must be > 0");
  if (!(std::abs(crab_change_deg) < 45.0)) bad("crab_change_deg", "must be in (-45, 45)");
  if (!(bank_min_m > 1.0 && bank_max_m > bank_min_m)) bad("bank_min_m/bank_max_m", "must satisfy 1 < min < max");
  if (!(bank_points_per_m > 0.0) || hill_points < 0) bad("bank_points_per_m/hill_points", "must be > 0 / >= 0");
  if (!(noise_px >= 0.0) || !(gps_noise_m >= 0.0)) bad("noise", "must be >= 0");
  if (!(track_break_per_frame >= 0.0 && track_break_per_frame < 1.0)) bad("track_break_per_frame", "must be in [0, 1)");
  if (!(outlier_fraction >= 0.0 && outlier_fraction <= 0.5)) bad("outlier_fraction", "must be in [0, 0.5]");
  if (!gyro_bias_radps.allFinite() || !(gyro_bias_radps.norm() < 0.1)) bad("gyro_bias_radps", "must be finite, |b| < 0.1 rad/s");
  camera.validate();
}

namespace {

/// The scene: a bank along the whole passage (`length` m), and hills.
std::vector<Eigen::Vector3d> bankScene(const BankSequenceOptions& o, double length, std::mt19937_64& rng,
                                       std::uniform_real_distribution<double>& u01) {
  std::vector<Eigen::Vector3d> points;
  const int n_bank = static_cast<int>(std::ceil((length + 400.0) * o.bank_points_per_m));
  for (int i = 0; i < n_bank; ++i)
    points.emplace_back(-200.0 + (length + 400.0) * u01(rng), o.bank_min_m + (o.bank_max_m - o.bank_min_m) * u01(rng),
                        12.0 * u01(rng));
  for (int i = 0; i < o.hill_points; ++i)
    points.emplace_back(-3000.0 + (length + 6000.0) * u01(rng), 2000.0 + 3000.0 * u01(rng), 50.0 + 250.0 * u01(rng));
  return points;
}

/// IMU: the rate by central differences of the attitude; accelerometer reads gravity only.
void addBankImu(const BankSequenceOptions& o, const Motion& motion, BankSequence& seq) {
  const auto n_imu = static_cast<int>(std::floor(o.duration_s * o.imu_rate_hz)) + 1;
  for (int k = 0; k < n_imu; ++k) {
    const double t = k / o.imu_rate_hz, h = 1e-4;
    const Eigen::AngleAxisd d(motion.R_world_imu(std::max(t - h, 0.0)).transpose() * motion.R_world_imu(t + h));
    ImuSample s;
    s.t_ns = secondsToNs(t);
    s.gyro_radps = d.angle() * d.axis() / (t + h - std::max(t - h, 0.0)) + o.gyro_bias_radps;
    s.accel_mps2 = motion.R_world_imu(t).transpose() * Eigen::Vector3d(0.0, 0.0, 9.81);
    s.sequence = static_cast<std::uint32_t>(k);
    seq.imu.push_back(s);
  }
}

}  // namespace

BankSequence makeBankSequence(const BankSequenceOptions& o) {
  o.validate();
  const Motion motion{o};
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  BankSequence seq;
  seq.camera = o.camera;
  const Eigen::Matrix3d R_imu_cam = cameraInImu();
  seq.R_cam_imu = R_imu_cam.transpose();

  const std::vector<Eigen::Vector3d> points = bankScene(o, motion.along(o.duration_s), rng, u01);
  std::vector<std::uint32_t> generation(points.size(), 0);
  std::vector<char> visible(points.size(), 0), drifting(points.size(), 0);
  std::vector<Eigen::Vector2d> drift(points.size(), Eigen::Vector2d::Zero()), drift_step(points.size());
  for (auto& d : drift_step) d = 0.3 * Eigen::Vector2d(n01(rng), n01(rng)).normalized();

  const auto frames = static_cast<int>(std::floor(o.duration_s * o.frame_rate_hz));
  for (int k = 0; k < frames; ++k) {
    const double t = (k + 1) / o.frame_rate_hz;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = motion.R_world_imu(t) * R_imu_cam;
    T.translation() = motion.position(t);
    std::vector<Track> tracks;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d x = T.inverse() * points[i];
      bool in = x.z() > 1.0;
      Eigen::Vector2d px;
      if (in) {
        px = Eigen::Vector2d(o.camera.fx_px * x.x() / x.z() + o.camera.cx_px, o.camera.fy_px * x.y() / x.z() + o.camera.cy_px);
        in = o.camera.inImage(px, 8.0);
      }
      if (!in || (visible[i] && u01(rng) < o.track_break_per_frame)) {
        if (visible[i]) ++generation[i];
        visible[i] = 0;
        if (!in) continue;
      }
      if (!visible[i]) {  // a new track: maybe one that will drift
        visible[i] = 1;
        drifting[i] = u01(rng) < o.outlier_fraction;
        drift[i].setZero();
      }
      if (drifting[i]) drift[i] += drift_step[i];
      const Eigen::Vector2d z = px + drift[i] + o.noise_px * Eigen::Vector2d(n01(rng), n01(rng));
      Track tr;
      tr.id = (static_cast<std::uint64_t>(i) << 20) | generation[i];
      tr.px_cur = z;
      tr.m_cur = Eigen::Vector3d((z.x() - o.camera.cx_px) / o.camera.fx_px, (z.y() - o.camera.cy_px) / o.camera.fy_px, 1.0);
      tracks.push_back(tr);
    }
    seq.frame_t_ns.push_back(secondsToNs(t));
    seq.tracks.push_back(std::move(tracks));
    seq.T_world_cam.push_back(T);
  }

  addBankImu(o, motion, seq);
  // GPS: noisy positions, speed and course from the true velocity.
  const auto n_gps = static_cast<int>(std::floor(o.duration_s * o.gps_rate_hz));
  for (int k = 1; k <= n_gps; ++k) {
    const double t = k / o.gps_rate_hz;
    GpsFix f;
    f.t_ns = secondsToNs(t);
    f.fix_valid = t < o.outage_start_s;
    f.quality = f.fix_valid ? GpsQuality::kGps : GpsQuality::kNoFix;
    f.latitude_deg = 50.36;
    f.longitude_deg = -4.15;
    const Eigen::Vector3d v = (motion.position(t + 1e-3) - motion.position(t - 1e-3)) / 2e-3;
    f.speed_over_ground_mps = v.head<2>().norm();
    f.course_over_ground_deg = std::fmod(90.0 - std::atan2(v.y(), v.x()) * 180.0 / M_PI + 360.0, 360.0);
    f.hdop = 1.0;
    f.satellites = 9;
    seq.gps.push_back(f);
    seq.gps_p_in_world.push_back(motion.position(t) +
                                 o.gps_noise_m * Eigen::Vector3d(n01(rng), n01(rng), 0.0));
  }
  return seq;
}

}  // namespace tamar::synthetic
