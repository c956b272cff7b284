#include "devices/sim/modbus_server.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <system_error>

#include <arpa/inet.h>
#include <fcntl.h>
#include <modbus.h>
#include <netinet/in.h>
#include <pthread.h>
#include <sched.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <unistd.h>

namespace devices::sim {

using modbus::Register;
using modbus::Table;

namespace {

std::pair<std::int64_t, std::int64_t> range_of(modbus::ValueType type) {
  switch (type) {
    case modbus::ValueType::int16:
      return {std::numeric_limits<std::int16_t>::min(), std::numeric_limits<std::int16_t>::max()};
    case modbus::ValueType::uint16:
      return {0, std::numeric_limits<std::uint16_t>::max()};
    case modbus::ValueType::int32:
      return {std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max()};
    case modbus::ValueType::uint32:
      return {0, std::numeric_limits<std::uint32_t>::max()};
    default:
      return {0, 1};
  }
}

}  // namespace

// --- RegisterImage -------------------------------------------------------------------------

RegisterImage::RegisterImage(const modbus::RegisterMap& map)
    : map_(&map), mapping_(modbus_mapping_new(65536, 65536, 65536, 65536)) {
  if (mapping_ == nullptr) throw std::bad_alloc();
  for (const Register& r : map.registers) {
    if (r.initial) set(r, *r.initial * r.unit_factor);
  }
  // Decimals may have come after the values they scale: set the values again.
  for (const Register& r : map.registers) {
    if (r.initial && !r.decimals_from.empty()) set(r, *r.initial * r.unit_factor);
  }
}

RegisterImage::~RegisterImage() {
  modbus_mapping_free(mapping_);
}

std::span<std::uint16_t> RegisterImage::words(const Register& reg) const {
  std::uint16_t* base =
      reg.table == Table::input_register ? mapping_->tab_input_registers : mapping_->tab_registers;
  return {base + reg.address, reg.width()};
}

int RegisterImage::decimals(const Register& reg) const {
  if (reg.decimals_from.empty()) return 0;
  return static_cast<int>(raw(map_->at(reg.decimals_from)));
}

std::int64_t RegisterImage::raw(const Register& reg) const {
  if (reg.table == Table::coil) return mapping_->tab_bits[reg.address] != 0 ? 1 : 0;
  if (reg.table == Table::discrete_input) return mapping_->tab_input_bits[reg.address] != 0 ? 1 : 0;
  return modbus::decode_raw(reg, words(reg));
}

double RegisterImage::get(const Register& reg) const {
  if (reg.table == Table::coil || reg.table == Table::discrete_input) {
    return static_cast<double>(raw(reg));
  }
  return modbus::decode(reg, words(reg), decimals(reg));
}

bool RegisterImage::bit(const Register& reg, std::string_view bit_name) const {
  const std::optional<int> index = reg.bit(bit_name);
  if (!index) throw std::logic_error(reg.name + " has no bit '" + std::string(bit_name) + "'");
  return ((static_cast<std::uint64_t>(raw(reg)) >> *index) & 1u) != 0;
}

void RegisterImage::set_raw(const Register& reg, std::int64_t raw_value) {
  if (reg.table == Table::coil) {
    mapping_->tab_bits[reg.address] = raw_value != 0 ? 1 : 0;
  } else if (reg.table == Table::discrete_input) {
    mapping_->tab_input_bits[reg.address] = raw_value != 0 ? 1 : 0;
  } else if (modbus::encode_raw(reg, raw_value, words(reg))) {
    // Out of the type's range: a real controller saturates its display value.
    const auto [lo, hi] = range_of(reg.type);
    modbus::encode_raw(reg, std::clamp(raw_value, lo, hi), words(reg));
  }
}

void RegisterImage::set(const Register& reg, double value_si) {
  if (reg.table == Table::coil || reg.table == Table::discrete_input) {
    set_raw(reg, value_si != 0.0 ? 1 : 0);
    return;
  }
  if (reg.type == modbus::ValueType::float32) {
    modbus::encode(reg, value_si, words(reg));
    return;
  }
  const double counts = std::round(value_si / reg.factor() * std::pow(10.0, decimals(reg)));
  set_raw(reg, static_cast<std::int64_t>(std::clamp(counts, -9.0e15, 9.0e15)));
}

std::uint16_t RegisterImage::control_word(std::uint16_t index) const {
  return mapping_->tab_registers[control::base + index];
}

void RegisterImage::set_control_word(std::uint16_t index, std::uint16_t value) {
  mapping_->tab_registers[control::base + index] = value;
}

// --- ModbusServer --------------------------------------------------------------------------

namespace {

std::system_error last_error(const std::string& what) {
  return std::system_error(errno, std::generic_category(), what);
}

bool overlaps_control(const modbus::Request& r) {
  return r.table == Table::holding_register && r.address + r.count > control::base &&
         r.address < control::base + control::size;
}

}  // namespace

ModbusServer::ModbusServer(std::string name, const modbus::RegisterMap& map,
                           std::unique_ptr<DeviceModel> model, const modbus::Endpoint& endpoint,
                           World& world, Clock& clock)
    : name_(std::move(name)),
      map_(&map),
      model_(std::move(model)),
      endpoint_(endpoint),
      world_(&world),
      clock_(&clock),
      image_(map) {
  for (const Register& r : map.registers) {
    if (r.table == Table::holding_register && r.address + r.width() > control::base &&
        r.address < control::base + control::size) {
      throw std::invalid_argument(name_ + ": profile register " + r.describe() +
                                  " lies in the simulator's control block 65280-65285");
    }
  }
  // Until the thread runs, a failure must undo what was opened: the destructor will not run.
  auto fail = [this](const std::string& what) {
    const std::system_error e = last_error(name_ + ": " + what);
    if (listen_fd_ >= 0) ::close(listen_fd_);
    if (ctx_ != nullptr) modbus_free(ctx_);
    for (const int fd : wake_) {
      if (fd >= 0) ::close(fd);
    }
    for (const int fd : reply_pair_) {
      if (fd >= 0) ::close(fd);
    }
    throw e;
  };
  if (::pipe2(wake_, O_CLOEXEC | O_NONBLOCK) != 0) fail("pipe2");
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, reply_pair_) != 0) fail("socketpair");
  if (endpoint_.kind == modbus::Endpoint::Kind::tcp) {
    const std::string port = std::to_string(endpoint_.port);
    ctx_ = modbus_new_tcp_pi(endpoint_.host.c_str(), port.c_str());
    if (ctx_ == nullptr) fail("modbus_new_tcp_pi");
    listen_fd_ = modbus_tcp_pi_listen(ctx_, 16);
    if (listen_fd_ < 0) fail("cannot listen on " + endpoint_.address());
    union {
      sockaddr any;
      sockaddr_in v4;
      sockaddr_in6 v6;
      sockaddr_storage storage;
    } addr{};
    socklen_t len = sizeof addr;
    ::getsockname(listen_fd_, &addr.any, &len);
    endpoint_.port = ntohs(addr.any.sa_family == AF_INET6 ? addr.v6.sin6_port : addr.v4.sin_port);
  } else {
    ctx_ = modbus_new_rtu(endpoint_.device.c_str(), endpoint_.baud, endpoint_.parity,
                          endpoint_.data_bits, endpoint_.stop_bits);
    if (ctx_ == nullptr) fail("modbus_new_rtu");
    modbus_set_slave(ctx_, endpoint_.unit);
    if (modbus_connect(ctx_) != 0) fail("cannot open " + endpoint_.device);
  }
  // modbus_receive() waits for a request's first byte without limit by default: bound it, so
  // that the thread can never hang on a line that said it was readable.
  modbus_set_indication_timeout(ctx_, 1, 0);
  {
    const std::lock_guard lock(mutex_);
    model_->start(image_);
    model_->refresh(image_);
  }
  thread_ = std::thread([this] { run(); });
}

