// The one strict YAML reader: every options section (a scenario's parts, `scene:`, `estimator:`)
// is read through a config::Reader. It asks for known keys one by one (the defaults stay when a
// key is absent), rejects the keys never asked for with the nearest known one, runs the options'
// validate() (the ranges), and names the FILE and the TRUE LINE of every error:
//   "<file>:<line>: key '<dotted.key>': <why>"
// The line is the node's mark; a node without one (built in code, or set by a --set override,
// whose nodes carry no marks) names the nearest enclosing section that has one, else the file. Sections must be the
// document's own nodes (YAML::Clone drops the marks: never clone a section you will read).
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace tamar::config {

/// Every error of a strict reader; what() reads "<file>:<line>: key '<dotted.key>': <why>".
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// "<source>:<line>" for a node with a mark, else "<source>" (lines counted from 1). A source
/// "FILE + what" (a file with --set overrides) reads "FILE:LINE + what".
std::string location(const std::string& source, const YAML::Node& at);

/// Reads one YAML mapping, remembering which keys were asked for so that others are reported.
class Reader {
 public:
  /// `prefix` is the section's dotted path ("" at the top level), `source` the file named in
  /// messages. A null or absent node reads as an empty section; anything but a mapping is an error.
  Reader(const YAML::Node& node, std::string prefix, std::string source);
  /// A sub-section: its node is `parent.child(key)`, its prefix `parent.dotted(key)`.
  Reader(Reader& parent, const std::string& key);

  /// Throws ConfigError at `at`'s line (the section's when `at` has none).
  [[noreturn]] void fail(const YAML::Node& at, const std::string& key, const std::string& why) const;
  /// Throws ConfigError at the line of `key` in this section (the section's when absent).
  [[noreturn]] void failAt(const std::string& key, const std::string& why) const;

  std::string dotted(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

  /// The raw node of `key` (marks kept), marking it known.
  YAML::Node child(const std::string& key);

  /// A scalar into `out` (bool, integer, floating point or std::string); absent or null keeps it.
  template <typename T>
  void get(const std::string& key, T& out) {
    const YAML::Node n = child(key);
    if (!n || n.IsNull()) return;
    if (!n.IsScalar()) fail(n, dotted(key), "must be a scalar");
    try {
      out = n.as<T>();
    } catch (const YAML::Exception&) {
      fail(n, dotted(key), "wrong type: '" + n.Scalar() + "' is not a valid " + typeName<T>());
    }
  }

  /// A string scalar turned into `out` by `convert` (which throws std::invalid_argument).
  template <typename T, typename F>
  void getAs(const std::string& key, T& out, F&& convert) {
    std::string text;
    const YAML::Node n = child(key);
    get(key, text);
    if (!n || n.IsNull()) return;
    try {
      out = convert(text);
    } catch (const std::invalid_argument& e) {
      fail(n, dotted(key), e.what());
    }
  }

  /// [x, y, z].
  void getVector3(const std::string& key, Eigen::Vector3d& out);
  /// A list of [a, b] pairs; `present` says whether the key was given.
  void getPoints2(const std::string& key, std::vector<Eigen::Vector2d>& out, bool& present);
  /// A list of numbers; `present` says whether the key was given.
  void getNumbers(const std::string& key, std::vector<double>& out, bool& present);

  /// Rejects the keys never asked for, with the nearest known key and the list of known ones.
  void finish() const;

  /// Runs `validate` (an options struct's validate(), which throws std::invalid_argument
  /// "Struct.field: why" or "field: why") and reports a failure as a ConfigError naming
  /// `section.field` at the field's line when it is in this section, else at the section's.
  template <typename F>
  void validated(const std::string& section, F&& validate) const {
    try {
      validate();
    } catch (const std::invalid_argument& e) {
      failValidation(section, e.what());
    }
  }

  const YAML::Node& node() const { return node_; }
  const std::string& source() const { return source_; }
  const std::string& prefix() const { return prefix_; }

 private:
  [[noreturn]] void failValidation(const std::string& section, const std::string& what) const;
  template <typename T>
  static const char* typeName() {
    if constexpr (std::is_same_v<T, bool>) return "boolean (true/false)";
    else if constexpr (std::is_integral_v<T>) return "integer";
    else if constexpr (std::is_floating_point_v<T>) return "number";
    else return "string";
  }
  YAML::Node node_;
  YAML::Node located_;  ///< the nearest node with a mark: this section or an enclosing one
  std::string prefix_;
  std::string source_;
  std::set<std::string> used_;
};

}  // namespace tamar::config
