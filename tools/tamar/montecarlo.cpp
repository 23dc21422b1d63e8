#include "montecarlo.hpp"

#include "estimator_registry.hpp"
#include "tamar/estimator/percentile.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

namespace tamar::tools {

std::uint64_t runSeed(std::uint64_t seed_base, int run_index) {
  // SplitMix64 (Steele et al. 2014): a bijective mix; the standard way to derive
  // independent seeds from a counter. Written out because it is four lines.
  std::uint64_t z = seed_base + 0x9E3779B97F4A7C15ULL * (static_cast<std::uint64_t>(run_index) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::vector<int> runsForRank(int runs, int rank, int size) {
  if (size <= 0 || rank < 0 || rank >= size) throw std::invalid_argument("runsForRank: rank must be in [0, size)");
  std::vector<int> out;
  for (int i = rank; i < runs; i += size) out.push_back(i);
  return out;
}

namespace {

std::string fmtNumber(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

std::string formatRunsCsv(std::vector<RunRow> rows) {
  std::sort(rows.begin(), rows.end(), [](const RunRow& a, const RunRow& b) {
    return a.run != b.run ? a.run < b.run : a.estimator < b.estimator;
  });
  std::set<std::string> names;
  for (const auto& r : rows)
    for (const auto& [k, v] : r.metrics) names.insert(k);
  std::ostringstream out;
  out << "run,seed,estimator,status";
  for (const auto& n : names) out << "," << n;
  out << "\n";
  for (const auto& r : rows) {
    out << r.run << "," << r.seed << "," << csvField(r.estimator) << "," << csvField(r.status);
    for (const auto& n : names) {
      const auto it = r.metrics.find(n);
      out << "," << (it == r.metrics.end() ? std::string("nan") : fmtNumber(it->second));
    }
    out << "\n";
  }
  return out.str();
}

nlohmann::json summarise(const std::vector<RunRow>& rows, const std::vector<std::string>& ranking_metrics) {
  nlohmann::json j = nlohmann::json::object();
  std::map<std::string, std::map<std::string, std::vector<double>>> values;
  std::map<std::string, int> runs_per_estimator;
  for (const auto& r : rows) {
    ++runs_per_estimator[r.estimator];
    for (const auto& [k, v] : r.metrics)
      if (std::isfinite(v)) values[r.estimator][k].push_back(v);
  }
  for (const auto& [est, metrics] : values) {
    auto& e = j["estimators"][est];
    e["runs"] = runs_per_estimator[est];
    for (const auto& [name, v] : metrics) {
      double sum = 0.0;
      for (double x : v) sum += x;
      e["metrics"][name] = {{"n", v.size()},
                            {"mean", sum / static_cast<double>(v.size())},
                            {"median", percentile(v, 0.5, std::nan(""))},
                            {"p90", percentile(v, 0.9, std::nan(""))}};
    }
  }
  // Best share: per run, the estimator with the lowest finite value of the metric wins; a run
  // where some estimator has no finite value counts against that estimator.
  for (const auto& metric : ranking_metrics) {
    std::map<int, std::vector<std::pair<double, std::string>>> by_run;
    for (const auto& r : rows) {
      const auto it = r.metrics.find(metric);
      const double v = (it == r.metrics.end() || !std::isfinite(it->second))
                           ? std::numeric_limits<double>::infinity()
                           : it->second;
      by_run[r.run].emplace_back(v, r.estimator);
    }
    std::map<std::string, int> wins;
    for (auto& [run, cands] : by_run) {
      std::sort(cands.begin(), cands.end());
      if (std::isfinite(cands.front().first)) ++wins[cands.front().second];
    }
    for (const auto& [est, n] : runs_per_estimator) {
      j["best_share"][metric][est] =
          by_run.empty() ? 0.0 : static_cast<double>(wins[est]) / static_cast<double>(by_run.size());
    }
  }
  // The share of runs in which each estimator beats dead reckoning (a strictly lower finite
  // value of the metric; a run where either value is missing counts as not beating it).
  for (const auto& metric : ranking_metrics) {
    if (metric.rfind("truth.", 0) != 0) continue;
    std::map<int, double> dr;
    for (const auto& r : rows)
      if (r.estimator == baselineEstimator())
        if (const auto it = r.metrics.find(metric); it != r.metrics.end()) dr[r.run] = it->second;
    if (dr.empty()) continue;
    std::map<std::string, int> beats, runs;
    for (const auto& r : rows) {
      if (r.estimator == baselineEstimator()) continue;
      ++runs[r.estimator];
      const auto it = r.metrics.find(metric);
      const auto d = dr.find(r.run);
      if (it != r.metrics.end() && d != dr.end() && std::isfinite(it->second) && std::isfinite(d->second) &&
          it->second < d->second)
        ++beats[r.estimator];
    }
    for (const auto& [est, n] : runs)
      j["beats_" + baselineEstimator() + "_share"][metric][est] = static_cast<double>(beats[est]) / static_cast<double>(n);
  }
  j["runs"] = [&] {
    std::set<int> s;
    for (const auto& r : rows) s.insert(r.run);
    return s.size();
  }();
  return j;
}

nlohmann::json toJson(const RunRow& row) {
  nlohmann::json m = nlohmann::json::object();
  for (const auto& [k, v] : row.metrics) m[k] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  return {{"run", row.run}, {"seed", row.seed}, {"estimator", row.estimator}, {"status", row.status}, {"metrics", m}};
}

RunRow runRowFromJson(const nlohmann::json& j) {
  RunRow r;
  r.run = j.at("run").get<int>();
  r.seed = j.at("seed").get<std::uint64_t>();
  r.estimator = j.at("estimator").get<std::string>();
  r.status = j.at("status").get<std::string>();
  for (const auto& [k, v] : j.at("metrics").items())
    r.metrics[k] = v.is_null() ? std::numeric_limits<double>::quiet_NaN() : v.get<double>();
  return r;
}

MpiWorld::MpiWorld(int* argc, char*** argv) {
  int already = 0;
  MPI_Initialized(&already);
  if (!already) {
    MPI_Init(argc, argv);
    initialised_here_ = true;
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiWorld::~MpiWorld() {
  if (initialised_here_) MPI_Finalize();
}

void MpiWorld::barrier() const { MPI_Barrier(MPI_COMM_WORLD); }

std::vector<std::string> MpiWorld::gatherText(const std::string& text) const {
  int len = static_cast<int>(text.size());
  std::vector<int> lens(static_cast<std::size_t>(size_), 0);
  MPI_Gather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::vector<int> displs(static_cast<std::size_t>(size_), 0);
  int total = 0;
  for (int i = 0; i < size_; ++i) {
    displs[static_cast<std::size_t>(i)] = total;
    total += lens[static_cast<std::size_t>(i)];
  }
  std::string all(rank_ == 0 ? static_cast<std::size_t>(total) : 0, '\0');
  MPI_Gatherv(text.data(), len, MPI_CHAR, all.data(), lens.data(), displs.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
  std::vector<std::string> out;
  if (rank_ != 0) return out;
  for (int i = 0; i < size_; ++i)
    out.push_back(all.substr(static_cast<std::size_t>(displs[static_cast<std::size_t>(i)]),
                             static_cast<std::size_t>(lens[static_cast<std::size_t>(i)])));
  return out;
}

// Rows and runs travel as JSON text: exact for doubles (nlohmann prints round-trip precision).
std::vector<RunRow> MpiWorld::gather(const std::vector<RunRow>& mine) const {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& r : mine) arr.push_back(toJson(r));
  std::vector<RunRow> out;
  for (const auto& part : gatherText(arr.dump()))
    for (const auto& j : nlohmann::json::parse(part)) out.push_back(runRowFromJson(j));
  return out;
}

std::vector<StudyRun> MpiWorld::gather(const std::vector<StudyRun>& mine) const {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& r : mine) arr.push_back(toJson(r));
  std::vector<StudyRun> out;
  for (const auto& part : gatherText(arr.dump()))
    for (const auto& j : nlohmann::json::parse(part)) out.push_back(studyRunFromJson(j));
  std::sort(out.begin(), out.end(), [](const StudyRun& a, const StudyRun& b) { return a.run < b.run; });
  return out;
}

nlohmann::json toJson(const StudyRun& run) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : run.rows) rows.push_back(toJson(r));
  nlohmann::json errors = nlohmann::json::object();
  for (const auto& [est, e] : run.paper_errors_m) {
    nlohmann::json a = nlohmann::json::array();
    for (double v : e) a.push_back(num(v));
    errors[est] = a;
  }
  nlohmann::json ms = nlohmann::json::object();
  for (const auto& [est, v] : run.median_ms) ms[est] = num(v);
  nlohmann::json j = {{"run", run.run},   {"seed", run.seed},     {"rank", run.rank},    {"wall_s", run.wall_s},
                      {"rows", rows},     {"errors", errors},     {"median_ms", ms},     {"frame_cache", run.frame_cache}};
  if (!run.checkpoint.empty()) j["checkpoint"] = run.checkpoint;
  return j;
}

StudyRun studyRunFromJson(const nlohmann::json& j) {
  auto num = [](const nlohmann::json& v) {
    return v.is_null() ? std::numeric_limits<double>::quiet_NaN() : v.get<double>();
  };
  StudyRun r;
  r.run = j.at("run").get<int>();
  r.seed = j.at("seed").get<std::uint64_t>();
  r.rank = j.at("rank").get<int>();
  r.wall_s = j.at("wall_s").get<double>();
  for (const auto& row : j.at("rows")) r.rows.push_back(runRowFromJson(row));
  for (const auto& [est, a] : j.at("errors").items())
    for (const auto& v : a) r.paper_errors_m[est].push_back(num(v));
  for (const auto& [est, v] : j.at("median_ms").items()) r.median_ms[est] = num(v);
  if (j.contains("frame_cache"))
    for (const auto& [k, v] : j.at("frame_cache").items()) r.frame_cache[k] = v.get<std::uint64_t>();
  if (j.contains("checkpoint")) r.checkpoint = j.at("checkpoint").get<std::string>();
  return r;
}

}  // namespace tamar::tools