ModbusServer::~ModbusServer() {
  const char stop = 's';
  [[maybe_unused]] const ssize_t n = ::write(wake_[1], &stop, 1);
  thread_.join();
  for (const int fd : clients_)
    ::close(fd);
  if (listen_fd_ >= 0) ::close(listen_fd_);
  if (endpoint_.kind == modbus::Endpoint::Kind::rtu) modbus_close(ctx_);
  modbus_free(ctx_);
  ::close(wake_[0]);
  ::close(wake_[1]);
  ::close(reply_pair_[0]);
  ::close(reply_pair_[1]);
}

bool ModbusServer::keep_on_cpu(int cpu) noexcept {
  if (cpu < 0 || cpu >= CPU_SETSIZE) return false;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return ::pthread_setaffinity_np(thread_.native_handle(), sizeof set, &set) == 0;
}

void ModbusServer::inject(const Fault& fault) {
  const std::lock_guard lock(mutex_);
  fault_ = fault;
}

Fault ModbusServer::fault() const {
  const std::lock_guard lock(mutex_);
  return fault_;
}

void ModbusServer::set_value(std::string_view register_name, double value_si) {
  const std::lock_guard lock(mutex_);
  world_->advance_to(clock_->seconds());
  const Register& r = map_->at(register_name);
  image_.set(r, value_si);
  modbus::Request req;
  req.table = r.table;
  req.address = r.address;
  req.count = static_cast<std::uint16_t>(r.width());
  req.write = true;
  req.function = r.table == Table::coil ? 0x0F : 0x10;
  model_->written(image_, req);
}

