// truth.json (contract.md): {"runs": {RUN: {NAME: value, ...}}} with the 21
// names in SI units, after them the extended terms simulated (contract.md
// "Extensions": gyro_gsens_ij, acc_k2_i, acc_lever_i_m_j, time_offset_s;
// each group whole or absent), plus the extension {"attitudes": {RUN:
// {STEP: L}}} with L as three rows, and (issue 17) {"thermal":
// {"reference_c": T0, "degree": d, "parameters": {P: p0, P_tc1: c1, ...}}}:
// the unit's thermal polynomials (src/model/thermal.h), every name up to the
// degree.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"

namespace simucal {

namespace {

using Json = nlohmann::json;
using OrderedJson = nlohmann::ordered_json;

// nlohmann's message without its "[json.exception.NAME.ID] " prefix.
std::string StripPrefix(const std::string& what) {
  const size_t close = what.find("] ");
  return what.rfind("[json.exception.", 0) == 0 && close != std::string::npos
             ? what.substr(close + 2)
             : what;
}

void ExpectObject(const Json& j, const std::string& path, const std::string& what) {
  if (!j.is_object()) throw InputError(path, 0, what + " must be an object");
}

Mat3<double> ReadMatrix(const Json& j, const std::string& path, const std::string& what) {
  Mat3<double> m;
  const bool rows_ok = j.is_array() && j.size() == 3 &&
                       std::all_of(j.begin(), j.end(), [](const Json& row) {
                         return row.is_array() && row.size() == 3 &&
                                std::all_of(row.begin(), row.end(),
                                            [](const Json& x) { return x.is_number(); });
                       });
  if (!rows_ok) throw InputError(path, 0, what + " must be 3 rows of 3 numbers");
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = j[r][c].get<double>();
  }
  return m;
}

}  // namespace

Truth ReadTruthJson(const std::string& path) {
  const FileContents file(path);
  const std::string_view text = file.view();
  Json root;
  try {
    root = Json::parse(text);
  } catch (const Json::parse_error& e) {
    const size_t end = std::min(e.byte, text.size());
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + end, '\n'));
    throw InputError(path, line, "JSON " + StripPrefix(e.what()));
  } catch (const Json::out_of_range& e) {
    // A number beyond the range of a double: nlohmann gives no position.
    throw InputError(path, 0, "JSON " + StripPrefix(e.what()));
  }
  ExpectObject(root, path, "the top level");
  const auto runs = root.find("runs");
  if (runs == root.end()) throw InputError(path, 0, "missing 'runs'");
  ExpectObject(*runs, path, "'runs'");
  Truth truth;
  for (const auto& [run, params] : runs->items()) {
    const std::string where = "run '" + run + "': ";
    ExpectObject(params, path, where + "the parameters");
    Params& p = truth.runs[run].params;
    for (int i = 0; i < kNumParams; ++i) {
      const std::string name = ParamTable()[i].name;
      const auto it = params.find(name);
      if (it == params.end()) throw InputError(path, 0, where + "missing parameter '" + name + "'");
      if (!it->is_number()) throw InputError(path, 0, where + "'" + name + "' is not a number");
      ParamRef(p, i) = it->get<double>();
    }
    std::string missing;
    std::string not_number;
    const auto& run_params = params;  // a structured binding cannot be captured in C++17 (clang refuses)
    truth.runs[run].extended = ExtendedFromNames(
        [&](const char* name) -> std::optional<double> {
          const auto it = run_params.find(name);
          if (it == run_params.end()) return std::nullopt;
          if (!it->is_number() && not_number.empty()) not_number = name;
          return it->is_number() ? it->get<double>() : 0.0;
        },
        &missing);
    if (!not_number.empty()) throw InputError(path, 0, where + "'" + not_number + "' is not a number");
    if (!missing.empty()) {
      throw InputError(path, 0, where + "missing parameter '" + missing + "' (an extended term's group is given whole)");
    }
  }
  const auto thermal = root.find("thermal");
  if (thermal != root.end()) {
    ExpectObject(*thermal, path, "'thermal'");
    auto number = [&](const Json& j, const std::string& key, const std::string& where) {
      const auto it = j.find(key);
      if (it == j.end()) throw InputError(path, 0, where + "missing '" + key + "'");
      if (!it->is_number()) throw InputError(path, 0, where + "'" + key + "' is not a number");
      return it->get<double>();
    };
    ThermalParams th;
    th.reference_c = number(*thermal, "reference_c", "thermal: ");
    const double degree = number(*thermal, "degree", "thermal: ");
    if (!(degree >= 0 && degree <= kMaxThermalDegree && degree == std::floor(degree))) {
      throw InputError(path, 0, "thermal: 'degree' must be 0, 1, 2 or 3");
    }
    th.degree = static_cast<int>(degree);
    const auto params = thermal->find("parameters");
    if (params == thermal->end()) throw InputError(path, 0, "thermal: missing 'parameters'");
    ExpectObject(*params, path, "thermal: 'parameters'");
    for (int i = 0; i < kNumParams; ++i) {
      for (int k = 0; k <= th.degree; ++k) {
        ParamRef(k == 0 ? th.p0 : th.tc[k - 1], i) = number(*params, ThermalCoefficientName(i, k), "thermal: ");
      }
    }
    // The gyro biases' rate term (absent: none), all three axes or none.
    if (params->contains("gyro_bias_x_tdot")) {
      for (int a = 0; a < 3; ++a) th.gyro_bias_tdot[a] = number(*params, ThermalTdotName(a), "thermal: ");
    }
    truth.thermal = th;
  }
  const auto attitudes = root.find("attitudes");
  if (attitudes != root.end()) {
    ExpectObject(*attitudes, path, "'attitudes'");
    for (const auto& [run, steps] : attitudes->items()) {
      ExpectObject(steps, path, "attitudes of run '" + run + "'");
      for (const auto& [step, m] : steps.items()) {
        truth.runs[run].attitudes[step] =
            ReadMatrix(m, path, "attitude '" + step + "' of run '" + run + "'");
      }
    }
  }
  return truth;
}

