// One helper for every strict YAML reader (scenario, scene:, estimator:): what an unknown-key
// error adds so that the user sees the nearest known key and the whole list. Header-only.
#pragma once

#include <algorithm>
#include <cctype>
#include <string>
#include <string_view>
#include <vector>

namespace tamar::config {

/// Levenshtein distance (insertions, deletions, substitutions), case-insensitive.
inline std::size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (same ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

/// The known key nearest to `key`: the smallest edit distance, or one that contains `key` (or is
/// contained in it); empty when none is close (distance over max(2, a third of the key's length)).
inline std::string nearestKey(const std::string& key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, key.size() / 3) + 1;
  for (const auto& k : known) {
    std::size_t d = editDistance(key, k);
    if (key.size() >= 3 && (k.find(key) != std::string::npos || key.find(k) != std::string::npos))
      d = std::min<std::size_t>(d, 1);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best;
}

/// " (did you mean 'PREFIX.nearest'? known: a, b, c)" for an unknown `key` among `known`
/// (`prefix` is the section's dotted path, empty at the top level).
inline std::string unknownKeyHint(const std::string& key, std::vector<std::string> known, const std::string& prefix = "") {
  std::sort(known.begin(), known.end());
  std::string out = " (";
  if (const std::string near = nearestKey(key, known); !near.empty())
    out += "did you mean '" + (prefix.empty() ? near : prefix + "." + near) + "'? ";
  out += "known: ";
  for (std::size_t i = 0; i < known.size(); ++i) out += (i ? ", " : "") + known[i];
  return out + ")";
}

}  // namespace tamar::config
