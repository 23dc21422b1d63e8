#include "tamar/config/reader.hpp"

#include <sstream>

#include "tamar/config/key_suggestion.hpp"

namespace tamar::config {
namespace {

// yaml-cpp's Node::operator= writes through to the node it refers to (it would change the
// document); Node::reset rebinds. Only reset is used here.
bool hasMark(const YAML::Node& n) { return n && n.Mark().line >= 0; }

}  // namespace

std::string location(const std::string& source, const YAML::Node& at) {
  if (!hasMark(at)) return source;
  const auto plus = source.find(" + ");  // "FILE + overrides" -> "FILE:LINE + overrides"
  std::ostringstream out;
  out << source.substr(0, plus) << ':' << at.Mark().line + 1;
  if (plus != std::string::npos) out << source.substr(plus);
  return out.str();
}

Reader::Reader(const YAML::Node& node, std::string prefix, std::string source)
    : node_(node), located_(node), prefix_(std::move(prefix)), source_(std::move(source)) {
  if (node_ && !node_.IsNull() && !node_.IsMap()) fail(node_, prefix_.empty() ? "<root>" : prefix_, "must be a mapping");
}

Reader::Reader(Reader& parent, const std::string& key) : Reader(parent.child(key), parent.dotted(key), parent.source()) {
  if (!hasMark(located_)) located_.reset(parent.located_);
}

void Reader::fail(const YAML::Node& at, const std::string& key, const std::string& why) const {
  std::ostringstream s;
  s << location(source_, hasMark(at) ? at : located_) << ": key '" << key << "': " << why;
  throw ConfigError(s.str());
}

void Reader::failAt(const std::string& key, const std::string& why) const {
  YAML::Node at;
  at.reset(node_ && node_.IsMap() && node_[key] ? node_[key] : node_);
  fail(at, dotted(key), why);
}

YAML::Node Reader::child(const std::string& key) {
  used_.insert(key);
  if (!node_ || !node_.IsMap()) return YAML::Node();
  return node_[key];
}

void Reader::getVector3(const std::string& key, Eigen::Vector3d& out) {
  const YAML::Node n = child(key);
  if (!n || n.IsNull()) return;
  if (!n.IsSequence() || n.size() != 3) fail(n, dotted(key), "must be a list of 3 numbers");
  for (int i = 0; i < 3; ++i) {
    try {
      out[i] = n[i].as<double>();
    } catch (const YAML::Exception&) {
      fail(n, dotted(key), "element " + std::to_string(i) + " is not a number");
    }
  }
}

void Reader::getPoints2(const std::string& key, std::vector<Eigen::Vector2d>& out, bool& present) {
  const YAML::Node n = child(key);
  present = n && !n.IsNull();
  if (!present) return;
  if (!n.IsSequence()) fail(n, dotted(key), "must be a list of [a, b] pairs");
  out.clear();
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsSequence() || n[i].size() != 2) fail(n[i], dotted(key), "entry " + std::to_string(i) + " is not a pair");
    try {
      out.emplace_back(n[i][0].as<double>(), n[i][1].as<double>());
    } catch (const YAML::Exception&) {
      fail(n[i], dotted(key), "entry " + std::to_string(i) + " is not two numbers");
    }
  }
}

void Reader::getNumbers(const std::string& key, std::vector<double>& out, bool& present) {
  const YAML::Node n = child(key);
  present = n && !n.IsNull();
  if (!present) return;
  if (!n.IsSequence()) fail(n, dotted(key), "must be a list of numbers");
  out.clear();
  for (std::size_t i = 0; i < n.size(); ++i) {
    try {
      out.push_back(n[i].as<double>());
    } catch (const YAML::Exception&) {
      fail(n[i], dotted(key), "entry " + std::to_string(i) + " is not a number");
    }
  }
}

void Reader::finish() const {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (!used_.count(k)) fail(kv.first, dotted(k), "unknown key" + unknownKeyHint(k, {used_.begin(), used_.end()}, prefix_));
  }
}

void Reader::failValidation(const std::string& section, const std::string& what) const {
  // "Struct.field: why", "section.field: why", "field: why" or "Struct.field why" -> section.field
  std::string key = section, why = what;
  const auto space = what.find(' ');
  std::string head = what.substr(0, space);
  const bool colon = !head.empty() && head.back() == ':';
  if (colon) head.pop_back();
  const bool word = !head.empty() && head.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_./") ==
                                         std::string::npos;
  if (space != std::string::npos && word && (colon || head.find('.') != std::string::npos)) {
    const auto dot = head.find('.');
    key = dot == std::string::npos ? section + "." + head : section + "." + head.substr(dot + 1);
    if (head.rfind(section + ".", 0) == 0) key = head;
    why = what.substr(space + 1);
  }
  // Point at the offending key's line when it is in this section, else at the section.
  const std::string leaf = key.substr(key.rfind('.') + 1);
  const YAML::Node& map = node_;
  YAML::Node at;
  at.reset(map && map.IsMap() && map[leaf] ? map[leaf] : map);
  fail(at, key, why);
}

}  // namespace tamar::config