void WriteTruthJson(const Truth& truth, const std::string& path) {
  OrderedJson runs = OrderedJson::object();
  OrderedJson attitudes = OrderedJson::object();
  for (const auto& [run, rt] : truth.runs) {
    OrderedJson params = OrderedJson::object();
    for (int i = 0; i < kNumParams; ++i) {
      const double value = ParamValue(rt.params, i);
      if (!std::isfinite(value)) {
        throw InputError(path, 0,
                         "cannot write run '" + run + "': " + ParamTable()[i].name +
                             " is not finite");
      }
      params[ParamTable()[i].name] = value;
    }
    for (int i = 0; i < kNumExtParams; ++i) {
      const ExtParamInfo& info = ExtendedParamTable()[i];
      if (!rt.extended.Has(info.group)) continue;
      if (!std::isfinite(rt.extended.At(i))) {
        throw InputError(path, 0, "cannot write run '" + run + "': " + info.name + " is not finite");
      }
      params[info.name] = rt.extended.At(i);
    }
    runs[run] = params;
    if (rt.attitudes.empty()) continue;
    OrderedJson steps = OrderedJson::object();
    for (const auto& [step, l] : rt.attitudes) {
      OrderedJson rows = OrderedJson::array();
      if (!l.allFinite()) {
        throw InputError(path, 0,
                         "cannot write run '" + run + "': attitude '" + step + "' is not finite");
      }
      for (int r = 0; r < 3; ++r) rows.push_back({l(r, 0), l(r, 1), l(r, 2)});
      steps[step] = rows;
    }
    attitudes[run] = steps;
  }
  OrderedJson root = OrderedJson::object();
  root["runs"] = runs;
  if (!attitudes.empty()) root["attitudes"] = attitudes;
  if (truth.thermal) {
    const ThermalParams& th = *truth.thermal;
    OrderedJson params = OrderedJson::object();
    for (int i = 0; i < kNumParams; ++i) {
      for (int k = 0; k <= th.degree; ++k) {
        const double value = ParamValue(k == 0 ? th.p0 : th.tc[k - 1], i);
        if (!std::isfinite(value)) throw InputError(path, 0, "cannot write thermal: " + ThermalCoefficientName(i, k) + " is not finite");
        params[ThermalCoefficientName(i, k)] = value;
      }
    }
    if (th.gyro_bias_tdot != Vec3<double>::Zero()) {
      for (int a = 0; a < 3; ++a) {
        if (!std::isfinite(th.gyro_bias_tdot[a])) throw InputError(path, 0, "cannot write thermal: " + ThermalTdotName(a) + " is not finite");
        params[ThermalTdotName(a)] = th.gyro_bias_tdot[a];
      }
    }
    root["thermal"] = {{"reference_c", th.reference_c}, {"degree", th.degree}, {"parameters", params}};
  }
  std::string text;
  try {
    text = root.dump(2) + "\n";
  } catch (const OrderedJson::exception& e) {
    throw InputError(path, 0, "cannot write: " + StripPrefix(e.what()));
  }
  WriteFileAtomic(path, text);
}

}  // namespace simucal
