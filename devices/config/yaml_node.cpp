#include "devices/config/yaml_node.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include "devices/input_error.hpp"
#include "devices/text.hpp"
#include "devices/text_file.hpp"

namespace devices::config {

// yaml-cpp's node; implicit from YAML::Node so that the accessors below read as before.
struct YamlNode::Node {
  Node(const YAML::Node& node) : yaml(node) {}  // NOLINT(google-explicit-constructor)
  YAML::Node yaml;
};

YamlNode::YamlNode(const Node& node, std::string path, std::shared_ptr<const std::string> file,
                   int fallback_line)
    : node_(std::make_shared<const Node>(node)),
      path_(std::move(path)),
      file_(std::move(file)),
      fallback_line_(fallback_line) {}

int YamlNode::line() const noexcept {
  const YAML::Mark mark = node_->yaml.Mark();
  return mark.line >= 0 ? mark.line + 1 : fallback_line_;
}

void YamlNode::fail(const std::string& reason) const {
  std::string location = std::to_string(line());
  if (!path_.empty()) location += ":" + path_;
  throw InputError(*file_, location, reason);
}

std::string YamlNode::shown(const std::string& text) const {
  // A typo ('seriess', 'half an hour') is worth showing; a line of a file that was never meant
  // for this reader (a key file, /etc/shadow) must not be: such lines hold ':', '$', '/' or are
  // long, so only a short word of plain characters is quoted.
  constexpr std::size_t max_shown = 32;
  const bool plain = !text.empty() && text.size() <= max_shown &&
                     std::all_of(text.begin(), text.end(), [](char c) {
                       return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                              (c >= '0' && c <= '9') || c == ' ' || c == '-' || c == '_' ||
                              c == '.' || c == '+';
                     });
  if (plain) return "'" + text + "'";
  return "the text at column " + std::to_string(node_->yaml.Mark().column + 1);
}

YamlNode YamlNode::child(const Node& node, std::string path) const {
  return YamlNode(node, std::move(path), file_, line());
}

bool YamlNode::is_map() const noexcept {
  return node_->yaml.IsMap();
}
bool YamlNode::is_sequence() const noexcept {
  return node_->yaml.IsSequence();
}
bool YamlNode::is_scalar() const noexcept {
  return node_->yaml.IsScalar();
}

bool YamlNode::has(std::string_view key) const {
  return node_->yaml.IsMap() && node_->yaml[std::string(key)].IsDefined();
}

YamlNode YamlNode::operator[](std::string_view key) const {
  if (!node_->yaml.IsMap()) fail("expected a map with the key '" + std::string(key) + "'");
  const YAML::Node value = node_->yaml[std::string(key)];
  const std::string path = path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  if (!value.IsDefined() || value.IsNull()) {
    YamlNode(*node_, path, file_, fallback_line_).fail("missing key");
  }
  return child(value, path);
}

std::optional<YamlNode> YamlNode::optional(std::string_view key) const {
  if (!has(key) || node_->yaml[std::string(key)].IsNull()) return std::nullopt;
  return (*this)[key];
}

void YamlNode::allow_only(std::initializer_list<std::string_view> keys) const {
  if (!node_->yaml.IsMap()) fail("expected a map");
  for (const auto& kv : node_->yaml) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
      std::string known;
      for (const std::string_view k : keys)
        known += (known.empty() ? "" : ", ") + std::string(k);
      const YamlNode at(kv.first, path_, file_, line());
      const std::string shown_key = at.shown(key);
      // A key shown by name is the path's last part, as a known key would be; another is
      // named by its column only.
      const bool by_name = shown_key.front() == '\'';
      const std::string path = !by_name ? path_ : path_.empty() ? key : path_ + "." + key;
      std::string reason = by_name ? std::string() : shown_key + ": ";
      reason += "unknown key (known: ";
      reason += known;
      reason += ')';
      YamlNode(kv.first, path, file_, line()).fail(reason);
    }
  }
}

std::vector<YamlNode> YamlNode::items() const {
  if (!node_->yaml.IsSequence()) fail("expected a list");
  std::vector<YamlNode> out;
  std::size_t i = 0;
  for (const auto& item : node_->yaml) {
    // A sequence's item is its YAML::Node base (the pair half is for maps).
    out.push_back(
        child(static_cast<const YAML::Node&>(item), path_ + "[" + std::to_string(i++) + "]"));
  }
  return out;
}

std::vector<std::pair<std::string, YamlNode>> YamlNode::entries() const {
  if (!node_->yaml.IsMap()) fail("expected a map");
  std::vector<std::pair<std::string, YamlNode>> out;
  for (const auto& kv : node_->yaml) {
    const std::string key = kv.first.as<std::string>();
    out.emplace_back(key, child(kv.second, path_.empty() ? key : path_ + "." + key));
  }
  return out;
}

std::string YamlNode::as_string() const {
  if (!node_->yaml.IsScalar()) fail("expected a single value");
  // The file was checked as UTF-8, but an escape such as \0 or \ud800 can still put a NUL or a
  // lone surrogate into a value; a NUL would cut a path short where it is used.
  if (const auto fault = find_text_fault(node_->yaml.Scalar())) {
    fail("the value holds " + fault->what + " at byte offset " + std::to_string(fault->offset) +
         " of it");
  }
  return node_->yaml.Scalar();
}