double ModbusServer::value(std::string_view register_name) {
  const std::lock_guard lock(mutex_);
  world_->advance_to(clock_->seconds());
  model_->refresh(image_);
  return image_.get(map_->at(register_name));
}

void ModbusServer::run() {
  if (endpoint_.kind == modbus::Endpoint::Kind::tcp) {
    serve_tcp();
  } else {
    serve_rtu();
  }
}

void ModbusServer::serve_tcp() {
  std::vector<std::uint8_t> query(MODBUS_TCP_MAX_ADU_LENGTH);
  for (;;) {
    fd_set read_set;
    FD_ZERO(&read_set);
    FD_SET(wake_[0], &read_set);
    FD_SET(listen_fd_, &read_set);
    int max_fd = std::max(wake_[0], listen_fd_);
    for (const int fd : clients_) {
      FD_SET(fd, &read_set);
      max_fd = std::max(max_fd, fd);
    }
    // The timeout only lets the world move on while nobody asks (a 100 ms tick).
    timeval tick{0, 100000};
    const int ready = ::select(max_fd + 1, &read_set, nullptr, nullptr, &tick);
    if (ready < 0 && errno != EINTR) return;
    if (FD_ISSET(wake_[0], &read_set)) return;
    if (ready <= 0) {
      world_->advance_to(clock_->seconds());
      continue;
    }
    if (FD_ISSET(listen_fd_, &read_set)) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
      if (fd >= 0) clients_.push_back(fd);
    }
    std::vector<int> closed;
    for (const int fd : std::vector<int>(clients_)) {
      if (!FD_ISSET(fd, &read_set)) continue;
      modbus_set_socket(ctx_, fd);
      const int length = modbus_receive(ctx_, query.data());
      if (length < 0 || (length > 0 && !handle(fd, query.data(), length))) closed.push_back(fd);
    }
    for (const int fd : closed) {
      ::close(fd);
      clients_.erase(std::remove(clients_.begin(), clients_.end(), fd), clients_.end());
    }
  }
}

void ModbusServer::serve_rtu() {
  std::vector<std::uint8_t> query(MODBUS_RTU_MAX_ADU_LENGTH);
  const int line = modbus_get_socket(ctx_);
  for (;;) {
    fd_set read_set;
    FD_ZERO(&read_set);
    FD_SET(wake_[0], &read_set);
    FD_SET(line, &read_set);
    timeval tick{0, 100000};
    const int ready = ::select(std::max(line, wake_[0]) + 1, &read_set, nullptr, nullptr, &tick);
    if (ready < 0 && errno != EINTR) return;
    if (FD_ISSET(wake_[0], &read_set)) return;
    if (ready <= 0) {
      world_->advance_to(clock_->seconds());
      continue;
    }
    const int length = modbus_receive(ctx_, query.data());
    if (length > 0) {
      handle(line, query.data(), length);
    } else if (length < 0) {
      // A broken frame (or a hung-up line): drop what is left and listen again, without
      // spinning on a line that keeps failing.
      modbus_flush(ctx_);
      if (errno != EMBBADCRC && errno != ETIMEDOUT)
        wire_clock_.sleep_for(std::chrono::milliseconds(10));
    }
  }
}

bool ModbusServer::take_fault(Fault& fault) {
  if (fault_.kind == FaultKind::none) return false;
  fault = fault_;
  if (fault_.count > 0 && --fault_.count == 0) fault_ = Fault{};
  return true;
}

bool ModbusServer::validate(const modbus::Request& r, std::uint8_t& exception) const {
  if (overlaps_control(r)) {
    const bool inside =
        r.address >= control::base && r.address + r.count <= control::base + control::size;
    exception = MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS;
    return inside;
  }
  // Every address must belong to a profile register, and a 32-bit value must be whole.
  const unsigned end = r.address + r.count;
  for (unsigned a = r.address; a < end;) {
    const Register* reg = map_->covering(r.table, static_cast<std::uint16_t>(a));
    if (reg == nullptr || reg->address < r.address || reg->address + reg->width() > end ||
        (r.write && reg->access == modbus::Access::read_only)) {
      exception = MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS;
      return false;
    }
    a = reg->address + static_cast<unsigned>(reg->width());
  }
  return true;
}

