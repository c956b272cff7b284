#include "procedures/store/coefficient_files.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "devices/atomic_file.hpp"
#include "devices/config/yaml_node.hpp"
#include "devices/input_error.hpp"
#include "devices/text.hpp"
#include "devices/text_file.hpp"

namespace procedures {
namespace {

namespace fs = std::filesystem;
using devices::config::YamlNode;

constexpr std::string_view coefficients_format = "bench-coefficients";
// Version 2 adds a slope set's air domain (air_min_c, air_max_c), version 3 the triad kinds,
// version 4 the slope sets of the warm-up left (their time constants, ambients and each axis'
// ambient terms); older files still read.
constexpr int coefficients_version = 4;

enum class FileType { yaml, json };

std::optional<FileType> file_type(const fs::path& file) {
  const std::string extension = file.extension().string();
  if (extension == ".yaml" || extension == ".yml") return FileType::yaml;
  if (extension == ".json") return FileType::json;
  return std::nullopt;
}

// 17 significant digits are enough to give back every double exactly.
std::string exact_text(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value,
                                    std::chars_format::general, 17);
  return std::string(buffer.data(), result.ptr);
}

std::string yaml_text(const std::vector<CoefficientSet>& sets) {
  YAML::Emitter out;
  out << YAML::Comment("Accelerometer coefficients of the bench (docs/store.md)");
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << std::string(coefficients_format);
  out << YAML::Key << "version" << YAML::Value << coefficients_version;
  out << YAML::Key << "sets" << YAML::Value << YAML::BeginSeq;
  for (const CoefficientSet& set : sets) {
    out << YAML::BeginMap;
    // Quoted: a serial such as 0012 or null must come back as the same text.
    out << YAML::Key << "imu_serial" << YAML::Value << YAML::DoubleQuoted << set.imu_serial;
    out << YAML::Key << "kind" << YAML::Value << to_string(set.kind);
    out << YAML::Key << "source" << YAML::Value << YAML::DoubleQuoted << set.source;
    if (!std::isnan(set.air_min_c)) {
      out << YAML::Key << "air_min_c" << YAML::Value << exact_text(set.air_min_c);
      out << YAML::Key << "air_max_c" << YAML::Value << exact_text(set.air_max_c);
    }
    const bool warmup = has_warmup_argument(set);
    if (warmup) {
      out << YAML::Key << "on_tau_s" << YAML::Value << exact_text(set.thermal.on_tau_s);
      out << YAML::Key << "off_tau_s" << YAML::Value << exact_text(set.thermal.off_tau_s);
      out << YAML::Key << "ambient_ref_c" << YAML::Value << exact_text(set.ambient_ref_c);
      out << YAML::Key << "ambient_min_c" << YAML::Value << exact_text(set.ambient_min_c);
      out << YAML::Key << "ambient_max_c" << YAML::Value << exact_text(set.ambient_max_c);
    }
    out << YAML::Key << "axes" << YAML::Value << YAML::BeginSeq;
    for (const AxisCoefficients& axis : set.axes) {
      const alignment::Cubic& c = axis.cubic;
      out << YAML::BeginMap;
      out << YAML::Key << "axis" << YAML::Value << axis_names[axis.axis];
      if (is_triad(set.kind)) {
        const TriadRow& t = axis.triad;
        const auto triple = [&](const char* key, const double(&v)[3]) {
          out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
          for (const double x : v)
            out << exact_text(x);
          out << YAML::EndSeq;
        };
        out << YAML::Key << "bias" << YAML::Value << exact_text(t.bias);
        triple("k", t.k);
        out << YAML::Key << "bias_sigma" << YAML::Value << exact_text(t.bias_sigma);
        triple("k_sigma", t.k_sigma);
        out << YAML::Key << "rms_residual" << YAML::Value << exact_text(t.rms_residual);
        out << YAML::Key << "max_residual" << YAML::Value << exact_text(t.max_residual);
        out << YAML::EndMap;
        continue;
      }
      out << YAML::Key << "k" << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (const double k : c.k)
        out << exact_text(k);
      out << YAML::EndSeq;
      out << YAML::Key << "x_min_c" << YAML::Value << exact_text(c.x_min);
      out << YAML::Key << "x_max_c" << YAML::Value << exact_text(c.x_max);
      out << YAML::Key << "rms_residual_mps2" << YAML::Value << exact_text(c.rms_residual);
      out << YAML::Key << "max_residual_mps2" << YAML::Value << exact_text(c.max_residual);
      out << YAML::Key << "points" << YAML::Value << c.points;
      if (warmup) {
        out << YAML::Key << "ambient_k" << YAML::Value << YAML::Flow << YAML::BeginSeq;
        for (const double k : axis.ambient_k)
          out << exact_text(k);
        out << YAML::EndSeq;
      }
      out << YAML::EndMap;
    }
    out << YAML::EndSeq << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  if (!out.good()) throw std::runtime_error("YAML emitter: " + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

std::string json_text(const std::vector<CoefficientSet>& sets) {
  // ordered_json keeps the keys in the order of the YAML form.
  nlohmann::ordered_json root;
  root["format"] = std::string(coefficients_format);
  root["version"] = coefficients_version;
  root["sets"] = nlohmann::ordered_json::array();
  for (const CoefficientSet& set : sets) {
    nlohmann::ordered_json item;
    item["imu_serial"] = set.imu_serial;
    item["kind"] = to_string(set.kind);
    item["source"] = set.source;
    if (!std::isnan(set.air_min_c)) {
      item["air_min_c"] = set.air_min_c;
      item["air_max_c"] = set.air_max_c;
    }
    const bool warmup = has_warmup_argument(set);
    if (warmup) {
      item["on_tau_s"] = set.thermal.on_tau_s;
      item["off_tau_s"] = set.thermal.off_tau_s;
      item["ambient_ref_c"] = set.ambient_ref_c;
      item["ambient_min_c"] = set.ambient_min_c;
      item["ambient_max_c"] = set.ambient_max_c;
    }
    item["axes"] = nlohmann::ordered_json::array();
    for (const AxisCoefficients& axis : set.axes) {
      const alignment::Cubic& c = axis.cubic;
      nlohmann::ordered_json a;
      a["axis"] = axis_names[axis.axis];
      if (is_triad(set.kind)) {
        const TriadRow& t = axis.triad;
        a["bias"] = t.bias;
        a["k"] = t.k;
        a["bias_sigma"] = t.bias_sigma;
        a["k_sigma"] = t.k_sigma;
        a["rms_residual"] = t.rms_residual;
        a["max_residual"] = t.max_residual;
        item["axes"].push_back(std::move(a));
        continue;
      }
      a["k"] = c.k;
      a["x_min_c"] = c.x_min;
      a["x_max_c"] = c.x_max;
      a["rms_residual_mps2"] = c.rms_residual;
      a["max_residual_mps2"] = c.max_residual;
      a["points"] = c.points;
      if (warmup) a["ambient_k"] = axis.ambient_k;
      item["axes"].push_back(std::move(a));
    }
    root["sets"].push_back(std::move(item));
  }
  // nlohmann writes the shortest text that reads back as the same double.
  // Text stored before it was checked may hold invalid UTF-8: replaced, never thrown.
  return root.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

// Three numbers at `key` of `node`.
void read_triple(const YamlNode& node, const char* key, double (&out)[3]) {
  const YamlNode list = node[key];
  const std::vector<YamlNode> items = list.items();
  if (items.size() != 3) list.fail("expected three numbers (x, y, z)");
  for (std::size_t i = 0; i < 3; ++i)
    out[i] = items[i].as_double();
}

AxisCoefficients read_axis(const YamlNode& node, bool triad, std::array<bool, 3>& seen) {
  if (triad) {
    node.allow_only({"axis", "bias", "k", "bias_sigma", "k_sigma", "rms_residual", "max_residual"});
  } else {
    node.allow_only({"axis", "k", "x_min_c", "x_max_c", "rms_residual_mps2", "max_residual_mps2",
                     "points", "ambient_k"});
  }
  AxisCoefficients a;
  const YamlNode name = node["axis"];
  const auto it = std::find(axis_names.begin(), axis_names.end(), name.as_string());
  if (it == axis_names.end()) name.fail("expected x, y or z");
  a.axis = static_cast<std::size_t>(it - axis_names.begin());
  if (seen[a.axis]) name.fail("axis given twice");
  seen[a.axis] = true;
  if (triad) {
    a.triad.bias = node["bias"].as_double();
    read_triple(node, "k", a.triad.k);
    a.triad.bias_sigma = node["bias_sigma"].as_double();
    read_triple(node, "k_sigma", a.triad.k_sigma);
    a.triad.rms_residual = node["rms_residual"].as_double();
    a.triad.max_residual = node["max_residual"].as_double();
    return a;
  }
  const YamlNode k = node["k"];
  const std::vector<YamlNode> ks = k.items();
  if (ks.size() != a.cubic.k.size()) k.fail("expected the four coefficients k0..k3");
  for (std::size_t i = 0; i < ks.size(); ++i)
    a.cubic.k[i] = ks[i].as_double();
  a.cubic.x_min = node["x_min_c"].as_double();
  a.cubic.x_max = node["x_max_c"].as_double();
  a.cubic.rms_residual = node["rms_residual_mps2"].as_double();
  a.cubic.max_residual = node["max_residual_mps2"].as_double();
  a.cubic.points =
      static_cast<std::size_t>(node["points"].as_int(0, std::numeric_limits<std::int64_t>::max()));
  if (node.optional("ambient_k")) read_triple(node, "ambient_k", a.ambient_k);
  return a;
}

// A set of a file of format version `version`.
CoefficientSet read_set(const YamlNode& node, int version) {
  node.allow_only({"imu_serial", "kind", "source", "air_min_c", "air_max_c", "on_tau_s",
                   "off_tau_s", "ambient_ref_c", "ambient_min_c", "ambient_max_c", "axes"});
  CoefficientSet set;
  const YamlNode serial = node["imu_serial"];
  set.imu_serial = serial.as_string();
  if (const auto fault = devices::serial_fault(set.imu_serial)) serial.fail(*fault);
  const YamlNode kind = node["kind"];
  const std::optional<CoefficientKind> parsed = from_name<CoefficientKind>(kind.as_string());
  if (!parsed) kind.fail("expected " + known_names<CoefficientKind>());
  set.kind = *parsed;
  // A key its version did not have is not of that version's files: the file is not what it says.
  if (is_triad(set.kind) && version < 3) {
    kind.fail(std::string(to_string(set.kind)) +
              " sets came with version 3; this file is version " + std::to_string(version));
  }
  set.source = node["source"].as_string();
  if (const auto lo = node.optional("air_min_c"); lo && version < 2) {
    lo->fail("the air domain came with version 2; this file is version " + std::to_string(version));
  }
  if (const auto lo = node.optional("air_min_c")) {
    set.air_min_c = lo->as_double();
    set.air_max_c = node["air_max_c"].as_double();
    if (!(set.air_min_c <= set.air_max_c)) lo->fail("is above air_max_c");
  }
  if (const auto on = node.optional("on_tau_s")) {
    if (version < 4) {
      on->fail("the warm-up sets came with version 4; this file is version " +
               std::to_string(version));
    }
    if (set.kind != CoefficientKind::slope) on->fail("only a slope set has time constants");
    set.thermal.on_tau_s = on->as_double();
    set.thermal.off_tau_s = node["off_tau_s"].as_double();
    set.ambient_ref_c = node["ambient_ref_c"].as_double();
    set.ambient_min_c = node["ambient_min_c"].as_double();
    set.ambient_max_c = node["ambient_max_c"].as_double();
  }
  const YamlNode axes = node["axes"];
  std::array<bool, 3> seen{};
  for (const YamlNode& item : axes.items())
    set.axes.push_back(read_axis(item, is_triad(set.kind), seen));
  if (set.axes.size() != seen.size()) axes.fail("expected the three axes x, y and z");
  // Refused here as the store would refuse it, as a fit would never have made it.
  try {
    check_coefficients(set);
  } catch (const std::invalid_argument& e) {
    node.fail(e.what());
  }
  return set;
}

std::vector<CoefficientSet> read_sets(const YamlNode& root) {
  root.allow_only({"format", "version", "sets"});
  const YamlNode format = root["format"];
  if (format.as_string() != coefficients_format) {
    format.fail("expected '" + std::string(coefficients_format) + "': not a coefficients file");
  }
  const YamlNode version = root["version"];
  const auto number = static_cast<int>(version.as_int(1, std::numeric_limits<int>::max()));
  if (number > coefficients_version) {
    version.fail("this build reads versions 1 to " + std::to_string(coefficients_version));
  }
  const YamlNode list = root["sets"];
  std::vector<CoefficientSet> sets;
  for (const YamlNode& item : list.items())
    sets.push_back(read_set(item, number));
  // An import of nothing would say nothing: the file is not what its writer meant.
  if (sets.empty()) list.fail("holds no sets (a coefficients file has at least one)");
  return sets;
}

}  // namespace

void export_coefficients(const std::vector<CoefficientSet>& sets, const fs::path& file) {
  const std::optional<FileType> type = file_type(file);
  if (!type) {
    throw std::runtime_error(file.string() + ": unknown extension (expected .yaml, .yml or .json)");
  }
  for (const CoefficientSet& set : sets)
    check_coefficients(set);
  std::string text;
  try {
    text = *type == FileType::yaml ? yaml_text(sets) : json_text(sets);
  } catch (const nlohmann::json::exception& e) {
    // Text that is not UTF-8 (a serial, a source) cannot be written as JSON.
    throw std::runtime_error(file.string() + ": " + e.what());
  }
  devices::write_file_atomically(file, text, "export_coefficients");
}

std::vector<CoefficientSet> import_coefficients(const fs::path& file) {
  return import_coefficients(file, devices::read_text_file(file));
}

std::vector<CoefficientSet> import_coefficients(const fs::path& file, const std::string& text) {
  const std::optional<FileType> type = file_type(file);
  if (!type) {
    throw devices::InputError(file.string(), "",
                              "unknown extension (expected .yaml, .yml or .json)");
  }
  // JSON is YAML's flow style: one reader serves both, and its errors name file:line:key.
  std::vector<CoefficientSet> sets = read_sets(devices::config::parse_yaml(file.string(), text));
  for (CoefficientSet& set : sets) {
    // The fit's own provenance stays beside the file it came in.
    set.source = set.source.empty() ? file.string() : file.string() + " (" + set.source + ")";
    set.campaign_id = 0;
  }
  return sets;
}

}  // namespace procedures
