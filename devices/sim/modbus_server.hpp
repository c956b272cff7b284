#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string_view>
#include <thread>
#include <vector>

#include "devices/clock.hpp"
#include "devices/modbus/codec.hpp"
#include "devices/modbus/endpoint.hpp"
#include "devices/modbus/register_map.hpp"
#include "devices/sim/world.hpp"

struct _modbus;
struct _modbus_mapping_t;

namespace devices::sim {

/// A fault a simulator injects into its answers (docs/device-profiles.md "Simulator control").
enum class FaultKind : std::uint16_t {
  none = 0,
  silent = 1,     ///< reads requests and never answers
  late = 2,       ///< answers after `delay` (wire time), e.g. beyond the client's timeout
  exception = 3,  ///< answers with the Modbus exception `exception_code`
  drop = 4,       ///< closes the connection (TCP); on RTU the same as silent
  corrupt = 5,    ///< answers with a broken frame: wrong TCP transaction id, bad RTU CRC
};

/// An injected fault: what, with which parameter, for how many requests.
struct Fault {
  FaultKind kind = FaultKind::none;
  std::chrono::milliseconds delay{0};  ///< for `late`
  std::uint8_t exception_code = 4;     ///< for `exception` (4: server device failure)
  std::uint32_t count = 0;             ///< requests to affect; 0: until cleared
};

/// The reserved holding registers of every simulator, outside every shipped profile: a
/// third-party Modbus client injects faults by writing them. Requests to this block are never
/// faulted, so a fault can always be cleared.
namespace control {
inline constexpr std::uint16_t base = 0xFF00;           ///< 65280
inline constexpr std::uint16_t fault_kind = base + 0;   ///< FaultKind
inline constexpr std::uint16_t fault_param = base + 1;  ///< delay [ms] or exception code
inline constexpr std::uint16_t fault_count = base + 2;  ///< requests to affect, 0: until cleared
inline constexpr std::uint16_t axis_faults = base + 3;  ///< turntable: bit i faults axis i,
                                                        ///< bit 15 opens the interlock
inline constexpr std::uint16_t writes_seen = base + 4;  ///< read-only: writes to profile registers
inline constexpr std::uint16_t requests_seen = base + 5;  ///< read-only: requests answered or not
inline constexpr std::uint16_t size = 6;
}  // namespace control

/// The registers of one simulated device: a libmodbus mapping seen through the profile.
/// Not locked by itself: the server holds its lock while a model touches it.
class RegisterImage {
 public:
  /// An image with every register at its profile `default:` (0 without one).
  explicit RegisterImage(const modbus::RegisterMap& map);
  ~RegisterImage();
  RegisterImage(const RegisterImage&) = delete;
  RegisterImage& operator=(const RegisterImage&) = delete;

  /// The profile.
  const modbus::RegisterMap& map() const noexcept { return *map_; }
  /// The register named `name`. \throws std::out_of_range.
  const modbus::Register& reg(std::string_view name) const { return map_->at(name); }
  /// Decimals of `reg` now (the value of its decimals_from register, else 0).
  int decimals(const modbus::Register& reg) const;
  /// SI value of a register.
  double get(const modbus::Register& reg) const;
  /// Raw integer value of a register (0/1 for bits).
  std::int64_t raw(const modbus::Register& reg) const;
  /// A named bit of an integer register.
  bool bit(const modbus::Register& reg, std::string_view bit_name) const;
  /// Sets a register from an SI value (clamped to its type's range).
  void set(const modbus::Register& reg, double value_si);
  /// Sets a register's raw integer value.
  void set_raw(const modbus::Register& reg, std::int64_t raw);
  /// A word of the control block (index 0..control::size-1).
  std::uint16_t control_word(std::uint16_t index) const;
  /// Sets a word of the control block.
  void set_control_word(std::uint16_t index, std::uint16_t value);
  /// The libmodbus mapping (for modbus_reply).
  _modbus_mapping_t* mapping() noexcept { return mapping_; }

 private:
  std::span<std::uint16_t> words(const modbus::Register& reg) const;

