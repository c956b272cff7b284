#pragma once

#include <string>

/// The software's version: what `bench --version` and `benchd --version` print and what every
/// campaign stores (docs/install.md, "Versions"). The definitions are generated at every build
/// (bench/version.cpp.in, bench/version.cmake).
namespace bench {

/// The CMake project's version, e.g. "0.1.0".
const char* project_version() noexcept;
/// The source commit the build was made from: its hash as `git describe --always --dirty`
/// gives it ("b0eca74c1d2e", with "-dirty" when the tree had uncommitted changes), or
/// "unknown" for a tree that is no git repository.
const char* source_commit() noexcept;
/// "0.1.0 (commit b0eca74c1d2e)": what a campaign stores and its report shows.
std::string version_text();

}  // namespace bench
