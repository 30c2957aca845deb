// SPDX-License-Identifier: BSD-3-Clause
#include "loop.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "parakin/device/clock.hpp"

namespace parakin::hcd {
namespace {

void sleep_until(std::int64_t t_ns) noexcept {
  timespec ts{time_t(t_ns / 1000000000), long(t_ns % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {}
}

/// Busy-waits to t_ns: the core never idles, so it wakes with no exit from an idle state
/// (or, in a VM, no halt of the vCPU) and with its caches and predictors as it left them.
void spin_until(std::int64_t t_ns) noexcept {
  while (device::monotonic_ns() < t_ns) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
}

std::uint32_t saturate_u32(std::int64_t x) noexcept {
  return x < 0 ? 0u : x > std::int64_t(UINT32_MAX) ? UINT32_MAX : std::uint32_t(x);
}

/// Element `rank` of the first n values (reorders them).
std::uint32_t order_statistic(std::vector<std::uint32_t>& v, std::size_t n, std::size_t rank) noexcept {
  if (n == 0) return 0;
  rank = std::min(rank, n - 1);
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(rank), v.begin() + std::ptrdiff_t(n));
  return v[rank];
}

}  // namespace

Loop::Loop(device::Source& source, ModelState& model, const estimation::Settings& estimation,
           const LoopOptions& options, UdpSender& sender)
    : source_(source),
      model_(&model),
      estimator_(estimation),
      rehearsal_(estimation, estimation::Estimator<double>::Role::rehearsal),
      options_(options),
      sender_(sender) {
  period_ns_ = std::int64_t(std::llround(1e9 / options.rate_hz));
  cycle_limit_ = options.duration_s > 0
                     ? std::max<std::uint64_t>(1, std::uint64_t(std::llround(options.duration_s * options.rate_hz)))
                     : 0;
  cycles_per_stats_ = std::max<std::uint64_t>(1, std::uint64_t(std::llround(options.rate_hz)));
  compute_ns_.assign(cycles_per_stats_ + 8, 0);
  jitter_ns_.assign(cycles_per_stats_ + 8, 0);
  estimator_.set_model(&model);
  rehearsal_.set_model(&model);
  packet_.device_id = options.device_id;
  packet_.version = options.stream_version;
  stats_.version = options.stream_version;
}

bool Loop::cycle(std::int64_t wake_ns, std::int64_t read_deadline_ns) noexcept {
  const std::uint64_t n = cycles_.load(std::memory_order_relaxed);
  if (cycle_limit_ && n >= cycle_limit_) return false;
  std::uint16_t extra = pending_flags_;
  pending_flags_ = 0;
  if (ModelState* m = offered_model_.exchange(nullptr, std::memory_order_acq_rel)) {
    model_ = m;
    estimator_.set_model(m);
    rehearsal_.set_model(m);
    extra |= stream::flag::model_reloaded;
    events_.model_applied.fetch_add(1, std::memory_order_relaxed);
  }
  if (clear_requested_.exchange(false, std::memory_order_relaxed)) {
    estimator_.reset();
    rehearsal_.reset();
  }
  if (options_.warm_up && last_fresh_) rehearsal_.step(frame_);

  const device::ReadStatus status = source_.read(read_deadline_ns, frame_);
  if (status == device::ReadStatus::end_of_stream) return false;
  const std::int64_t t0 = device::monotonic_ns();
  // The bus: passive or off now, or it went off or dropped frames since the previous cycle.
  const device::BusCounters bus = source_.bus();
  const bool bus_fault = bus.state >= device::BusState::error_passive || bus.bus_offs > bus_.bus_offs ||
                         bus.rx_queue_dropped > bus_.rx_queue_dropped ||
                         bus.controller_overflows > bus_.controller_overflows;
  bus_ = bus;
  if (bus_fault) {
    extra |= stream::flag::bus_fault;
    ++bus_fault_cycles_;
  }
  const bool fresh = status == device::ReadStatus::frame;
  // A cycle starts when the loop wakes, or, when the source paces, when its frame arrives.
  last_start_ns_ = source_.pacing() == device::Pacing::loop ? wake_ns : t0;
  last_fresh_ = fresh;
  const std::uint64_t invalid_before = estimator_.invalid_cycles();
  if (fresh) {
    if (drivers::RecordingWriter* w = recorder_.load(std::memory_order_acquire)) w->push(frame_);
    if (have_frame_seq_ && frame_.seq > last_frame_seq_ + 1) lost_input_ += frame_.seq - last_frame_seq_ - 1;
    have_frame_seq_ = true;
    last_frame_seq_ = frame_.seq;
  }
  const estimation::Estimate<double>& e = fresh ? estimator_.step(frame_) : estimator_.hold();
  if (fresh) {
    published_counts_.store(estimator_.filtered_counts());
    published_health_.store(e.health);
  }
  const std::uint64_t invalid = estimator_.invalid_cycles();
  const auto hold_cycles = std::uint64_t(estimator_.settings().hold_cycles);
  if (invalid == 0 && invalid_before >= hold_cycles) {
    events_.recovered_after.store(invalid_before, std::memory_order_relaxed);
    events_.recovered_seq.store(n, std::memory_order_relaxed);
    events_.recovered.fetch_add(1, std::memory_order_release);
  }
  if (invalid > 0) ++invalid_cycles_;
  if (invalid == hold_cycles) {
    events_.input_lost_seq.store(n, std::memory_order_relaxed);
    events_.input_lost.fetch_add(1, std::memory_order_release);
  }
  to_packet(e, options_.T_W0, model_->metres_per_unit, packet_);
  packet_.flags = std::uint16_t((packet_.flags | extra) & stream::flags_of_version(options_.stream_version));

  packet_.seq = n;
  packet_.device_id = options_.device_id;
  packet_.t_unix_ns = std::uint64_t(device::realtime_ns());
  const std::uint32_t compute = saturate_u32(device::monotonic_ns() - t0);
  packet_.compute_ns = compute;
  latest_flags_.store(packet_.flags, std::memory_order_relaxed);
  std::uint8_t buffer[stream::max_packet_size];
  sender_.send(buffer, stream::encode(packet_, buffer));
  published_pose_.store(packet_);

  record_interval(last_start_ns_, compute);
  cycles_.store(n + 1, std::memory_order_release);
  if ((n + 1) % cycles_per_stats_ == 0) emit_stats(device::monotonic_ns());
  return !(cycle_limit_ && n + 1 >= cycle_limit_);
}

void to_packet(const estimation::Estimate<double>& e, const Transform<double>& T_W0, double metres_per_unit,
               stream::PosePacket& out) noexcept {
  const Vector3<double> p_W = T_W0.R * (metres_per_unit * e.T_0E.p) + T_W0.p;
  const Eigen::Vector4d q_WE = quaternion_from_rotation<double>(T_W0.R * e.T_0E.R);
  const Vector3<double> v_W = T_W0.R * (metres_per_unit * e.v_0), w_W = T_W0.R * e.w_0;
  for (int k = 0; k < 3; ++k) {
    out.position[k] = p_W[k];
    out.linear_velocity[k] = v_W[k];
    out.angular_velocity[k] = w_W[k];
  }
  for (int k = 0; k < 4; ++k) out.quaternion[k] = q_WE[k];
  // The covariance to the world frame and metres: position by metres_per_unit, both blocks
  // rotated by R_W0; exactly symmetric, as the wire's upper triangle gives it back.
  Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
  J.topLeftCorner<3, 3>() = metres_per_unit * T_W0.R;
  J.bottomRightCorner<3, 3>() = T_W0.R;
  const Eigen::Matrix<double, 6, 6> C_W = J * e.covariance * J.transpose();
  Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(out.covariance.data()) = 0.5 * (C_W + C_W.transpose());
  out.flags = e.flags;
  out.t_mono_ns = std::uint64_t(e.t_ns);
  out.buttons = e.buttons;
  out.modes = e.modes;
  out.isolated_channel = e.isolated_channel >= 0 ? std::uint8_t(e.isolated_channel) : stream::no_channel;
}

void Loop::record_interval(std::int64_t wake_ns, std::uint32_t compute_ns) noexcept {
  if (interval_n_ < compute_ns_.size()) compute_ns_[interval_n_++] = compute_ns;
  compute_max_ = std::max(compute_max_, compute_ns);
  if (last_wake_ns_ != 0) {
    const std::int64_t jitter = (wake_ns - last_wake_ns_) - period_ns_;
    const std::uint32_t magnitude = saturate_u32(jitter < 0 ? -jitter : jitter);
    if (jitter_n_ < jitter_ns_.size()) jitter_ns_[jitter_n_++] = magnitude;
    jitter_max_ = std::max(jitter_max_, magnitude);
    ++histogram_[std::size_t(stream::jitter_bucket(jitter))];
  }
  last_wake_ns_ = wake_ns;
}

void Loop::emit_stats(std::int64_t now_ns) noexcept {
  stream::StatsPacket& s = stats_;
  s.flags = packet_.flags;
  s.seq = packet_.seq;
  s.t_mono_ns = std::uint64_t(now_ns);
  s.t_unix_ns = std::uint64_t(device::realtime_ns());
  s.rate_hz = std::uint32_t(std::llround(options_.rate_hz));
  s.interval_ms = saturate_u32((now_ns - interval_start_ns_) / 1000000);
  s.cycles = cycles_.load(std::memory_order_relaxed);
  s.overruns = overruns_;
  s.lost_input_frames = lost_input_;
  s.invalid_cycles = invalid_cycles_;
  s.compute_p50_ns = order_statistic(compute_ns_, interval_n_, interval_n_ / 2);
  s.compute_p99_ns = order_statistic(compute_ns_, interval_n_, interval_n_ * 99 / 100);
  s.compute_max_ns = compute_max_;
  s.jitter_p99_ns = order_statistic(jitter_ns_, jitter_n_, jitter_n_ * 99 / 100);
  s.jitter_max_ns = jitter_max_;
  s.device_id = options_.device_id;
  s.backend =
      std::uint8_t(options_.backend == Backend::canopen && s.version < 3 ? Backend::socketcan : options_.backend);
  static_assert(std::uint8_t(device::BusState::bus_off) == std::uint8_t(stream::BusState::bus_off));
  s.bus_state = stream::BusState(std::uint8_t(bus_.state));
  s.bus_error_frames = bus_.error_frames;
  s.bus_warnings = bus_.warnings;
  s.bus_passives = bus_.passives;
  s.bus_offs = bus_.bus_offs;
  s.bus_restarts = bus_.restarts;
  s.rx_queue_dropped = bus_.rx_queue_dropped;
  s.controller_overflows = bus_.controller_overflows;
  s.bus_fault_cycles = bus_fault_cycles_;
  const ModelState* m = model_;
  s.model_hash = m->hash;
  s.model_name.fill('\0');
  // At most 64 bytes, cut at a UTF-8 character boundary.
  std::size_t name_size = std::min(m->name().size(), s.model_name.size());
  while (name_size > 0 && name_size < m->name().size() && (std::uint8_t(m->name()[name_size]) & 0xC0u) == 0x80u)
    --name_size;
  std::memcpy(s.model_name.data(), m->name().data(), name_size);
  s.jitter_histogram = histogram_;
  std::uint8_t buffer[stream::max_packet_size];
  sender_.send(buffer, stream::encode(s, buffer));
  published_stats_.store(s);
  interval_n_ = jitter_n_ = 0;
  compute_max_ = jitter_max_ = 0;
  histogram_.fill(0);
  interval_start_ns_ = now_ns;
}

void Loop::run() {
  if (options_.realtime) {
    std::string warnings;
    const bool fifo = apply_realtime(options_.priority, options_.cpu, warnings);
    if (options_.spin && fifo) warn_if_rt_throttled(warnings);
    if (!warnings.empty()) std::fputs(warnings.c_str(), stderr);
  }
  // Loop pacing: sleep to each deadline, then take the source's newest frame. Source
  // pacing: wait for the frame expected one period after the last, until half a period
  // past it; a frame that does not come makes a stale cycle on the same grid.
  const bool loop_paced = source_.pacing() == device::Pacing::loop;
  interval_start_ns_ = device::monotonic_ns();
  std::int64_t next = interval_start_ns_ + period_ns_;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (loop_paced) options_.spin ? spin_until(next) : sleep_until(next);
    const std::int64_t wake = device::monotonic_ns();
    if (!cycle(wake, next + period_ns_ / 2)) break;
    next = !loop_paced && last_fresh_ ? last_start_ns_ + period_ns_ : next + period_ns_;
    const std::int64_t end = device::monotonic_ns();
    if (end > next) {
      ++overruns_;
      pending_flags_ |= stream::flag::overrun;
      // More than a whole period late: resume on the grid instead of racing to catch up.
      if (end > next + period_ns_) next += (end - next) / period_ns_ * period_ns_;
    }
  }
}

bool apply_realtime(int priority, int cpu, std::string& warnings) {
  sched_param sp{};
  sp.sched_priority = priority;
  const int fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (fifo != 0)
    warnings += "hcd: warning: SCHED_FIFO priority " + std::to_string(priority) + " not permitted (" +
                std::strerror(fifo) + "): running with normal scheduling, expect jitter (LimitRTPRIO)\n";
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set); rc != 0)
      warnings += "hcd: warning: cannot pin the loop to CPU " + std::to_string(cpu) + " (" + std::strerror(rc) + ")\n";
  }
  return fifo == 0;
}

