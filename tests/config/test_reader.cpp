// The one strict YAML reader: defaults survive absent keys, unknown keys are refused with the
// nearest known one, wrong types and validate() failures name the dotted key, and every error
// names the file and the true line of the offending node (a sub-section's own line, or its
// parent's when it has none).
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "tamar/config/reader.hpp"

namespace {

using tamar::config::ConfigError;
using tamar::config::Reader;

struct Options {
  double speed_mps = 1.5;
  int count = 3;
  bool on = true;
  std::string mode = "fast";
  double inner_m = 2.0;
  void validate() const {
    if (!(speed_mps > 0)) throw std::invalid_argument("Options.speed_mps: must be > 0");
    if (!(inner_m < 10)) throw std::invalid_argument("inner.inner_m: must be < 10");
  }
};

Options read(const std::string& text) {
  Options o;
  Reader r(YAML::Load(text), "part", "f.yaml");
  r.get("speed_mps", o.speed_mps);
  r.get("count", o.count);
  r.get("on", o.on);
  r.getAs("mode", o.mode, [](const std::string& s) {
    if (s != "fast" && s != "slow") throw std::invalid_argument("'" + s + "' is not fast or slow");
    return s;
  });
  {
    Reader inner(r, "inner");
    inner.get("inner_m", o.inner_m);
    inner.finish();
    inner.validated("part.inner", [&] {
      if (!(o.inner_m < 10)) throw std::invalid_argument("inner_m: must be < 10");
    });
  }
  r.finish();
  r.validated("part", [&] { o.validate(); });
  return o;
}

std::string errorOf(const std::string& text) {
  try {
    read(text);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ConfigReader, AbsentKeysKeepTheDefaultsAndGivenOnesAreRead) {
  const Options d = read("{}");
  EXPECT_EQ(d.speed_mps, 1.5);
  EXPECT_EQ(d.count, 3);
  EXPECT_EQ(read("").mode, "fast");  // a null section is an empty one
  const Options o = read("speed_mps: 2.5\ncount: 7\non: false\nmode: slow\ninner: {inner_m: 4}\n");
  EXPECT_EQ(o.speed_mps, 2.5);
  EXPECT_EQ(o.count, 7);
  EXPECT_FALSE(o.on);
  EXPECT_EQ(o.mode, "slow");
  EXPECT_EQ(o.inner_m, 4.0);
}

TEST(ConfigReader, UnknownKeyNamesFileTrueLineAndTheNearestKey) {
  const std::string e = errorOf("speed_mps: 2\ncount: 1\n\n# a comment\nspeed_mp: 3\n");
  EXPECT_NE(e.find("f.yaml:5: key 'part.speed_mp': unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'part.speed_mps'"), std::string::npos) << e;
  const std::string nested = errorOf("count: 1\ninner:\n  inner_m: 3\n  innr_m: 4\n");
  EXPECT_NE(nested.find("f.yaml:4: key 'part.inner.innr_m'"), std::string::npos) << nested;
}

TEST(ConfigReader, WrongTypesAndConversionsNameTheKeyAtItsLine) {
  const std::string t = errorOf("count: 1\nspeed_mps: fast\n");
  EXPECT_NE(t.find("f.yaml:2: key 'part.speed_mps': wrong type"), std::string::npos) << t;
  EXPECT_NE(t.find("not a valid number"), std::string::npos) << t;
  const std::string m = errorOf("\nmode: medium\n");
  EXPECT_NE(m.find("f.yaml:2: key 'part.mode': 'medium' is not fast or slow"), std::string::npos) << m;
  EXPECT_NE(errorOf("speed_mps: [1, 2]\n").find("must be a scalar"), std::string::npos);
  EXPECT_NE(errorOf("[1, 2]\n").find("must be a mapping"), std::string::npos);
}

TEST(ConfigReader, ValidationFailuresPointAtTheFieldsLine) {
  const std::string v = errorOf("count: 1\non: true\nspeed_mps: -1\n");
  EXPECT_NE(v.find("f.yaml:3: key 'part.speed_mps': must be > 0"), std::string::npos) << v;
  const std::string n = errorOf("count: 1\ninner:\n  inner_m: 12\n");
  EXPECT_NE(n.find("f.yaml:3: key 'part.inner.inner_m': must be < 10"), std::string::npos) << n;
}

TEST(ConfigReader, NodesWithoutMarksFallBackToTheEnclosingSection) {
  YAML::Node root = YAML::Load("count: 1\ninner:\n  inner_m: 1\n");
  root["inner"]["bogus"] = 1;  // added in code (like an override): no mark of its own
  std::string e;
  try {
    Reader r(root, "part", "g.yaml");
    Reader inner(r, "inner");
    double inner_m = 0.0;
    inner.get("inner_m", inner_m);
    inner.finish();
  } catch (const ConfigError& x) {
    e = x.what();
  }
  EXPECT_NE(e.find("g.yaml:3: "), std::string::npos) << e;  // the section's line (it starts on line 3)
  EXPECT_NE(e.find("key 'part.inner.bogus': unknown key"), std::string::npos) << e;
}

TEST(ConfigReader, LocationNamesTheFileAloneWithoutAMark) {
  EXPECT_EQ(tamar::config::location("x.yaml", YAML::Node()), "x.yaml");
  EXPECT_EQ(tamar::config::location("x.yaml", YAML::Load("a: 1\nb: 2\n")["b"]), "x.yaml:2");
  EXPECT_EQ(tamar::config::location("x.yaml + overrides", YAML::Load("a: 1\nb: 2\n")["b"]), "x.yaml:2 + overrides");
}

}  // namespace
