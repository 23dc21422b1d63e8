// The façade on the renderer-free synthetic plane sequence (GPS anchoring, outage, re-anchoring,
// pure rotation, determinism, bad input) and on real static EuRoC data.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <opencv2/imgcodecs.hpp>

#include "tamar/estimator/point_map.hpp"
#include "tamar/estimator/so3.hpp"
#include "tamar/estimator/visual_odometry.hpp"
#include "tamar/synthetic/plane_sequence.hpp"
#include "tamar/test/data.hpp"

namespace tamar {
namespace {

struct VoRun {
  std::vector<PoseEstimate> poses;
  VoStats stats;
};

/// Feeds the sequence in time order. GPS is valid for t < gps_off_s and again from gps_back_s.
VoRun runSequence(const synthetic::PlaneSequence& seq, double gps_off_s, double gps_back_s, VoOptions opt = {}) {
  opt.camera = seq.camera;
  opt.R_world_imu_initial = seq.R_world_cam.front();  // R_cam_imu = I in the generator
  opt.gravity_time_constant_s = 0.0;  // the plane world's up is -y, not the front end's ENU +z
  // The synthetic planes stand below the horizon as well: no water to mask here.
  opt.water_mask_below_horizon_deg = 0.0;
  VisualOdometry vo(opt);
  VoRun run;
  std::size_t i_imu = 0, i_gps = 0;
  for (const auto& frame : seq.frames) {
    while (i_imu < seq.imu.size() && seq.imu[i_imu].t_ns <= frame.t_ns) vo.addImu(seq.imu[i_imu++]);
    while (i_gps < seq.gps_t_ns.size() && seq.gps_t_ns[i_gps] <= frame.t_ns) {
      GpsFix fix;
      fix.t_ns = seq.gps_t_ns[i_gps];
      const double t = nsToSeconds(fix.t_ns);
      fix.fix_valid = t < gps_off_s || t >= gps_back_s;
      fix.quality = fix.fix_valid ? GpsQuality::kGps : GpsQuality::kNoFix;
      fix.speed_over_ground_mps = seq.gps_speed_mps[i_gps];
      fix.course_over_ground_deg = seq.gps_course_deg[i_gps];
      fix.hdop = 1.0;
      fix.satellites = 9;
      vo.addGps(fix, seq.gps_p_in_world[i_gps]);
      ++i_gps;
    }
    run.poses.push_back(vo.addFrame(frame));
  }
  run.stats = vo.stats();
  return run;
}

synthetic::PlaneSequence sequence(double duration_s, double speed_mps, std::uint64_t seed) {
  synthetic::PlaneSequenceOptions o;
  o.duration_s = duration_s;
  o.speed_mps = speed_mps;
  o.seed = seed;
  if (speed_mps == 0.0) o.heave_amplitude_m = 0.0;
  return synthetic::makePlaneSequence(o);
}

TEST(VisualOdometry, OptionsValidateNamesTheField) {
  VoOptions o;
  o.min_inliers = 1;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("min_inliers"), std::string::npos);
  }
  EXPECT_EQ(VisualOdometry().name(), "paper");
}

