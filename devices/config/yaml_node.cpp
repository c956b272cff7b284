#include "devices/config/yaml_node.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "devices/input_error.hpp"

namespace devices::config {

YamlNode::YamlNode(const YAML::Node& node, std::string path,
                   std::shared_ptr<const std::string> file, int fallback_line)
    : node_(node), path_(std::move(path)), file_(std::move(file)), fallback_line_(fallback_line) {}

int YamlNode::line() const noexcept {
  const YAML::Mark mark = node_.Mark();
  return mark.line >= 0 ? mark.line + 1 : fallback_line_;
}

void YamlNode::fail(const std::string& reason) const {
  std::string location = std::to_string(line());
  if (!path_.empty()) location += ":" + path_;
  throw InputError(*file_, location, reason);
}

YamlNode YamlNode::child(const YAML::Node& node, std::string path) const {
  return YamlNode(node, std::move(path), file_, line());
}

bool YamlNode::has(std::string_view key) const {
  return node_.IsMap() && node_[std::string(key)].IsDefined();
}

YamlNode YamlNode::operator[](std::string_view key) const {
  if (!node_.IsMap()) fail("expected a map with the key '" + std::string(key) + "'");
  const YAML::Node value = node_[std::string(key)];
  const std::string path = path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  if (!value.IsDefined() || value.IsNull()) {
    YamlNode(node_, path, file_, fallback_line_).fail("missing key");
  }
  return child(value, path);
}

std::optional<YamlNode> YamlNode::optional(std::string_view key) const {
  if (!has(key) || node_[std::string(key)].IsNull()) return std::nullopt;
  return (*this)[key];
}

void YamlNode::allow_only(std::initializer_list<std::string_view> keys) const {
  if (!node_.IsMap()) fail("expected a map");
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
      std::string known;
      for (const std::string_view k : keys)
        known += (known.empty() ? "" : ", ") + std::string(k);
      const std::string path = path_.empty() ? key : path_ + "." + key;
      YamlNode(kv.first, path, file_, line()).fail("unknown key (known: " + known + ")");
    }
  }
}

std::vector<YamlNode> YamlNode::items() const {
  if (!node_.IsSequence()) fail("expected a list");
  std::vector<YamlNode> out;
  std::size_t i = 0;
  for (const auto& item : node_)
    out.push_back(child(item, path_ + "[" + std::to_string(i++) + "]"));
  return out;
}

std::vector<std::pair<std::string, YamlNode>> YamlNode::entries() const {
  if (!node_.IsMap()) fail("expected a map");
  std::vector<std::pair<std::string, YamlNode>> out;
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    out.emplace_back(key, child(kv.second, path_.empty() ? key : path_ + "." + key));
  }
  return out;
}

std::string YamlNode::as_string() const {
  if (!node_.IsScalar()) fail("expected a single value");
  return node_.Scalar();
}

double YamlNode::as_double() const {
  const std::string text = as_string();
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
    fail("'" + text + "' is not a number");
  }
  return value;
}

double YamlNode::as_double(double lo, double hi) const {
  const double v = as_double();
  if (v < lo || v > hi) {
    char text[96];
    std::snprintf(text, sizeof text, "%.6g is outside %.6g..%.6g", v, lo, hi);
    fail(text);
  }
  return v;
}

std::int64_t YamlNode::as_int(std::int64_t lo, std::int64_t hi) const {
  const std::string text = as_string();
  std::int64_t value = 0;
  const bool hex = text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X');
  const char* begin = text.data() + (hex ? 2 : 0);
  const auto [end, ec] = std::from_chars(begin, text.data() + text.size(), value, hex ? 16 : 10);
  if (ec != std::errc() || end != text.data() + text.size()) {
    fail("'" + text + "' is not an integer");
  }
  if (value < lo || value > hi) {
    fail(text + " is out of range " + std::to_string(lo) + ".." + std::to_string(hi));
  }
  return value;
}

bool YamlNode::as_bool() const {
  const std::string text = as_string();
  if (text == "true") return true;
  if (text == "false") return false;
  fail("'" + text + "' is neither true nor false");
}

YamlNode load_yaml_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string(), "", "cannot be read");
  std::stringstream text;
  text << in.rdbuf();
  return parse_yaml(text.str(), file.string());
}

YamlNode parse_yaml(const std::string& text, const std::string& file) {
  auto name = std::make_shared<const std::string>(file);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw InputError(*name, std::to_string(e.mark.line + 1), "YAML syntax error: " + e.msg);
  }
  if (!root.IsMap()) throw InputError(*name, "", "expected a YAML map at the top level");
  return YamlNode(root, "", name, 1);
}

}  // namespace devices::config
