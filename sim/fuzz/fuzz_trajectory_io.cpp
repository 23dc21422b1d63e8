// libFuzzer, structure-aware: the TUM, KITTI (+ times) and EuRoC ground-truth readers on files
// the bytes describe row by row (field counts, hostile numbers, comments, blank lines, raw junk).
// The first byte chooses the format. Invariants: a reader either throws TrajectoryFileError
// naming the file (never anything else, never a crash), or returns poses that are finite, within
// the coordinate bound, unit quaternions, in time order; and what it returns writes and reads
// back bit for bit.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_input.hpp"
#include "tamar/eval/io.hpp"

using tamar::eval::Trajectory;
using tamar::eval::TrajectoryFileError;

namespace {

std::string rows(tamar::fuzz::Bytes& in, std::size_t fields, char sep) {
  std::string text;
  const std::size_t n = in.pick(24);
  for (std::size_t r = 0; r < n; ++r) {
    switch (in.pick(16)) {
      case 0: text += "# comment\n"; continue;
      case 1: text += "\n"; continue;
      case 2: text += in.raw(40) + "\n"; continue;
      default: break;
    }
    // Usually the right field count, sometimes one more or less.
    std::size_t k = fields;
    if (in.pick(8) == 0) k = fields + in.pick(3) - 1;
    for (std::size_t f = 0; f < k; ++f) {
      if (f) text += sep;
      // Timestamps mostly increase, so that rows get past the order check.
      if (f == 0 && in.pick(4) != 0) text += std::to_string(1000 + r * (1 + in.pick(3)));
      else if (in.pick(3) == 0) text += (f % 4 == 3 || (fields == 12 && f % 5 == 0)) ? "1" : "0";
      else text += in.number();
    }
    text += in.pick(10) == 0 ? "\r\n" : "\n";
  }
  return text;
}

void check(const Trajectory& t) {
  if (t.poses.empty()) std::abort();
  for (std::size_t i = 0; i < t.poses.size(); ++i) {
    const auto& p = t.poses[i];
    if (!p.p_body_in_world_m.allFinite() || p.p_body_in_world_m.cwiseAbs().maxCoeff() > 1e9) std::abort();
    if (!p.q_world_body.coeffs().allFinite() || std::abs(p.q_world_body.norm() - 1.0) > 1e-9) std::abort();
    if (i > 0 && t.has_timestamps && p.t_ns < t.poses[i - 1].t_ns) std::abort();
  }
}

void same(const Trajectory& a, const Trajectory& b) {
  if (a.poses.size() != b.poses.size()) std::abort();
  for (std::size_t i = 0; i < a.poses.size(); ++i)
    if (a.poses[i].t_ns != b.poses[i].t_ns || a.poses[i].p_body_in_world_m != b.poses[i].p_body_in_world_m)
      std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tamar::fuzz::Bytes in(data, size);
  const std::size_t format = in.pick(3);
  const std::string text = rows(in, format == 0 ? 8 : format == 1 ? 12 : 8 + in.pick(10), format == 2 ? ',' : ' ');
  tamar::fuzz::MemFile file(text);
  try {
    Trajectory t;
    if (format == 0) {
      t = tamar::eval::readTum(file.path());
    } else if (format == 1) {
      if (in.pick(2)) {
        std::string times;
        const std::size_t n = in.pick(24);
        for (std::size_t k = 0; k < n; ++k) times += (in.pick(3) ? std::to_string(k) + "." + std::to_string(in.byte()) : in.number()) + "\n";
        tamar::fuzz::MemFile tf(times);
        t = tamar::eval::readKitti(file.path(), tf.path());
        for (std::size_t i = 1; i < t.poses.size(); ++i)
          if (t.poses[i].t_ns <= t.poses[i - 1].t_ns) std::abort();  // KITTI times strictly increase
      } else {
        t = tamar::eval::readKitti(file.path());
      }
    } else {
      t = tamar::eval::readEurocGroundTruth(file.path());
    }
    check(t);
    if (format != 1) {
      // What was read writes and reads back exactly (positions: %.17g; times: exact decimals).
      tamar::fuzz::MemFile out("");
      if (format == 0) tamar::eval::writeTum(t, out.path());
      else tamar::eval::writeEurocGroundTruth(t, out.path());
      same(t, format == 0 ? tamar::eval::readTum(out.path()) : tamar::eval::readEurocGroundTruth(out.path()));
    }
  } catch (const TrajectoryFileError& e) {
    if (std::string(e.what()).rfind("/proc/self/fd/", 0) != 0) std::abort();  // names the file
  }
  return 0;
}