TEST(VisualOdometry, CarriesOnThroughAGpsOutageAndReanchors) {
  const auto seq = sequence(3.0, 3.0, 7);
  const double off = 0.8, back = 2.6;
  const VoRun run = runSequence(seq, off, back);
  ASSERT_EQ(run.poses.size(), seq.frames.size());
  double worst_outage = 0.0, final_outage = 0.0;
  for (std::size_t f = 0; f < run.poses.size(); ++f) {
    const double t = nsToSeconds(seq.frames[f].t_ns);
    const auto& p = run.poses[f];
    ASSERT_TRUE(p.valid());
    const double err = (p.T_world_cam.translation() - seq.p_cam_in_world[f]).norm();
    const double rot_err = rotationAngle(p.T_world_cam.linear().transpose() * seq.R_world_cam[f]);
    EXPECT_LT(rot_err, 1e-3) << "frame " << f;
    if (t < off) {
      EXPECT_EQ(p.status, TrackingStatus::kGpsAnchored) << "frame " << f;
      if (t >= 0.2) {  // two fixes: extrapolated by the GPS velocity
        EXPECT_LT(err, 0.05) << "frame " << f;
      }
    } else if (t > off + 1.6 && t < back - 0.01) {  // GPS gone for good (past the timeout)
      EXPECT_EQ(p.status, TrackingStatus::kTracking) << "frame " << f;
      EXPECT_GE(p.quality.inliers, 100) << "frame " << f;
      worst_outage = std::max(worst_outage, err);
      final_outage = err;
    } else if (t >= back) {
      EXPECT_EQ(p.status, TrackingStatus::kGpsAnchored) << "frame " << f;
    }
  }
  const double travelled = 3.0 * (back - off);
  std::printf("outage of %.1f m: final error %.3f m (%.2f %%), worst %.3f m; re-anchor jump %.3f m\n", travelled,
              final_outage, 100.0 * final_outage / travelled, worst_outage, run.stats.last_reanchor_jump_m);
  EXPECT_LT(final_outage, 0.02 * travelled);  // the product target: <= 2 % of the distance
  EXPECT_EQ(run.stats.reanchors, 1u);
  EXPECT_LT(run.stats.last_reanchor_jump_m, 0.02 * travelled);
}

TEST(VisualOdometry, PureRotationInventsNoTranslation) {
  const auto seq = sequence(2.3, 0.0, 8);  // waves rock the camera, the boat does not move
  const VoRun run = runSequence(seq, 0.3, 1e9);
  const Eigen::Vector3d p_fix = seq.p_cam_in_world.front();
  int degraded = 0;
  for (std::size_t f = 0; f < run.poses.size(); ++f) {
    const auto& p = run.poses[f];
    EXPECT_LT((p.T_world_cam.translation() - p_fix).norm(), 1e-3) << "frame " << f;
    if (nsToSeconds(p.t_ns) > 1.9) {
      EXPECT_EQ(p.status, TrackingStatus::kDegraded);
    }
    degraded += p.status == TrackingStatus::kDegraded ? 1 : 0;
  }
  EXPECT_GT(degraded, 0);
  EXPECT_EQ(static_cast<int>(run.stats.degenerate_frames), degraded);
}

TEST(VisualOdometry, SameInputSameBits) {
  const auto seq = sequence(1.0, 3.0, 9);
  const VoRun a = runSequence(seq, 0.4, 1e9), b = runSequence(seq, 0.4, 1e9);
  ASSERT_EQ(a.poses.size(), b.poses.size());
  for (std::size_t f = 0; f < a.poses.size(); ++f) {
    EXPECT_EQ(a.poses[f].T_world_cam.matrix(), b.poses[f].T_world_cam.matrix()) << "frame " << f;
    EXPECT_EQ(a.poses[f].status, b.poses[f].status);
  }
}

