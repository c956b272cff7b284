// `bench coefficients export|import`: calibration coefficients between a store and a file, for
// another bench, an archive, or a campaign's `coefficients:` key.
#include <algorithm>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench/campaign_session.hpp"
#include "bench/commands.hpp"
#include "devices/input_error.hpp"
#include "devices/text.hpp"
#include "procedures/store.hpp"
#include "procedures/store/coefficient_files.hpp"

namespace bench {
namespace {

struct CoefficientsOptions {
  std::string store;
  std::string serial;
  std::string file;
  bool migrate = false;
};

void export_sets(const CoefficientsOptions& o) {
  if (const auto fault = devices::serial_fault(o.serial)) {
    throw devices::InputError("--serial", "", devices::printable(o.serial) + " " + *fault);
  }
  const procedures::Store store =
      open_store_to_read(o.store, o.migrate,
                         "add --migrate to migrate it in place (then older builds cannot open it)");
  std::vector<procedures::CoefficientSet> sets;
  using procedures::CoefficientKind;
  for (const CoefficientKind kind :
       {CoefficientKind::temperature, CoefficientKind::slope, CoefficientKind::accelerometer_triad,
        CoefficientKind::gyro_triad}) {
    if (auto set = store.latest_coefficients(o.serial, kind)) sets.push_back(std::move(*set));
  }
  // In the order they were stored: imported in it, an accelerometer triad comes before the
  // eq. 15 set again exactly when that set was fitted over it (procedures::to_compensation).
  std::sort(sets.begin(), sets.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  if (sets.empty()) {
    throw devices::InputError(o.store, "", "holds no coefficients for IMU " + o.serial);
  }
  procedures::export_coefficients(sets, o.file);
  std::cout << "exported " << sets.size() << " coefficient sets of IMU " << o.serial << " to "
            << devices::printable(o.file) << '\n';
}

void import_sets(const CoefficientsOptions& o) {
  // Read (and so validate) the whole file before the store is touched.
  std::vector<procedures::CoefficientSet> sets = procedures::import_coefficients(o.file);
  procedures::Store store(o.store);
  say_if_migrated(store);
  for (procedures::CoefficientSet& set : sets) {
    set.campaign_id = 0;
    if (set.source.empty()) set.source = o.file;
    store.add_coefficients(set);
    std::cout << "imported " << procedures::to_string(set.kind) << " coefficients of IMU "
              << devices::printable(set.imu_serial) << '\n';
  }
}

}  // namespace

void add_coefficients_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "coefficients",
      "Export an IMU's latest calibration coefficients from a store to YAML/JSON, or import a "
      "file into a store (docs/store.md)");
  cmd->require_subcommand(1);
  auto o = std::make_shared<CoefficientsOptions>();
  CLI::App* out = cmd->add_subcommand(
      "export", "Write the IMU's latest set of each kind (eq. 15, eq. 16, the two triads)");
  out->add_option("--store", o->store, "Store file (DIR/bench.sqlite of a run)")
      ->required()
      ->check(CLI::ExistingFile);
  out->add_option("--serial", o->serial, "IMU serial number")->required();
  out->add_flag("--migrate", o->migrate,
                "Migrate a store of an older schema version in place first (then older builds "
                "cannot open it); without it the store is only read, and an older one refused");
  out->add_option("--out", o->file, "File to write: .yaml, .yml or .json")->required();
  out->callback([o] { export_sets(*o); });
  CLI::App* in = cmd->add_subcommand("import", "Add the sets of a file to a store");
  in->add_option("file", o->file, "Coefficients file (.yaml, .yml or .json)")
      ->required()
      ->check(CLI::ExistingFile);
  in->add_option("--store", o->store, "Store file (created if missing)")->required();
  in->callback([o] { import_sets(*o); });
}

}  // namespace bench
