// Typed access to the nodes of a YAML file (yaml-cpp); every failure is an
// InputError naming the file, the line and the key. Shared by the readers
// of campaign.yaml, plan.yaml, unit.yaml and target.yaml.
#pragma once

#include <algorithm>
#include <array>
#include <cctype>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glog/logging.h>
#include <yaml-cpp/yaml.h>

#include "src/data/campaign.h"
#include "src/base/error.h"
#include "src/data/io/file_util.h"

namespace simucal {

// 1-based line of a node; 0 for a missing one.
inline int LineOf(const YAML::Node& n) {
  if (!n.IsDefined()) return 0;
  const int line = n.Mark().line;
  return line < 0 ? 0 : line + 1;
}

// Typed access to the nodes of one file; every failure names the file, the
// line and the key.
class YamlReader {
 public:
  explicit YamlReader(const std::string& path) : path_(path) {}

  // The document; throws for a syntax error or when it is not a map.
  YAML::Node Load(std::string_view text, const char* expected) const {
    YAML::Node root;
    try {
      root = YAML::Load(std::string(text));
    } catch (const YAML::ParserException& e) {
      throw InputError(path_, e.mark.line + 1, "YAML syntax error: " + e.msg);
    }
    if (root.IsNull()) throw InputError(path_, 0, std::string("empty file; expected ") + expected);
    if (!root.IsMap()) Fail(root, std::string("expected a map of ") + expected);
    RejectDuplicateKeys(root, "");  // "": the root's keys are named as they are
    return root;
  }

  // A key given twice in one map, anywhere in the document: yaml-cpp keeps
  // both and a lookup finds the first, an iteration both, so one of the two
  // values would be dropped without a word (the readers do both).
  void RejectDuplicateKeys(const YAML::Node& node, const std::string& path) const;

  // Prefix of every message from now on (e.g. "step 'S1R1': ").
  void set_context(const std::string& context) { context_ = context; }

  [[noreturn]] void Fail(const YAML::Node& at, const std::string& msg) const {
    throw InputError(path_, LineOf(at), context_ + msg);
  }

  // map[key], undefined when absent; map must be a map.
  YAML::Node Get(const YAML::Node& map, const std::string& key) const {
    CHECK(map.IsMap());
    return map[key];
  }

  YAML::Node Require(const YAML::Node& map, const std::string& key, const std::string& name) const {
    YAML::Node n = Get(map, key);
    if (!n.IsDefined()) Fail(map, "missing required key '" + name + "'");
    return n;
  }

  // A map value; name is the key's path for messages ("imu.noise").
  YAML::Node RequireMap(const YAML::Node& map, const std::string& key,
                        const std::string& name) const {
    YAML::Node n = Require(map, key, name);
    if (!n.IsMap()) Fail(n, name + ": expected a map");
    return n;
  }

  std::string String(const YAML::Node& n, const std::string& name) const {
    if (!n.IsScalar()) Fail(n, name + ": expected a single value");
    return n.Scalar();
  }

  double Number(const YAML::Node& n, const std::string& name) const {
    if (!n.IsScalar()) Fail(n, name + ": expected a number");
    const std::string& text = n.Scalar();
    double value = 0.0;
    NumberStatus status = ParseNumber(text, &value);
    if (status == NumberStatus::kNotANumber && IsYamlNonFinite(text)) {
      status = NumberStatus::kNotFinite;
    }
    if (status != NumberStatus::kOk) Fail(n, name + ": " + DescribeNumberError(text, status));
    return value;
  }

  double NonNegative(const YAML::Node& n, const std::string& name) const {
    const double v = Number(n, name);
    if (v < 0.0) Fail(n, name + ": must not be negative (" + n.Scalar() + ")");
    return v;
  }

  // A positive number; what (optional) says what it is, after the error.
  double Positive(const YAML::Node& n, const std::string& name, const std::string& what = "") const {
    const double v = Number(n, name);
    if (!(v > 0.0)) {
      Fail(n, name + ": must be positive (" + n.Scalar() + ")" + (what.empty() ? "" : ": " + what));
    }
    return v;
  }

  std::optional<double> OptionalNumber(const YAML::Node& map, const std::string& key,
                                       const std::string& name) const {
    const YAML::Node n = Get(map, key);
    if (!n.IsDefined()) return std::nullopt;
    return Number(n, name);
  }

  // Every key of map must be one of known: an unknown key throws at its
  // line, "unknown key 'PREFIXkey'" with the nearest known key ("did you
  // mean PREFIXnear?", NearestKey) or else the known keys listed. prefix
  // names the block ("imu.noise."); where ("" or " in step 'S1'") follows
  // the key in the message.
  void RejectUnknownKeys(const YAML::Node& map, const std::vector<std::string>& known, const std::string& prefix,
                         const std::string& where = "") const;

  std::array<double, 3> Vector3(const YAML::Node& n, const std::string& name) const {
    if (!n.IsSequence() || n.size() != 3) {
      Fail(n, name + ": expected a sequence of 3 numbers" +
                  (n.IsSequence() ? ", found " + std::to_string(n.size()) : std::string()));
    }
    std::array<double, 3> v;
    for (size_t i = 0; i < 3; ++i) v[i] = Number(n[i], name + "[" + std::to_string(i) + "]");
    return v;
  }

 private:
  // YAML's .inf, -.inf, .nan in any case.
  static bool IsYamlNonFinite(std::string text) {
    std::transform(text.begin(), text.end(), text.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (!text.empty() && (text[0] == '+' || text[0] == '-')) text.erase(0, 1);
    return text == ".inf" || text == ".nan";
  }

  const std::string& path_;
  std::string context_;
};

// The known key closest to key by edit distance (letters compared without
// case; an insertion, deletion, substitution or swap of neighbours costs
// 1), or "" when even the closest needs more than a third of the key's
// letters changed (at least 1, at most 3 edits): a typo, not another word.
std::string NearestKey(const std::string& key, const std::vector<std::string>& known);

// imu.expected of campaign.yaml, and the same block of unit.yaml: every key
// required, none negative; `prefix` names the block in messages.
ExpectedMagnitudes ReadExpectedMagnitudes(const YamlReader& r, const YAML::Node& n, const std::string& prefix);
// arw_deg_sqrt_h and vrw_mps_sqrt_h, both required, not negative.
NoiseSpec ReadNoiseSpec(const YamlReader& r, const YAML::Node& n, const std::string& prefix);
// bias_instability of unit.yaml and campaign.yaml imu.bias_instability:
// acc_ug and gyro_deg_h optional, not negative (0: none), tau_s required,
// positive.
BiasInstabilitySpec ReadBiasInstability(const YamlReader& r, const YAML::Node& n, const std::string& prefix);

}  // namespace simucal