  const modbus::RegisterMap* map_;
  _modbus_mapping_t* mapping_;
};

/// What a simulated device does behind its registers (turntable, chamber, relay module).
class DeviceModel {
 public:
  virtual ~DeviceModel() = default;
  /// Once, before the server starts: act on the registers' initial (default) values.
  virtual void start(RegisterImage& image) = 0;
  /// Before a request is answered: write the world's state into the registers.
  virtual void refresh(RegisterImage& image) = 0;
  /// After a write request was applied to the registers: act on it.
  virtual void written(RegisterImage& image, const modbus::Request& request) = 0;
  /// A write to the control block's axis-fault word (only the turntable acts on it).
  virtual void control_axis_faults(std::uint16_t /*mask*/) {}
};

/// A simulated Modbus device: a libmodbus server (TCP on loopback or RTU on a serial line) that
/// serves exactly its profile's registers plus the control block, advancing the World to the
/// Clock's time before each request. Runs its own thread from construction to destruction.
///
/// TCP: any number of clients at once (select() over the listening socket and every client).
/// A request for an address outside the profile gets exception 02, a write to a read-only
/// register too, and an unknown function exception 01.
class ModbusServer {
 public:
  /// Binds `endpoint` (TCP port 0: a free port; RTU: opens the serial device) and starts.
  /// \throws std::system_error if it cannot bind or open.
  ModbusServer(std::string name, const modbus::RegisterMap& map, std::unique_ptr<DeviceModel> model,
               const modbus::Endpoint& endpoint, World& world, Clock& clock);
  /// Stops the thread and closes every socket.
  ~ModbusServer();
  ModbusServer(const ModbusServer&) = delete;
  ModbusServer& operator=(const ModbusServer&) = delete;

  /// The device's name ("turntable").
  const std::string& name() const noexcept { return name_; }
  /// Where it listens, with the bound port.
  const modbus::Endpoint& endpoint() const noexcept { return endpoint_; }

  /// Injects a fault (replacing any other).
  void inject(const Fault& fault);
  /// Clears the fault.
  void clear_fault() { inject(Fault{}); }
  /// The fault in force.
  Fault fault() const;

  /// Writes to profile registers so far (what a limit test checks stayed 0).
  std::uint64_t writes_seen() const noexcept { return writes_; }
  /// Requests received so far.
  std::uint64_t requests_seen() const noexcept { return requests_; }

  /// Sets a register as a technician at the front panel would (setup registers included),
  /// and lets the model act on it.
  void set_value(std::string_view register_name, double value_si);
  /// A register's SI value as the server would answer it now.
  double value(std::string_view register_name);

  /// Keeps the server's thread on one CPU (numbered as sched_getcpu() does), beside its
  /// client's thread (SimulatedBench). A hint: false when the system refuses it (a cpuset
  /// without that CPU), and the thread then runs wherever it did.
  bool keep_on_cpu(int cpu) noexcept;

 private:
  void run();
  void serve_tcp();
  void serve_rtu();
  // Handles one received request; false if the connection must be closed.
  bool handle(int fd, const std::uint8_t* query, int length);
  bool validate(const modbus::Request& request, std::uint8_t& exception) const;
  void apply_control_write();
  // The reply libmodbus would send (the request applied to the mapping), not yet sent.
  std::vector<std::uint8_t> build_reply(int fd, const std::uint8_t* query, int length);
  void send_frame(int fd, const std::vector<std::uint8_t>& frame);
  bool take_fault(Fault& fault);

  std::string name_;
  const modbus::RegisterMap* map_;
  std::unique_ptr<DeviceModel> model_;
  modbus::Endpoint endpoint_;
  World* world_;
  Clock* clock_;
  SteadyClock wire_clock_;  // wire delays are real time: they must beat the client's timeout
  _modbus* ctx_ = nullptr;
  int listen_fd_ = -1;
  int wake_[2] = {-1, -1};
  int reply_pair_[2] = {-1, -1};  // where build_reply() lets libmodbus write a reply
  std::vector<int> clients_;
  mutable std::mutex mutex_;  // the image, the model and the fault
  RegisterImage image_;
  Fault fault_;
  std::atomic<std::uint64_t> writes_{0};
  std::atomic<std::uint64_t> requests_{0};
  std::thread thread_;
};

}  // namespace devices::sim