TEST(VisualOdometry, BadInputIsCountedNotFatal) {
  VoOptions opt;
  opt.R_world_imu_initial = Eigen::Matrix3d::Identity();
  VisualOdometry vo(opt);
  ImuSample s;
  s.t_ns = 1;
  s.accel_mps2 = {0, 0, 9.81};
  vo.addImu(s);
  s.gyro_radps.x() = std::numeric_limits<double>::quiet_NaN();
  s.t_ns = 2;
  vo.addImu(s);
  EXPECT_EQ(vo.stats().invalid_imu, 1u);
  ImuSample raw;
  raw.frame = ImuFrame::kSiimu02;
  raw.t_ns = 3;
  EXPECT_THROW(vo.addImu(raw), std::invalid_argument);
  CameraFrame empty;
  empty.t_ns = 2;
  EXPECT_EQ(vo.addFrame(empty).status, TrackingStatus::kLost);
  CameraFrame wrong;
  wrong.t_ns = 3;
  wrong.image = cv::Mat(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(vo.addFrame(wrong).status, TrackingStatus::kLost);
  EXPECT_EQ(vo.stats().bad_frames, 2u);
  GpsFix garbage;
  garbage.t_ns = 5;
  garbage.fix_valid = true;
  garbage.latitude_deg = 500.0;
  vo.addGps(garbage, Eigen::Vector3d::Zero());
  EXPECT_EQ(vo.stats().gps_invalid, 1u);
}

TEST(VisualOdometry, RealStaticFramesReportNoFalseMotion) {
  TAMAR_REQUIRE_DATA(dir, "euroc-micro-static/mav0");
  auto readCsv = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    std::vector<std::vector<std::string>> rows;
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::vector<std::string> cols;
      std::stringstream ss(line);
      std::string c;
      while (std::getline(ss, c, ',')) {
        while (!c.empty() && (c.back() == '\r' || c.back() == ' ')) c.pop_back();
        cols.push_back(c);
      }
      rows.push_back(cols);
    }
    return rows;
  };
  const auto imu = readCsv(dir / "imu0/data.csv");
  const auto cam = readCsv(dir / "cam0/data.csv");
  ASSERT_GT(imu.size(), 100u);
  ASSERT_GT(cam.size(), 90u);
  VoOptions opt;
  // EuRoC cam0 (cam0/sensor.yaml): intrinsics and the rotation part of T_BS (body = imu0 here).
  opt.camera.width_px = 752;
  opt.camera.height_px = 480;
  opt.camera.fx_px = 458.654;
  opt.camera.fy_px = 457.296;
  opt.camera.cx_px = 367.215;
  opt.camera.cy_px = 248.375;
  opt.camera.k1 = -0.28340811;
  opt.camera.k2 = 0.07395907;
  opt.camera.p1 = 0.00019359;
  opt.camera.p2 = 1.76187114e-05;
  Eigen::Matrix3d R_imu_cam;
  R_imu_cam << 0.0148655429818, -0.999880929698, 0.00414029679422, 0.999557249008, 0.0149672133247, 0.025715529948,
      -0.0257744366974, 0.00375618835797, 0.999660727178;
  opt.orientation.R_cam_imu = orthonormalize(R_imu_cam.transpose());
  opt.R_world_imu_initial = Eigen::Matrix3d::Identity();
  VisualOdometry vo(opt);
  std::size_t i_imu = 0;
  const TimeNs t0 = std::stoll(cam.front()[0]);
  std::vector<PoseEstimate> poses;
  for (const auto& row : cam) {
    const TimeNs t = std::stoll(row[0]);
    while (i_imu < imu.size() && std::stoll(imu[i_imu][0]) <= t) {
      ImuSample s;
      s.t_ns = std::stoll(imu[i_imu][0]);
      s.gyro_radps = {std::stod(imu[i_imu][1]), std::stod(imu[i_imu][2]), std::stod(imu[i_imu][3])};
      s.accel_mps2 = {std::stod(imu[i_imu][4]), std::stod(imu[i_imu][5]), std::stod(imu[i_imu][6])};
      vo.addImu(s);
      ++i_imu;
    }
    if (t - t0 < kNsPerSecond / 2) {  // GPS for the first 0.5 s: static at the origin
      GpsFix fix;
      fix.t_ns = t;
      fix.fix_valid = true;
      fix.quality = GpsQuality::kGps;
      fix.hdop = 1.0;
      fix.satellites = 8;
      vo.addGps(fix, Eigen::Vector3d::Zero());
    }
    CameraFrame f;
    f.t_ns = t;
    f.image = cv::imread((dir / "cam0/data" / row[1]).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(f.image.empty()) << row[1];
    poses.push_back(vo.addFrame(f));
  }
  double worst = 0.0;
  for (const auto& p : poses) worst = std::max(worst, p.T_world_cam.translation().norm());
  std::printf("real static: %zu frames, largest distance from the start %.4f m, gyro bias (%.4f %.4f %.4f) rad/s, "
              "final status %s\n",
              poses.size(), worst, vo.gyroBias().x(), vo.gyroBias().y(), vo.gyroBias().z(),
              std::string(toString(poses.back().status)).c_str());
  EXPECT_LT(worst, 0.05);  // the vehicle truly moves ~2 cm
  EXPECT_NE(poses.back().status, TrackingStatus::kGpsAnchored);
}

}  // namespace
}  // namespace tamar

