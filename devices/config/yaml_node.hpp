#pragma once

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

/// Reading the bench's YAML files (bench configs, device profiles) with errors that name the
/// file, the line and the key: "configs/bench.sim.yaml:12:devices.turntable.endpoint: ...".
namespace devices::config {

/// A YAML node that knows where it is: its file, its key path and its line. Every accessor
/// that finds something wrong throws devices::InputError with all three.
class YamlNode {
 public:
  /// The key path, e.g. "devices.turntable.endpoint" or "registers[3].address".
  const std::string& path() const noexcept { return path_; }
  /// The 1-based line of the node in its file.
  int line() const noexcept;
  /// The file the node came from.
  const std::string& file() const noexcept { return *file_; }

  /// Whether the node is a map, a sequence or a scalar.
  bool is_map() const noexcept;
  bool is_sequence() const noexcept;
  bool is_scalar() const noexcept;

  /// Whether this map has `key`.
  bool has(std::string_view key) const;
  /// The value of a required key. \throws InputError "missing key" if it is absent.
  YamlNode operator[](std::string_view key) const;
  /// The value of an optional key.
  std::optional<YamlNode> optional(std::string_view key) const;
  /// Refuses keys other than `keys` in this map (typos must not pass silently).
  void allow_only(std::initializer_list<std::string_view> keys) const;

  /// The items of a sequence (paths "PATH[0]", "PATH[1]", ...). \throws if not a sequence.
  std::vector<YamlNode> items() const;
  /// The entries of a map, in file order. \throws if not a map.
  std::vector<std::pair<std::string, YamlNode>> entries() const;

  /// The scalar as text. \throws if it is not a scalar, or holds a NUL or a lone surrogate.
  std::string as_string() const;
  /// The scalar as a finite number. \throws if it is not one.
  double as_double() const;
  /// The scalar as a finite number in [lo, hi]. \throws if it is not one.
  double as_double(double lo, double hi) const;
  /// The scalar as an integer in [lo, hi]. \throws if it is not one.
  std::int64_t as_int(std::int64_t lo, std::int64_t hi) const;
  /// The scalar as true/false. \throws if it is neither.
  bool as_bool() const;

  /// `text` (this node's, or a key of it) quoted for an error when it is a short plain word
  /// (a typo worth showing), else "the text at column N": an error never repeats a line of a
  /// file that was not meant to be read as this one (docs/bench-config.md, "Errors").
  std::string shown(const std::string& text) const;

  /// Throws InputError(file, "LINE:PATH", reason).
  [[noreturn]] void fail(const std::string& reason) const;

 private:
  // The yaml-cpp node, defined in yaml_node.cpp only: this header keeps yaml-cpp out of every
  // file that reads YAML through it (procedures/ parses campaigns with it; README.md).
  struct Node;

  /// Wraps `node`, found at `path` in `file` (line `fallback_line` when the node has no mark).
  YamlNode(const Node& node, std::string path, std::shared_ptr<const std::string> file,
           int fallback_line);
  YamlNode child(const Node& node, std::string path) const;

  friend YamlNode parse_yaml(const std::string& file, const std::string& text);

  std::shared_ptr<const Node> node_;
  std::string path_;
  std::shared_ptr<const std::string> file_;
  int fallback_line_;
};

/// Parses a YAML file into its root node (path ""), read by devices::read_text_file() (regular
/// files up to its size limit only): the one door of every YAML file the project reads.
/// \throws InputError for a file that cannot be read, bytes that are not UTF-8 or a NUL (line and
/// byte offset), a YAML syntax error (with its line and column) or nesting too deep (with its
/// line), a key given twice in one map or a map key that is not a single value (line and key), a
/// second document, or an empty document.
YamlNode load_yaml_file(const std::filesystem::path& file);

/// Parses `text`, the content of `file` (named in errors), as load_yaml_file() does.
YamlNode parse_yaml(const std::string& file, const std::string& text);

}  // namespace devices::config
