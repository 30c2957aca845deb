// SPDX-License-Identifier: BSD-3-Clause
// The socketcan backend against a real kernel: run inside the VM of run_vcan_vm.sh (its
// /init creates vcan0 with the classic MTU, vcan1 with the CAN FD MTU, and vcan2 left
// down). A simulated A/D module sends frames through a second raw socket, with lost
// samples, missing, overtaken and duplicated parts, foreign and malformed frames, error
// frames, error-passive and bus-off, a flood the socket queue drops (SO_RXQ_OVFL); the
// backend's frames, counters and bus state (Source::bus()) are checked. Prints
// "vcan-test: PASS" (exit 0) or "vcan-test: FAIL ..." lines (exit 1).
#define EIGEN_RUNTIME_NO_MALLOC
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "parakin/drivers/socketcan.hpp"
#include "parakin/sim/random.hpp"
#include "support/allocation_counter.hpp"

namespace {

using namespace parakin;
using device::ChannelStatus;
using device::ReadStatus;
using drivers::CanLayout;
using drivers::RawCounts;
using drivers::SocketCanOptions;
using drivers::SocketCanSource;

int failures = 0;

#define CHECK(cond)                                                          \
  do {                                                                       \
    if (!(cond)) {                                                           \
      std::printf("vcan-test: FAIL %s:%d: %s\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                            \
    }                                                                        \
  } while (0)

std::int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void settle() { usleep(20'000); }  // let the kernel's receive path deliver what was sent

/// The simulated A/D module: a raw socket sending the layout's frames.
class Module {
 public:
  Module(const char* ifname, const CanLayout& layout) : layout_(layout), socket_(::socket(PF_CAN, SOCK_RAW, CAN_RAW)) {
    if (socket_ < 0) throw std::runtime_error(std::string("module socket: ") + std::strerror(errno));
    const int on = 1;
    if (layout.fd) setsockopt(socket_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on);
    sockaddr_can a{};
    a.can_family = AF_CAN;
    a.can_ifindex = int(if_nametoindex(ifname));
    if (bind(socket_, reinterpret_cast<sockaddr*>(&a), sizeof a) < 0)
      throw std::runtime_error(std::string("module bind: ") + std::strerror(errno));
  }
  ~Module() { ::close(socket_); }

  void send(const canfd_frame& f, bool fd) {
    const std::size_t n = fd ? CANFD_MTU : CAN_MTU;
    if (::write(socket_, &f, n) != ssize_t(n)) {
      std::printf("vcan-test: FAIL write id 0x%x: %s\n", f.can_id, std::strerror(errno));
      ++failures;
    }
  }
  void part(int k, std::uint64_t seq, const RawCounts& c) {
    canfd_frame f;
    drivers::encode_part(layout_, k, seq, c, f);
    send(f, layout_.fd);
  }
  /// Every part of sample `seq` but `skip`.
  void sample(std::uint64_t seq, const RawCounts& c, int skip = -1) {
    for (int k = 0; k < layout_.parts(); ++k)
      if (k != skip) part(k, seq, c);
  }
  void error(canid_t classes, std::uint8_t data1 = 0) {
    canfd_frame f{};
    f.can_id = CAN_ERR_FLAG | classes;
    f.len = CAN_ERR_DLC;
    f.data[1] = data1;
    send(f, false);
  }
  void raw(canid_t id, int len, bool fd) {
    canfd_frame f{};
    f.can_id = id;
    f.len = std::uint8_t(len);
    send(f, fd);
  }

 private:
  CanLayout layout_;
  int socket_;
};

RawCounts random_counts(sim::Random& rng) {
  RawCounts c{};
  for (auto& v : c) v = std::uint16_t(1024 + rng.next() % 2049);
  return c;
}

bool same_counts(const CanLayout& l, const device::Frame& f, const RawCounts& c) {
  for (int ch = l.first_channel; ch < l.first_channel + l.channel_count; ++ch)
    if (f.status[ch] != ChannelStatus::ok || f.counts[ch] != c[ch]) return false;
  return true;
}

ReadStatus read_within(SocketCanSource& source, device::Frame& f, std::int64_t ms) {
  return source.read(now_ns() + ms * 1'000'000, f);
}

void expect_message(const SocketCanOptions& o, const std::string& expected) {
  try {
    SocketCanSource s(o);
    std::printf("vcan-test: FAIL no error for %s (expected \"%s\")\n", o.interface.c_str(), expected.c_str());
    ++failures;
  } catch (const std::exception& e) {
    if (e.what() != expected) {
      std::printf("vcan-test: FAIL message \"%s\" (expected \"%s\")\n", e.what(), expected.c_str());
      ++failures;
    }
  }
}

void configuration_errors() {
  SocketCanOptions o;
  o.interface = "can9";
  expect_message(o, "socketcan: interface can9: No such device");
  o.interface = "lo";
  expect_message(o, "socketcan: interface lo: not a CAN interface");
  o.interface = "vcan2";
  expect_message(o, "socketcan: interface vcan2: is down (ip link set vcan2 up)");
  o.interface = "vcan0";
  o.layout.fd = true;
  expect_message(o,
                 "socketcan: interface vcan0: not CAN FD capable (MTU 16, CAN FD needs 72) but the layout is CAN FD");
  std::printf("vcan-test: configuration errors done\n");
}

/// The scripted faults, one after another, with the backend sampled by the loop.
void scripted(const char* ifname, CanLayout layout) {
  layout.sample_period_ns = 100'000'000;  // expiry after 150 ms: far above the VM's jitter
  SocketCanOptions o;
  o.interface = ifname;
  o.layout = layout;
  SocketCanSource source(o);
  Module module(ifname, layout);
  sim::Random rng(layout.fd ? 11 : 10);
  device::Frame f;
  const bool multipart = layout.parts() > 1;

  // A complete sample, its age.
  RawCounts c = random_counts(rng);
  module.sample(0, c);
  CHECK(read_within(source, f, 1000) == ReadStatus::frame);
  CHECK(f.seq == 0 && same_counts(layout, f, c));
  const std::int64_t age = now_ns() - f.t_mono_ns;
  CHECK(age >= 0 && age < 1'000'000'000);
  CHECK(read_within(source, f, 30) == ReadStatus::timeout);

  // Sampled by the loop: the newest of several, the rest superseded.
  for (std::uint64_t s = 1; s <= 5; ++s) module.sample(s, c = random_counts(rng));
  settle();
  CHECK(read_within(source, f, 1000) == ReadStatus::frame);
  CHECK(f.seq == 5 && same_counts(layout, f, c));
  CHECK(source.can_counters().superseded == 4);

  if (multipart) {
    // A missing part: the sample is closed at its expiry with those channels stale.
    const RawCounts before = c;
    module.sample(6, c = random_counts(rng), 2);
    const std::int64_t t0 = now_ns();
    CHECK(read_within(source, f, 1000) == ReadStatus::frame);
    CHECK(now_ns() - t0 >= 100'000'000);  // waited for the expiry, not for the deadline
    CHECK(f.seq == 6 && f.status[18] == ChannelStatus::ok && f.counts[18] == c[18]);
    CHECK(f.status[24] == ChannelStatus::stale && f.counts[24] == before[24]);
    CHECK(source.can_counters().codec.partial == 1);
    module.part(2, 6, c);  // after its sample was closed: late
    CHECK(read_within(source, f, 30) == ReadStatus::timeout);
    CHECK(source.counters().late == 1);
  }

  // A lost sample.
  module.sample(8, c = random_counts(rng));
  CHECK(read_within(source, f, 1000) == ReadStatus::frame);
  CHECK(f.seq == 8 && source.counters().lost == (multipart ? 1 : 2));

  if (multipart) {
    // Sample 9's last part overtaken by sample 10's first: still used.
    const RawCounts c9 = random_counts(rng);
    c = random_counts(rng);
    for (int k = 0; k < layout.parts() - 1; ++k) module.part(k, 9, c9);
    module.part(0, 10, c);
    module.part(layout.parts() - 1, 9, c9);
    for (int k = 1; k < layout.parts(); ++k) module.part(k, 10, c);
    settle();
    CHECK(read_within(source, f, 1000) == ReadStatus::frame);
    CHECK(f.seq == 10 && same_counts(layout, f, c));
    CHECK(source.counters().out_of_order == 1 && source.can_counters().codec.partial == 1);
  }

  // A duplicated part; foreign IDs and remote frames are filtered out by the kernel; a
  // module ID with the wrong frame type or length is malformed.
  module.sample(11, c = random_counts(rng));
  module.part(0, 11, c);
  module.raw(layout.base_id + std::uint32_t(layout.parts()), 8, false);
  module.raw(layout.base_id - 1, 8, false);
  module.raw(layout.base_id | CAN_RTR_FLAG, 0, false);
  module.raw(layout.base_id, layout.fd ? 8 : 3, false);
  settle();
  CHECK(read_within(source, f, 1000) == ReadStatus::frame);
  CHECK(f.seq == 11 && same_counts(layout, f, c));
  CHECK(read_within(source, f, 30) == ReadStatus::timeout);
  CHECK(source.can_counters().codec.duplicates == 1);
  CHECK(source.counters().foreign == 0);
  CHECK(source.can_counters().codec.malformed == 1);

  // Error frames (vcan passes a raw socket's on; a real controller's kernel driver sends
  // them): the bus's state through Source::bus(); error-passive keeps the samples coming,
  // bus-off fails reads until the controller restarts.
  const std::uint64_t errors = source.counters().error_frames;
  CHECK(source.bus().state == device::BusState::error_active && source.bus().error_frames == 0);
  module.error(CAN_ERR_PROT);
  module.error(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW);
  settle();
  CHECK(read_within(source, f, 30) == ReadStatus::timeout);
  CHECK(source.counters().error_frames == errors + 2);
  CHECK(source.can_counters().codec.bus.controller_overflows == 1);
  CHECK(source.bus().controller_overflows == 1 && source.bus().error_frames == 2);
  module.error(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE);
  module.sample(12, c = random_counts(rng));
  CHECK(read_within(source, f, 1000) == ReadStatus::frame);
  CHECK(f.seq == 12 && same_counts(layout, f, c));
  CHECK(source.bus().state == device::BusState::error_passive && source.bus().passives == 1);
  module.error(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE);
  module.error(CAN_ERR_BUSOFF);
  settle();
  CHECK(read_within(source, f, 30) == ReadStatus::failed);
  CHECK(source.counters().bus_off == 1);
  CHECK(source.bus().state == device::BusState::bus_off && source.bus().bus_offs == 1);
  CHECK(read_within(source, f, 30) == ReadStatus::failed);
  module.error(CAN_ERR_RESTARTED);
  module.sample(13, c = random_counts(rng));
  CHECK(read_within(source, f, 1000) == ReadStatus::frame);
  CHECK(f.seq == 13 && same_counts(layout, f, c));
  CHECK(source.bus().state == device::BusState::error_active && source.bus().restarts == 1);
  CHECK(source.bus().rx_queue_dropped == 0);

  // A flood the loop does not read: the kernel drops on the full socket queue and says so
  // with the first frame queued after the drops.
  for (std::uint64_t s = 14; s < 14 + 2000; ++s) module.sample(s, c);
  settle();
  std::uint64_t newest = 0;
  while (read_within(source, f, 30) == ReadStatus::frame) newest = f.seq;
  module.sample(newest + 2, c = random_counts(rng));
  CHECK(read_within(source, f, 1000) == ReadStatus::frame);
  CHECK(f.seq == newest + 2 && same_counts(layout, f, c));
  const drivers::SocketCanCounters k = source.can_counters();
  std::printf("vcan-test: %s flood of 2000 samples: %llu frames dropped by the socket\n", ifname,
              (unsigned long long)k.socket_dropped);
  CHECK(k.socket_dropped > 0);
  CHECK(source.bus().rx_queue_dropped == k.socket_dropped);  // what hcd's stats packet carries

  // The interface goes down under the backend, and up again.
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, ifname, IFNAMSIZ - 1);
  const int control = ::socket(AF_INET, SOCK_DGRAM, 0);
  ioctl(control, SIOCGIFFLAGS, &ifr);
  ifr.ifr_flags = short(ifr.ifr_flags & ~IFF_UP);
  CHECK(ioctl(control, SIOCSIFFLAGS, &ifr) == 0);
  CHECK(read_within(source, f, 30) == ReadStatus::failed);
  CHECK(read_within(source, f, 30) == ReadStatus::failed);
  CHECK(source.can_counters().socket_errors == 1);
  ifr.ifr_flags = short(ifr.ifr_flags | IFF_UP);
  CHECK(ioctl(control, SIOCSIFFLAGS, &ifr) == 0);
  ::close(control);
  Module again(ifname, layout);  // the first module's socket saw the error too
  again.sample(newest + 3, c = random_counts(rng));
  CHECK(read_within(source, f, 1000) == ReadStatus::frame);
  CHECK(f.seq == newest + 3 && same_counts(layout, f, c));

  // read() does not allocate.
  long allocations = 0;
  for (std::uint64_t s = newest + 4; s < newest + 14; ++s) {
    again.sample(s, c = random_counts(rng));
    allocations += test::allocations_in([&] { read_within(source, f, 1000); });
    CHECK(f.seq == s && same_counts(layout, f, c));
  }
  CHECK(allocations == 0);
  std::printf("vcan-test: %s scripted done\n", ifname);
}

/// A seeded random stream read in order (Pacing::source): every sample not lost comes out,
/// in order, with the values sent; parts dropped are stale.
void random_stream(const char* ifname, CanLayout layout, std::uint64_t seed) {
  layout.sample_period_ns = 100'000'000;
  SocketCanOptions o;
  o.interface = ifname;
  o.layout = layout;
  o.pacing = device::Pacing::source;
  SocketCanSource source(o);
  CHECK(source.pacing() == device::Pacing::source);
  Module module(ifname, layout);
  sim::Random rng(seed);
  std::map<std::uint64_t, RawCounts> sent;
  std::map<std::uint64_t, int> skipped;
  std::vector<device::Frame> got;
  std::uint64_t lost = 0, partial = 0, duplicates = 0;
  const int samples = 250;
  device::Frame f;
  for (std::uint64_t s = 0; s < std::uint64_t(samples); ++s) {
    const double u = rng.uniform();
    sent[s] = random_counts(rng);
    if (s > 0 && s + 1 < std::uint64_t(samples) && u < 0.1) {
      ++lost;
      continue;
    }
    int skip = -1;
    if (layout.parts() > 1 && s + 1 < std::uint64_t(samples) && u < 0.2) {
      skip = int(rng.next() % unsigned(layout.parts()));
      skipped[s] = skip;
      ++partial;
    }
    module.sample(s, sent[s], skip);
    if (u > 0.9) {
      module.part(0, s, sent[s]);
      ++duplicates;
    }
    while (read_within(source, f, 2) == ReadStatus::frame) got.push_back(f);
  }
  while (read_within(source, f, 200) == ReadStatus::frame) got.push_back(f);
  CHECK(got.size() == samples - lost);
  std::uint64_t previous = 0;
  int wrong = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const device::Frame& g = got[i];
    if (i > 0 && g.seq <= previous) ++wrong;
    previous = g.seq;
    const RawCounts& c = sent[g.seq];
    for (int j = 0; j < layout.channel_count; ++j) {
      const int ch = layout.first_channel + j;
      const bool dropped = skipped.count(g.seq) && skipped[g.seq] == j / drivers::can_channels_per_part;
      if (dropped ? g.status[ch] == ChannelStatus::ok : (g.status[ch] != ChannelStatus::ok || g.counts[ch] != c[ch]))
        ++wrong;
    }
  }
  CHECK(wrong == 0);
  const drivers::SocketCanCounters k = source.can_counters();
  CHECK(k.codec.source.lost == lost);
  CHECK(k.codec.partial == partial);
  CHECK(k.codec.duplicates == duplicates);
  CHECK(k.superseded == 0 && k.socket_dropped == 0);
  std::printf("vcan-test: %s %s random stream: %zu samples, %llu lost, %llu partial, %llu duplicates\n", ifname,
              layout.fd            ? "CAN FD"
              : layout.extended_id ? "29-bit classic"
                                   : "classic",
              got.size(), (unsigned long long)lost, (unsigned long long)partial, (unsigned long long)duplicates);
}

}  // namespace

int main() {
  const std::int64_t t0 = now_ns();
  try {
    configuration_errors();
    CanLayout fd;
    fd.fd = true;
    scripted("vcan0", CanLayout{});
    scripted("vcan1", fd);
    random_stream("vcan0", CanLayout{}, 21);
    random_stream("vcan1", fd, 22);
    CanLayout extended;  // 29-bit IDs, all 32 channels in 11 classic parts
    extended.extended_id = true;
    extended.base_id = 0x18FF0000;
    extended.first_channel = 0;
    extended.channel_count = 32;
    random_stream("vcan0", extended, 23);
  } catch (const std::exception& e) {
    std::printf("vcan-test: FAIL exception: %s\n", e.what());
    ++failures;
  }
  std::printf("vcan-test: %.2f s in the guest\n", double(now_ns() - t0) * 1e-9);
  std::printf(failures ? "vcan-test: FAIL (%d checks)\n" : "vcan-test: PASS\n", failures);
  std::fflush(stdout);
  return failures ? 1 : 0;
}
