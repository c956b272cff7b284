#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "procedures/records.hpp"

/// Coefficient files: the store's coefficient sets as YAML or JSON, to move them between
/// stores and benches (docs/store.md).
namespace procedures {

/// Writes coefficient sets to a file: YAML for .yaml/.yml, JSON for .json (docs/store.md).
/// Written to a temporary file, fsync'd and renamed. \throws std::runtime_error on I/O errors
/// or another extension, std::invalid_argument for a set that check_coefficients() refuses.
void export_coefficients(const std::vector<CoefficientSet>& sets,
                         const std::filesystem::path& file);
/// Reads a file written by export_coefficients(). \throws devices::InputError naming the
/// file, line and key for anything missing, unknown or malformed (JSON is read as YAML's flow
/// style, so both name the line). Read by devices::read_text_file() (a regular file up to its
/// limit).
std::vector<CoefficientSet> import_coefficients(const std::filesystem::path& file);
/// The same from `text`, the content of `file` as already read (named in errors).
std::vector<CoefficientSet> import_coefficients(const std::filesystem::path& file,
                                                const std::string& text);

}  // namespace procedures
