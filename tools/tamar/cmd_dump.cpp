// `tamar dump imu|gps SRC`: decodes a source to CSV on stdout; good/corrupt/dropped on stderr.
#include <cstdio>
#include <memory>
#include <string>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "tamar/hil/source_spec.hpp"

namespace tamar::tools {
namespace {

struct DumpArgs {
  std::string sensor, source;
  std::int64_t max_messages = 0;
  int idle_ms = 3000;
};

void summary(const std::string& what, const hil::SourceCounters& c) {
  std::fprintf(stderr, "%s: good %llu, corrupt %llu, dropped %llu, garbage bytes %llu, timeouts %llu; %s\n",
               what.c_str(), static_cast<unsigned long long>(c.delivered), static_cast<unsigned long long>(c.corrupt),
               static_cast<unsigned long long>(c.dropped), static_cast<unsigned long long>(c.garbage_bytes),
               static_cast<unsigned long long>(c.timeouts), c.detail.c_str());
}

int runDump(const DumpArgs& a) {
  std::int64_t n = 0;
  const auto more = [&] { return a.max_messages <= 0 || n < a.max_messages; };
  if (a.sensor == "imu") {
    auto src = hil::makeImuSource(a.source);
    std::printf("t_ns,sequence,gyro_x_radps,gyro_y_radps,gyro_z_radps,accel_x_mps2,accel_y_mps2,accel_z_mps2\n");
    ImuSample s;
    while (more() && src->next(s, a.idle_ms) == hil::ReadStatus::kOk) {
      std::printf("%lld,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", static_cast<long long>(s.t_ns), s.sequence, s.gyro_radps.x(),
                  s.gyro_radps.y(), s.gyro_radps.z(), s.accel_mps2.x(), s.accel_mps2.y(), s.accel_mps2.z());
      ++n;
    }
    summary(src->describe(), src->counters());
    return 0;
  }
  auto src = hil::makeGpsSource(a.source);
  std::printf("t_ns,fix_valid,quality,latitude_deg,longitude_deg,altitude_m,sog_mps,cog_deg,hdop,satellites\n");
  GpsFix f;
  while (more() && src->next(f, a.idle_ms) == hil::ReadStatus::kOk) {
    std::printf("%lld,%d,%d,%.9f,%.9f,%.3f,%.3f,%.2f,%.2f,%d\n", static_cast<long long>(f.t_ns), f.fix_valid ? 1 : 0,
                static_cast<int>(f.quality), f.latitude_deg, f.longitude_deg, f.altitude_m, f.speed_over_ground_mps,
                f.course_over_ground_deg, f.hdop, f.satellites);
    ++n;
  }
  summary(src->describe(), src->counters());
  return 0;
}

}  // namespace

Command dumpCommand() {
  auto a = std::make_shared<DumpArgs>();
  Command c;
  c.add = [a](CLI::App& app) {
    auto* sub = app.add_subcommand("dump", "Decode an IMU or GPS source to CSV on stdout (summary on stderr)");
    sub->add_option("sensor", a->sensor, "imu or gps")->required()->check(CLI::IsMember({"imu", "gps"}));
    sub->add_option("source", a->source,
                    "imu: serial:/dev/..., file:RAW, log:DIR; gps: gpsd:HOST:PORT, nmea:/dev/...[@BAUD], file:NMEA, log:DIR")
        ->required();
    sub->add_option("--max", a->max_messages, "Stop after this many messages (0 = all)");
    sub->add_option("--idle-ms", a->idle_ms, "Live sources: stop after this long without a message")
        ->capture_default_str()
        ->check(CLI::Range(1, 3'600'000));
    return sub;
  };
  c.run = [a]() { return runDump(*a); };
  return c;
}

}  // namespace tamar::tools
