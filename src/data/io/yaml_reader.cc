// The parts of YamlReader (yaml_reader.h) that are not one-liners: the
// unknown-key check every YAML reader shares and its nearest-key hint.
#include "src/data/io/yaml_reader.h"

#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

namespace simucal {

namespace {

// Optimal-string-alignment distance (Levenshtein plus the swap of two
// neighbouring letters), letters compared without case.
int EditDistance(const std::string& a, const std::string& b) {
  auto same = [](char x, char y) {
    return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
  };
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1, 0));
  for (size_t i = 0; i <= n; ++i) d[i][0] = static_cast<int>(i);
  for (size_t j = 0; j <= m; ++j) d[0][j] = static_cast<int>(j);
  for (size_t i = 1; i <= n; ++i) {
    for (size_t j = 1; j <= m; ++j) {
      const int cost = same(a[i - 1], b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && same(a[i - 1], b[j - 2]) && same(a[i - 2], b[j - 1])) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[n][m];
}

}  // namespace

std::string NearestKey(const std::string& key, const std::vector<std::string>& known) {
  const int limit = std::clamp(static_cast<int>(key.size()) / 3, 1, 3);
  std::string best;
  int best_distance = limit + 1;
  for (const std::string& k : known) {
    const int d = EditDistance(key, k);
    if (d < best_distance) best = k, best_distance = d;
  }
  return best;
}

void YamlReader::RejectDuplicateKeys(const YAML::Node& node, const std::string& path) const {
  if (node.IsSequence()) {
    for (size_t i = 0; i < node.size(); ++i) RejectDuplicateKeys(node[i], path + "[" + std::to_string(i) + "]");
    return;
  }
  if (!node.IsMap()) return;
  std::vector<std::pair<std::string, int>> seen;  // key, line
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) {
      RejectDuplicateKeys(kv.second, path);
      continue;
    }
    const std::string& key = kv.first.Scalar();
    const std::string name = path.empty() ? key : path + "." + key;
    for (const auto& [k, line] : seen) {
      if (k != key) continue;
      Fail(kv.first, "duplicate key '" + name + "' (first at line " + std::to_string(line) +
                         "): one of the two values would be dropped; keep one");
    }
    seen.emplace_back(key, LineOf(kv.first));
    RejectDuplicateKeys(kv.second, name);
  }
}

void YamlReader::RejectUnknownKeys(const YAML::Node& map, const std::vector<std::string>& known,
                                   const std::string& prefix, const std::string& where) const {
  CHECK(map.IsMap());
  for (const auto& kv : map) {
    const std::string key = String(kv.first, prefix + "key");
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    const std::string near = NearestKey(key, known);
    std::string hint;
    if (!near.empty()) {
      hint = " (did you mean " + prefix + near + "?)";
    } else {
      for (const std::string& k : known) hint += (hint.empty() ? " (known keys: " : ", ") + k;
      hint += ")";
    }
    Fail(kv.first, "unknown key '" + prefix + key + "'" + where + hint);
  }
}

}  // namespace simucal
