#pragma once

#include <filesystem>
#include <map>
#include <string>

#include "bench/web/web_server.hpp"

namespace bench::web {

/// The console's page, script and style by URL path, built into the program
/// (bench/web/embed_assets.cmake).
std::map<std::string, Asset> console_assets();

/// Where Debian's libjs-chart.js puts the Chart.js the plots use.
inline const std::filesystem::path chart_js = "/usr/share/javascript/chart.js/chart.min.js";

}  // namespace bench::web