double YamlNode::as_double() const {
  const std::string text = as_string();
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
    fail(shown(text) + " is not a number");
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
    fail(shown(text) + " is not an integer");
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
  fail(shown(text) + " is neither true nor false");
}

namespace {

// Checks the events of a YAML text for what yaml-cpp accepts silently: a key given twice in one
// map (YAML::Node's lookup finds the first, so the second is lost without a word), a map key that
// is not a single value (no loader could name it), and a second document (never read). It sees
// each node once, aliases unexpanded, so an alias cannot multiply the work.
class StructureCheck : public YAML::EventHandler {
 public:
  explicit StructureCheck(const std::string& file) : file_(file) {}

  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ > 1) {
      fail(mark, "", "a second YAML document ('---'): the file must hold one document");
    }
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t /*anchor*/) override { node(mark, ""); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t /*anchor*/) override {
    if (key_expected()) fail(mark, top().path, "an alias as a map key");
    node(mark, "");
  }
  void OnScalar(const YAML::Mark& mark, const std::string& /*tag*/, YAML::anchor_t /*anchor*/,
                const std::string& value) override {
    node(mark, value);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string& /*tag*/,
                       YAML::anchor_t /*anchor*/, YAML::EmitterStyle::value /*style*/) override {
    open(mark, false);
  }
  void OnSequenceEnd() override { stack_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string& /*tag*/, YAML::anchor_t /*anchor*/,
                  YAML::EmitterStyle::value /*style*/) override {
    open(mark, true);
  }
  void OnMapEnd() override { stack_.pop_back(); }

 private:
  // A map or a sequence being read.
  struct Collection {
    bool map = false;
    std::string path;                 // its key path ("" at the top)
    std::map<std::string, int> keys;  // key -> its 1-based line
    bool at_key = true;               // a map's next node is a key
    std::string key;                  // a map's current key
    std::size_t index = 0;            // a sequence's next item
  };

  Collection& top() { return stack_.back(); }
  bool key_expected() const { return !stack_.empty() && stack_.back().map && stack_.back().at_key; }

  [[noreturn]] void fail(const YAML::Mark& mark, const std::string& path,
                         const std::string& reason) const {
    std::string location = std::to_string(mark.line + 1);
    if (!path.empty()) location += ":" + path;
    throw InputError(file_, location, reason);
  }

  // A scalar or null: a key of the map being read, or a value (of a map or a sequence).
  void node(const YAML::Mark& mark, const std::string& value) {
    if (!key_expected()) {
      child_path();
      return;
    }
    Collection& map = top();
    // A key is quoted in messages and compared with known names: an escape must not have put a
    // NUL or a lone surrogate into it.
    if (const auto fault = find_text_fault(value)) {
      fail(mark, map.path,
           "a key holds " + fault->what + " at byte offset " + std::to_string(fault->offset));
    }
    const std::string path = map.path.empty() ? value : map.path + "." + value;
    const auto [first, fresh] = map.keys.try_emplace(value, mark.line + 1);
    if (!fresh) {
      fail(mark, path,
           "key given twice in one map (first at line " + std::to_string(first->second) +
               "): say it once");
    }
    map.key = value;
    map.at_key = false;
  }

  // The path of the value that comes next in the collection being read (and moves past it).
  std::string child_path() {
    if (stack_.empty()) return "";
    Collection& c = top();
    if (!c.map) return c.path + "[" + std::to_string(c.index++) + "]";
    c.at_key = true;
    return c.path.empty() ? c.key : c.path + "." + c.key;
  }

  void open(const YAML::Mark& mark, bool map) {
    if (key_expected()) fail(mark, top().path, "a map key must be a single value");
    Collection c;
    c.map = map;
    c.path = child_path();
    stack_.push_back(std::move(c));
  }

  const std::string& file_;
  int documents_ = 0;
  std::vector<Collection> stack_;
};

}  // namespace

YamlNode load_yaml_file(const std::filesystem::path& file) {
  return parse_yaml(file.string(), read_text_file(file));
}

YamlNode parse_yaml(const std::string& file, const std::string& text) {
  auto name = std::make_shared<const std::string>(file);
  check_text_file(text, *name);
  YAML::Node root;
  try {
    std::istringstream events(text);
    YAML::Parser parser(events);
    StructureCheck check(*name);
    while (parser.HandleNextDocument(check)) {
    }
    root = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    throw InputError(*name, std::to_string(e.mark.line + 1),
                     "YAML nested too deep (column " + std::to_string(e.mark.column + 1) +
                         "): more levels of lists and maps than the reader allows (about 500)");
  } catch (const YAML::ParserException& e) {
    throw InputError(*name,
                     std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1),
                     "YAML syntax error: " + e.msg);
  }
  if (!root.IsMap()) throw InputError(*name, "", "expected a YAML map at the top level");
  return YamlNode(root, "", name, 1);
}

}  // namespace devices::config