void ModbusServer::apply_control_write() {
  Fault f;
  f.kind = static_cast<FaultKind>(image_.control_word(0));
  if (f.kind > FaultKind::corrupt) f.kind = FaultKind::none;
  const std::uint16_t param = image_.control_word(1);
  f.delay = std::chrono::milliseconds(param);
  f.exception_code = param >= 1 && param <= 11 ? static_cast<std::uint8_t>(param) : 4;
  f.count = image_.control_word(2);
  fault_ = f;
  model_->control_axis_faults(image_.control_word(3));
}

std::vector<std::uint8_t> ModbusServer::build_reply(int fd, const std::uint8_t* query, int length) {
  // libmodbus applies the request to the mapping and writes the reply to the socket: let it
  // write into a socket pair, so that the reply can be held back (or broken) first. The pair is
  // the server's own, for every write (the turntable's heartbeat comes every 0.5 s of bench
  // time), and is empty between replies: a reply is one send of at most an ADU, read whole.
  modbus_set_socket(ctx_, reply_pair_[0]);
  modbus_reply(ctx_, query, length, image_.mapping());
  modbus_set_socket(ctx_, fd);
  std::vector<std::uint8_t> frame(MODBUS_TCP_MAX_ADU_LENGTH);
  const ssize_t n = ::recv(reply_pair_[1], frame.data(), frame.size(), MSG_DONTWAIT);
  frame.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
  return frame;
}

void ModbusServer::send_frame(int fd, const std::vector<std::uint8_t>& frame) {
  if (frame.empty()) return;
  const ssize_t sent = ::send(fd, frame.data(), frame.size(), MSG_NOSIGNAL);
  if (sent < 0 && errno == ENOTSOCK) {
    // A pty is not a socket (and raises no SIGPIPE): write() instead.
    [[maybe_unused]] const ssize_t w = ::write(fd, frame.data(), frame.size());
  }
}

bool ModbusServer::handle(int fd, const std::uint8_t* query, int length) {
  const bool rtu = endpoint_.kind == modbus::Endpoint::Kind::rtu;
  const int header = modbus_get_header_length(ctx_);
  const int checksum = rtu ? 2 : 0;
  if (length <= header + checksum) return true;
  const std::span<const std::uint8_t> pdu(query + header,
                                          static_cast<std::size_t>(length - header - checksum));
  const std::optional<modbus::Request> request = modbus::parse_request(pdu);
  ++requests_;
  const std::lock_guard lock(mutex_);
  world_->advance_to(clock_->seconds());
  modbus_set_socket(ctx_, fd);

  if (!request) {
    modbus_reply_exception(ctx_, query, MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
    return true;
  }
  if (overlaps_control(*request)) {
    std::uint8_t exception = 0;
    if (!validate(*request, exception)) {
      modbus_reply_exception(ctx_, query, exception);
      return true;
    }
    image_.set_control_word(4, static_cast<std::uint16_t>(writes_.load()));
    image_.set_control_word(5, static_cast<std::uint16_t>(requests_.load()));
    if (!request->write) {
      modbus_reply(ctx_, query, length, image_.mapping());
      return true;
    }
    const std::vector<std::uint8_t> reply = build_reply(fd, query, length);
    apply_control_write();  // before the client hears that the write is done
    send_frame(fd, reply);
    return true;
  }

  if (request->write) ++writes_;  // counted on arrival, whether or not it is then applied
  Fault f;
  if (take_fault(f)) {
    switch (f.kind) {
      case FaultKind::silent:
        return true;
      case FaultKind::drop:
        return rtu;  // TCP: the caller closes the connection
      case FaultKind::exception:
        modbus_reply_exception(ctx_, query, f.exception_code);
        return true;
      case FaultKind::late:
        wire_clock_.sleep_for(f.delay);
        world_->advance_to(clock_->seconds());
        break;
      case FaultKind::corrupt:
      case FaultKind::none:
        break;
    }
  }
  std::uint8_t exception = 0;
  if (!validate(*request, exception)) {
    modbus_reply_exception(ctx_, query, exception);
    return true;
  }
  model_->refresh(image_);
  if (!request->write && f.kind != FaultKind::corrupt) {
    modbus_reply(ctx_, query, length, image_.mapping());  // the fast path of every poll
    return true;
  }
  std::vector<std::uint8_t> reply = build_reply(fd, query, length);
  // A write acts on the world before the client hears that it is done.
  if (request->write) model_->written(image_, *request);
  if (f.kind == FaultKind::corrupt && !reply.empty()) {
    if (rtu) {
      reply.back() ^= 0xFF;  // the CRC no longer matches
    } else {
      reply[1] = static_cast<std::uint8_t>(reply[1] + 1);  // transaction id off by one
    }
  }
  send_frame(fd, reply);
  return true;
}

}  // namespace devices::sim
