// Input of the LongFunctions.ScriptFindsTheLongOnes test (tools/long-functions --max 5): the
// long ones are found through braces in strings, comments and literals; the short ones are not.
#include <string>

namespace fixture {

struct Holder {
  int x_{1};
  Holder() : x_{2} {}  // short
  explicit Holder(int v) : x_{v} {
    x_ += 1;
    x_ += 2;
    x_ += 3;
    x_ += 4;
  }
  int longInline() const {
    int a = 1'000'000;  // digit separators are not character literals
    const char* s = "}}}";
    char c = '{';
    a += c + s[0];
    return a;
  }
};

int longFree(int n) {
  /* } } } */
  auto lambda = [](int v) {
    return v * 2;
  };
  int total = 0;
  for (int i = 0; i < n; ++i) total += lambda(i);
  return total;
}

int shortFree() { return 0; }

}  // namespace fixture
