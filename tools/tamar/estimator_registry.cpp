#include "estimator_registry.hpp"

#include <stdexcept>

#include "tamar/estimator/dead_reckoning.hpp"
#include "tamar/estimator/visual_odometry.hpp"
#include "tamar/ours/tamar_odometry.hpp"
#include "tamar/peers/peer_odometry.hpp"

namespace tamar::tools {

std::shared_ptr<peers::FrameTracks> TrackSharing::tracksFor(const peers::FrameTracksKey& key, const std::string& estimator) {
  for (auto& g : groups_)
    if (g.key == key) {
      g.estimators.push_back(estimator);
      return g.tracks;
    }
  auto tracks = std::make_shared<peers::FrameTracks>(key.camera, key.tracker, key.water_mask_below_horizon_deg);
  groups_.push_back({key, tracks, {estimator}});
  return tracks;
}

std::vector<std::vector<std::string>> TrackSharing::sharedGroups() const {
  std::vector<std::vector<std::string>> out;
  for (const auto& g : groups_)
    if (g.estimators.size() > 1) out.push_back(g.estimators);
  return out;
}

namespace {
template <typename Options>
std::shared_ptr<peers::FrameTracks> tracksOf(TrackSharing* sharing, const Options& o, const std::string& name) {
  return sharing ? sharing->tracksFor(o.frameTracksKey(), name) : nullptr;
}

std::unique_ptr<Odometry> makePeer(peers::PeerMethod method, const std::string& name, const EstimatorConfig& c,
                                   TrackSharing* sharing) {
  return std::make_unique<peers::PeerOdometry>(method, c.peers, tracksOf(sharing, c.peers, name));
}
}  // namespace

const std::vector<EstimatorEntry>& estimatorRegistry() {
  static const std::vector<EstimatorEntry> registry = {
      {"tamar", "ours: the keyframe map made metric by GPS-track priors, the images carry the outage (docs/tamar.md)",
       "tamar",
       [](const EstimatorConfig& c, TrackSharing* s) {
         return std::make_unique<ours::TamarOdometry>(c.tamar, tracksOf(s, c.tamar, "tamar"));
       }},
      {"paper", "the paper's structure-less monocular VO (docs/estimator.md)", "paper",
       [](const EstimatorConfig& c, TrackSharing*) { return std::make_unique<VisualOdometry>(c.paper); }},
      {"essential5pt", "keyframe VO peer: 5-point essential matrix + PnP + windowed BA (docs/peers.md)", "peers",
       [](const EstimatorConfig& c, TrackSharing* s) {
         return makePeer(peers::PeerMethod::kEssential5pt, "essential5pt", c, s);
       }},
      {"opengv2pt", "keyframe VO peer: gyro rotation + 2-point translation (docs/peers.md)", "peers",
       [](const EstimatorConfig& c, TrackSharing* s) { return makePeer(peers::PeerMethod::kOpengv2pt, "opengv2pt", c, s); }},
      {"deadreckoning", "baseline: the paper's motion prior alone, no images (gyro heading + GPS speed)", "paper",
       [](const EstimatorConfig& c, TrackSharing*) { return std::make_unique<DeadReckoning>(c.deadreckoning); }, true,
       true},
  };
  return registry;
}

const EstimatorEntry* findEstimator(const std::string& name) {
  for (const auto& e : estimatorRegistry())
    if (e.name == name) return &e;
  return nullptr;
}

std::vector<std::string> defaultEstimators() {
  std::vector<std::string> out;
  for (const auto& e : estimatorRegistry())
    if (e.runs_by_default) out.push_back(e.name);
  return out;
}

std::string defaultEstimatorList(const std::string& separator) {
  std::string s;
  for (const auto& name : defaultEstimators()) s += (s.empty() ? "" : separator) + name;
  return s;
}

std::vector<std::string> knownEstimators() {
  std::vector<std::string> out;
  for (const auto& e : estimatorRegistry()) out.push_back(e.name);
  return out;
}

std::string knownEstimatorList(const std::string& separator) {
  std::string s;
  for (const auto& e : estimatorRegistry()) s += (s.empty() ? "" : separator) + e.name;
  return s;
}

void requireKnownEstimator(const std::string& name, const std::string& what) {
  if (!findEstimator(name))
    throw std::invalid_argument(what + "unknown estimator '" + name + "' (known: " + knownEstimatorList() + ")");
}

std::unique_ptr<Odometry> makeEstimator(const std::string& name, const EstimatorConfig& config, TrackSharing* sharing) {
  requireKnownEstimator(name, "");
  return findEstimator(name)->make(config, sharing);
}

std::vector<std::string> splitEstimatorList(const std::string& s) {
  std::vector<std::string> out;
  for (std::size_t p = 0; p != std::string::npos;) {
    const auto q = s.find(',', p);
    const std::string item = s.substr(p, q == std::string::npos ? q : q - p);
    if (!item.empty()) out.push_back(item);
    p = q == std::string::npos ? q : q + 1;
  }
  return out;
}

int displayRank(const std::string& name) {
  const auto& r = estimatorRegistry();
  for (std::size_t i = 0; i < r.size(); ++i)
    if (r[i].name == name) return r[i].baseline ? 1000 : static_cast<int>(i);
  return 100;
}

const std::string& baselineEstimator() {
  static const std::string name = [] {
    for (const auto& e : estimatorRegistry())
      if (e.baseline) return e.name;
    return std::string();
  }();
  return name;
}

}  // namespace tamar::tools