void warn_if_rt_throttled(std::string& warnings) {
  std::FILE* f = std::fopen("/proc/sys/kernel/sched_rt_runtime_us", "r");
  long runtime = -1;
  if (f) {
    if (std::fscanf(f, "%ld", &runtime) != 1) runtime = -1;
    std::fclose(f);
  }
  if (runtime >= 0)
    warnings += "hcd: warning: spin under SCHED_FIFO with RT throttling on (kernel.sched_rt_runtime_us " +
                std::to_string(runtime) + "): the loop will be stopped for tens of ms every second; set it to -1\n";
}

void lock_memory(std::string& warnings) {
  // MCL_FUTURE also locks (and so populates) every later mapping, thread stacks included: a
  // small RLIMIT_MEMLOCK would make the threads fail to start, so lock only with room.
  rlimit limit{};
  constexpr rlim_t needed = rlim_t(256) << 20;
  if (::geteuid() != 0 && getrlimit(RLIMIT_MEMLOCK, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY &&
      limit.rlim_cur < needed) {
    warnings += "hcd: warning: memory lock limit " + std::to_string(limit.rlim_cur >> 10) +
                " kB too small to lock hcd: page faults may delay cycles (LimitMEMLOCK=infinity)\n";
    return;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    warnings += std::string("hcd: warning: mlockall not permitted (") + std::strerror(errno) +
                "): page faults may delay cycles (LimitMEMLOCK)\n";
}

}  // namespace parakin::hcd
