#include "devices/sim/simulated_bench.hpp"

#include <chrono>
#include <utility>

#include <sched.h>

#include "devices/sim/modbus_chamber_model.hpp"
#include "devices/sim/modbus_relay_model.hpp"
#include "devices/sim/modbus_turntable_model.hpp"

namespace devices::sim {
namespace {

using namespace std::chrono_literals;

// A powered IMU is stepped in slices of this much time: at 200 Hz in CAN FD framing that is 100
// frames, well inside the ~280 records the socket pair holds (seqpacket_transport.hpp), and
// with classic framing (four frames a sample) the slice shrinks accordingly.
constexpr double max_frames_per_slice = 100.0;

// A step waits this long (real time) for the bench to receive its frames. The socket pair
// delivers them before the send returns, and the step reads them itself; only a consumer that
// counts frames it never gets reaches it, and then the frames it lacks show up as losses in its
// own counts instead of a hang.
constexpr auto delivery_timeout = 2s;

double seconds(Clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

}  // namespace

WorldConfig world_config(const config::BenchConfig& bench) {
  WorldConfig c;
  if (bench.power) {
    const modbus::RegisterMap& relay = bench.power->device.profile;
    c.imu_power_output = RelayModel::output_of(relay, relay.at(bench.power->imu_output));
  }
  if (bench.simulation) c.air_reading_offset_c = bench.simulation->air_reading_offset_c;
  return c;
}

ImuErrorModel simulated_imu_model(const config::SimulationConfig& simulation) {
  ImuErrorModel m;
  if (simulation.unit_seed) m = m.drawn_unit(*simulation.unit_seed);
  m.warmup_tau_s = simulation.inner_on_tau_s.value_or(m.warmup_tau_s);
  m.warmup_off_tau_s = simulation.inner_off_tau_s.value_or(m.warmup_off_tau_s);
  m.self_heating_c = simulation.self_heating_c.value_or(m.self_heating_c);
  m.self_heating_tau_s = simulation.self_heating_tau_s.value_or(m.self_heating_tau_s);
  m.case_tau_s = simulation.case_tau_s.value_or(m.case_tau_s);
  return m;
}

std::unique_ptr<ModbusServer> start_device_server(const config::DeviceConfig& device, World& world,
                                                  Clock& clock) {
  const modbus::RegisterMap& map = device.profile;
  std::unique_ptr<DeviceModel> model;
  if (map.kind == "turntable") {
    model = std::make_unique<TurntableModel>(map, world);
  } else if (map.kind == "chamber") {
    model = std::make_unique<ChamberModel>(map, world);
  } else {
    model = std::make_unique<RelayModel>(map, world);
  }
  return std::make_unique<ModbusServer>(device.name, map, std::move(model), device.endpoint, world,
                                        clock);
}

SimulatedBench::SimulatedBench(const config::BenchConfig& bench, const SimulatedImuOptions& imu,
                               double max_speed)
    : world_(world_config(bench)),
      clock_(max_speed),
      senses_(world_),
      config_(bench),
      guard_(io_.get_executor()) {
  const auto serve = [this](config::DeviceConfig& device) {
    servers_.push_back(start_device_server(device, world_, clock_));
    device.endpoint = servers_.back()->endpoint();
  };
  if (config_.turntable) serve(*config_.turntable);
  if (config_.chamber) serve(*config_.chamber);
  if (config_.power) serve(config_.power->device);

  can::RecordTransport::Options link;
  link.fd_frames = imu.framing.fd;
  // No kernel time stamps: the bench stamps the frames from its clock, so a recording of a
  // simulated run carries simulated time.
  link.timestamps = false;
  pair_ = can::SeqpacketTransport::make_pair(io_, io_, link);
  imu_ = std::make_unique<SimulatedCanImu>(
      imu.model, alignment::Site{bench.latitude_rad, bench.height_m}, imu.rate_hz, imu.seed,
      senses_,
      [this](const can::Frame& f) {
        outbox_.push_back(f);  // sent by the step, in one batch
        return std::error_code{};
      },
      imu.framing);
  const double frames_per_sample = imu.framing.fd ? 1.0 : 4.0;
  const auto slice = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(max_frames_per_slice / frames_per_sample / imu.rate_hz));
  clock_.set_step([this, slice](Clock::time_point from, Clock::time_point to) {
    const Clock::time_point next = world_.imu_powered() ? std::min(to, from + slice) : to;
    return step(from, next);
  });
}

SimulatedBench::~SimulatedBench() {
  clock_.set_step({});
  pair_.a->close();
  pair_.b->close();
}

void SimulatedBench::set_delivery_counter(std::function<std::uint64_t()> received) {
  received_ = std::move(received);
}

ModbusServer* SimulatedBench::server(const std::string& device) noexcept {
  for (const auto& s : servers_) {
    if (s->name() == device) return s.get();
  }
  return nullptr;
}

Clock::time_point SimulatedBench::step(Clock::time_point /*from*/, Clock::time_point to) {
  keep_servers_beside_stepping_thread();
  world_.advance_to(seconds(to));
  imu_->advance_to(seconds(to));
  std::error_code ec;
  const std::size_t sent = pair_.a->send_batch(outbox_, ec);
  frames_sent_ += sent;
  send_errors_ += outbox_.size() - sent;
  outbox_.clear();
  wait_delivered();
  return to;
}

// Each request of the bench's drivers is a round trip to a server thread, and the bench waits for
// every answer: the simulation is one sequence of work handed from thread to thread, never two
// at once. On different CPUs every hand-over wakes an idle CPU, twice a request (an
// inter-processor interrupt and a return from idle, which a virtual machine pays dearly); on the
// CPU of the thread that waits for it, a hand-over is a plain context switch. paper-all makes
// 0.77 M requests: kept beside the stepping thread, its servers took its CPU time from 62 s to
// 43 s on 2 cores. The stepping thread itself stays free to move off a busy CPU, and the servers
// follow it at its next step.
void SimulatedBench::keep_servers_beside_stepping_thread() {
  const int cpu = ::sched_getcpu();
  if (cpu < 0 || cpu == servers_cpu_) return;
  servers_cpu_ = cpu;
  for (const auto& s : servers_)
    s->keep_on_cpu(cpu);
}

// The stepping thread runs the link's io_context itself: the records are in the bench end's
// receive queue once the send has returned, so reading them here costs no thread switch and no
// wake-up, where an io thread of its own woke on every step, and the step spun until it had
// caught up. The frames take the same path as before: recvmmsg, the record checks, the handler.
void SimulatedBench::wait_delivered() {
  io_.poll();
  if (!received_) return;
  const std::uint64_t sent = frames_sent_;
  const auto deadline = std::chrono::steady_clock::now() + delivery_timeout;
  while (received_() < sent) {
    const auto now = std::chrono::steady_clock::now();
    if (now > deadline) {
      ++delivery_timeouts_;
      return;
    }
    io_.run_one_for(deadline - now);
  }
}

}  // namespace devices::sim