namespace tamar {
namespace {

TEST(PointMap, MidpointTriangulationAndPly) {
  const Eigen::Vector3d X(3.0, -1.0, 20.0), a(0, 0, 0), b(1.0, 0.2, 0.0);
  const auto p = triangulateMidpoint(a, X - a, b, X - b);
  ASSERT_TRUE(p);
  EXPECT_LT((*p - X).norm(), 1e-9);
  EXPECT_FALSE(triangulateMidpoint(a, X - a, b, -(X - b)));           // behind the second camera
  EXPECT_FALSE(triangulateMidpoint(a, X - a, a + Eigen::Vector3d(1e-6, 0, 0), X - a));  // parallel rays
  const auto path = std::filesystem::temp_directory_path() / "tamar_test_map.ply";
  writePly(path, {X, *p});
  std::ifstream in(path);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(all.find("element vertex 2"), std::string::npos);
  EXPECT_NE(all.find("end_header"), std::string::npos);
  std::filesystem::remove(path);
  EXPECT_THROW(writePly("/nonexistent-dir/x.ply", {X}), std::runtime_error);
}

TEST(PointMap, FacadeMapPointsLieOnThePlanes) {
  synthetic::PlaneSequenceOptions o;
  o.duration_s = 1.2;
  o.seed = 12;
  const auto seq = synthetic::makePlaneSequence(o);
  VoOptions opt;
  opt.collect_map_points = true;
  // GPS anchored throughout: the map is triangulated from GPS positions and gyro orientations.
  opt.camera = seq.camera;
  opt.R_world_imu_initial = seq.R_world_cam.front();
  opt.gravity_time_constant_s = 0.0;  // the plane world's up is -y, not the front end's ENU +z
  VisualOdometry vo(opt);
  std::size_t i_imu = 0, i_gps = 0;
  for (const auto& frame : seq.frames) {
    while (i_imu < seq.imu.size() && seq.imu[i_imu].t_ns <= frame.t_ns) vo.addImu(seq.imu[i_imu++]);
    while (i_gps < seq.gps_t_ns.size() && seq.gps_t_ns[i_gps] <= frame.t_ns) {
      GpsFix fix;
      fix.t_ns = seq.gps_t_ns[i_gps];
      fix.fix_valid = true;
      fix.quality = GpsQuality::kGps;
      fix.speed_over_ground_mps = seq.gps_speed_mps[i_gps];
      fix.course_over_ground_deg = seq.gps_course_deg[i_gps];
      fix.hdop = 1.0;
      fix.satellites = 9;
      vo.addGps(fix, seq.gps_p_in_world[i_gps]);
      ++i_gps;
    }
    vo.addFrame(frame);
  }
  ASSERT_GT(vo.mapPoints().size(), 500u);
  // Near planes (8 m, 20 m) are triangulated well; count points within 5 % of a plane depth.
  int near_ok = 0, near_total = 0;
  for (const auto& X : vo.mapPoints()) {
    if (X.z() > 30.0) continue;
    ++near_total;
    if (std::abs(X.z() - 8.0) < 0.4 || std::abs(X.z() - 20.0) < 1.0) ++near_ok;
  }
  ASSERT_GT(near_total, 200);
  std::printf("map: %zu points, %d of %d nearer than 30 m within 5 %% of a plane\n", vo.mapPoints().size(), near_ok,
              near_total);
  // Measured 92 %. The rest is not yet explained (candidates: band borders where the strips
  // overlap, and the first frames, anchored to a single fix without a velocity).
  EXPECT_GT(static_cast<double>(near_ok) / near_total, 0.9);
}

}  // namespace
}  // namespace tamar
