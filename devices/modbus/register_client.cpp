#include "devices/modbus/register_client.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "devices/modbus/codec.hpp"
#include "devices/modbus/error.hpp"

namespace devices::modbus {
namespace {

bool is_bit_table(Table t) {
  return t == Table::coil || t == Table::discrete_input;
}

// Splits registers into runs of one table and consecutive addresses, sorted.
std::vector<std::vector<const Register*>> runs_of(std::span<const Register* const> regs) {
  std::vector<const Register*> sorted(regs.begin(), regs.end());
  std::sort(sorted.begin(), sorted.end(), [](const Register* a, const Register* b) {
    return a->table != b->table ? a->table < b->table : a->address < b->address;
  });
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  std::vector<std::vector<const Register*>> runs;
  for (const Register* r : sorted) {
    if (!runs.empty()) {
      const Register* last = runs.back().back();
      // Modbus caps one read at 125 registers or 2000 bits; the bench's runs are far shorter.
      const std::size_t span = r->address + r->width() - runs.back().front()->address;
      if (last->table == r->table && last->address + last->width() == r->address && span <= 120) {
        runs.back().push_back(r);
        continue;
      }
    }
    runs.push_back({r});
  }
  return runs;
}

}  // namespace

const Snapshot::Entry& Snapshot::entry(const Register& reg) const {
  for (const Entry& e : entries_) {
    if (e.reg == &reg) return e;
  }
  throw std::logic_error("register " + reg.name + " was not part of this read");
}

double Snapshot::value(const Register& reg) const {
  const Entry& e = entry(reg);
  return decode(reg, std::span(e.words).first(reg.width()), e.decimals);
}

std::int64_t Snapshot::raw(const Register& reg) const {
  const Entry& e = entry(reg);
  return decode_raw(reg, std::span(e.words).first(reg.width()));
}

bool Snapshot::bit(const Register& reg, std::string_view bit_name) const {
  const Entry& e = entry(reg);
  if (bit_name.empty()) return e.words[0] != 0;
  const std::optional<int> index = reg.bit(bit_name);
  if (!index) throw std::logic_error(reg.name + " has no bit '" + std::string(bit_name) + "'");
  return ((static_cast<std::uint64_t>(raw(reg)) >> *index) & 1u) != 0;
}

RegisterClient::RegisterClient(Transport& transport, const RegisterMap& map, std::string device)
    : transport_(&transport), map_(&map), device_(std::move(device)) {}

void RegisterClient::load_decimals() {
  decimals_.clear();
  for (const Register& r : map_->registers) {
    if (r.decimals_from.empty()) continue;
    const Register& d = map_->at(r.decimals_from);
    const std::optional<int> decimals = decimals_of(read_raw(d));
    if (!decimals) {
      const std::array<const Register*, 1> one{&d};
      fail(Errc::value_out_of_range, "reading", one);
    }
    decimals_.emplace_back(&r, *decimals);
  }
}

int RegisterClient::decimals(const Register& reg) const {
  for (const auto& [r, d] : decimals_) {
    if (r == &reg) return d;
  }
  return 0;
}

void RegisterClient::fail(std::error_code ec, const char* operation,
                          std::span<const Register* const> run) const {
  std::string where = run.front()->describe();
  if (run.size() > 1) {
    const Register* last = run.back();
    where = run.front()->name + ".." + last->name + " (" + to_string(last->table) + "s " +
            std::to_string(run.front()->address) + "-" +
            std::to_string(last->address + last->width() - 1) + ")";
  }
  throw ModbusError(ec, device_, operation, where);
}

Snapshot RegisterClient::read(std::span<const Register* const> regs) {
  Snapshot snap;
  for (const std::vector<const Register*>& run : runs_of(regs)) {
    const Register& first = *run.front();
    const std::size_t count = run.back()->address + run.back()->width() - first.address;
    std::vector<std::uint16_t> words(count, 0);
    std::error_code ec;
    if (is_bit_table(first.table)) {
      std::vector<std::uint8_t> bits(count, 0);
      ec = transport_->read_bits(first.table, first.address, bits);
      std::copy(bits.begin(), bits.end(), words.begin());
    } else {
      ec = transport_->read_registers(first.table, first.address, words);
    }
    if (ec) fail(ec, "reading", run);
    for (const Register* r : run) {
      Snapshot::Entry e{r, {0, 0}, decimals(*r)};
      const std::size_t offset = r->address - first.address;
      for (std::size_t i = 0; i < r->width(); ++i)
        e.words[i] = words[offset + i];
      snap.entries_.push_back(e);
    }
  }
  return snap;
}

double RegisterClient::read_value(const Register& reg) {
  const std::array<const Register*, 1> one{&reg};
  return read(one).value(reg);
}

std::int64_t RegisterClient::read_raw(const Register& reg) {
  const std::array<const Register*, 1> one{&reg};
  return read(one).raw(reg);
}

bool RegisterClient::read_bit(const Register& reg) {
  const std::array<const Register*, 1> one{&reg};
  return read(one).bit(reg);
}

void RegisterClient::write_words(
    std::span<const std::pair<const Register*, std::array<std::uint16_t, 2>>> run) {
  std::vector<const Register*> regs;
  std::vector<std::uint16_t> words;
  std::vector<std::uint8_t> bits;
  for (const auto& [r, w] : run) {
    regs.push_back(r);
    for (std::size_t i = 0; i < r->width(); ++i)
      words.push_back(w[i]);
    bits.push_back(w[0] != 0 ? 1 : 0);
  }
  const Register& first = *run.front().first;
  const std::error_code ec = first.table == Table::coil
                                 ? transport_->write_bits(first.address, bits)
                                 : transport_->write_registers(first.address, words);
  if (ec) fail(ec, "writing", regs);
}

void RegisterClient::write(std::span<const std::pair<const Register*, double>> values) {
  std::vector<const Register*> regs;
  for (const auto& [r, v] : values) {
    if (r->access != Access::read_write ||
        (r->table != Table::holding_register && r->table != Table::coil)) {
      throw std::logic_error(device_ + ": " + r->describe() + " in " + map_->file +
                             " is not access: rw; the bench never writes it");
    }
    regs.push_back(r);
  }
  for (const std::vector<const Register*>& run : runs_of(regs)) {
    std::vector<std::pair<const Register*, std::array<std::uint16_t, 2>>> encoded;
    for (const Register* r : run) {
      const auto it =
          std::find_if(values.begin(), values.end(), [&](const auto& p) { return p.first == r; });
      std::array<std::uint16_t, 2> w{0, 0};
      const std::error_code ec =
          encode(*r, it->second, std::span(w).first(r->width()), decimals(*r));
      if (ec) {
        const std::array<const Register*, 1> one{r};
        fail(ec, "writing", one);
      }
      encoded.emplace_back(r, w);
    }
    write_words(encoded);
  }
}

void RegisterClient::write_value(const Register& reg, double value_si) {
  const std::array<std::pair<const Register*, double>, 1> one{std::pair{&reg, value_si}};
  write(one);
}

void RegisterClient::write_raw(const Register& reg, std::int64_t raw) {
  // A raw count is the value of one count: decimals and scale do not apply.
  const double value = reg.type == ValueType::float32 ? static_cast<double>(raw) * reg.factor()
                                                      : static_cast<double>(raw) * reg.factor() /
                                                            std::pow(10.0, decimals(reg));
  write_value(reg, value);
}

void RegisterClient::write_bit(const Register& reg, bool on) {
  write_value(reg, on ? 1.0 : 0.0);
}

}  // namespace devices::modbus
