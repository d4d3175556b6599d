// nearest_match() (mppi/config.hpp): the "did you mean" of every one-line
// error (YAML keys, plugin names, failsafe modes, parameter names).
#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

#include "mppi/config.hpp"

namespace mppi {

namespace {

std::string lower(const std::string& s) {
  std::string r = s;
  for (auto& c : r) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}
std::size_t levenshtein(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

std::string nearest_match(const std::string& word, const std::vector<std::string>& candidates) {
  if (word.empty() || candidates.empty() || word.size() > 256) return "";
  const std::string w = lower(word);
  std::string best;
  std::size_t best_d = static_cast<std::size_t>(-1);
  for (const auto& c : candidates) {
    if (c.size() > 256) continue;
    const std::size_t d = levenshtein(w, lower(c));
    if (d < best_d) { best_d = d; best = c; }
  }
  const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
  // (and fewer edits than letters: "a" is not a typo of "map")
  if (!best.empty() && best_d <= limit && best_d < word.size()) return best;
  // A prefix of a longer name ("gauss" for "gaussian").
  if (word.size() >= 3) {
    for (const auto& c : candidates) {
      if (lower(c).rfind(w, 0) == 0) return c;
    }
  }
  return "";
}

}  // namespace mppi
