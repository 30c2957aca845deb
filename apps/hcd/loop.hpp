// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// hcd's real-time loop: periodic on CLOCK_MONOTONIC absolute deadlines, one estimator step
/// per cycle (estimation/estimator.hpp), a pose packet every cycle and a stats packet every second to the UDP
/// destinations. The Source is injected, so tests run the loop on any backend. Construct
/// and configure outside the loop (allocates); cycle() — the loop body — is real-time safe:
/// no allocation, no locks, no blocking call beyond the source's read and the non-blocking
/// send. Other threads talk to a running loop through atomics only (stop, model hand-over,
/// recorder hand-over, the latest pose and stats through a sequence lock).

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "model_state.hpp"
#include "parakin/device/source.hpp"
#include "parakin/drivers/recording.hpp"
#include "parakin/stream/packet.hpp"
#include "udp.hpp"

namespace parakin::hcd {

/// The stats packet's backend byte (canopen from protocol version 3; a CAN backend, 1, before).
enum class Backend : std::uint8_t { sim = 0, socketcan = 1, replay = 2, canopen = 3 };

/// A value one thread (the loop) publishes and others read, through a sequence lock: the
/// writer never waits; a reader retries while a write is under way.
template <class T>
class Published {
 public:
  void store(const T& value) noexcept {
    const std::uint32_t v = version_.load(std::memory_order_relaxed);
    version_.store(v + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    value_ = value;
    have_ = true;
    version_.store(v + 2, std::memory_order_release);
  }
  /// False (and `out` unspecified) before the first store.
  bool load(T& out) const noexcept {
    for (;;) {
      const std::uint32_t v1 = version_.load(std::memory_order_acquire);
      if (v1 & 1u) continue;
      const bool have = have_;
      out = value_;
      std::atomic_thread_fence(std::memory_order_acquire);
      if (version_.load(std::memory_order_relaxed) == v1) return have;
    }
  }

 private:
  std::atomic<std::uint32_t> version_{0};
  T value_{};
  bool have_ = false;
};

/// The loop rates hcd runs at, Hz (the `rate` key, a replayed recording's rate).
inline constexpr double min_rate_hz = 1, max_rate_hz = 10000;

struct LoopOptions {
  double rate_hz = 1000;
  double duration_s = 0;  ///< stop after round(duration_s * rate_hz) cycles; 0: until stop()
  std::uint8_t device_id = 0;
  Backend backend = Backend::sim;
  Transform<double> T_W0;  ///< mounting: F0 in the world frame of the stream, metres
  bool realtime = true;    ///< try SCHED_FIFO (and the CPU below) in run()
  int priority = 80;       ///< SCHED_FIFO priority
  int cpu = -1;            ///< pin the loop thread to this CPU; -1: no affinity
  /// Busy-wait to each deadline instead of sleeping: for a core given to hcd alone (`cpu`,
  /// isolcpus), which it then keeps 100% busy. Loop-paced sources only.
  bool spin = false;
  /// Before each read, run the estimator on the previous frame with a copy of its state
  /// (Estimator::Role::rehearsal), outputs discarded: the live step that follows finds its
  /// code and data in the caches. About twice the CPU per cycle for a shorter read-to-send.
  bool warm_up = true;
  /// The stream's protocol version (stream::oldest_protocol_version..protocol_version): 2
  /// for clients that predate the bus state and the bus-fault flag, 1 for those that
  /// predate the covariance. A packet carries only the flags and values its version defines.
  std::uint8_t stream_version = stream::protocol_version;
};

/// What the loop reports to the thread that logs (monotonic counters and the latest values).
struct LoopEvents {
  std::atomic<std::uint64_t> input_lost{0};      ///< times invalid_limit consecutive invalid cycles were reached
  std::atomic<std::uint64_t> input_lost_seq{0};  ///< seq of the latest such cycle
  std::atomic<std::uint64_t> recovered{0};       ///< times a valid pose came back after that
  std::atomic<std::uint64_t> recovered_seq{0};
  std::atomic<std::uint64_t> recovered_after{0};  ///< invalid cycles of the latest outage
  std::atomic<std::uint64_t> model_applied{0};    ///< models switched to at a cycle boundary
};

class Loop {
 public:
  Loop(device::Source& source, ModelState& model, const estimation::Settings& estimation, const LoopOptions& options,
       UdpSender& sender);

  /// Runs in the calling thread until stop(), the configured duration or the end of a finite
  /// source. Applies SCHED_FIFO / CPU affinity first when asked, printing one warning line
  /// to stderr for each that is not permitted.
  void run();
  /// Asks run() to return after the current cycle. Async-signal-safe.
  void stop() noexcept { stop_.store(true, std::memory_order_relaxed); }

  /// The loop body: reads a frame (waiting at most until `read_deadline_ns`), computes and
  /// sends. `wake_ns` is when the loop woke (the cycle's start for jitter, unless the source
  /// paces: then its frame's arrival). False once the source has
  /// ended or the configured number of cycles is done. Real-time safe.
  bool cycle(std::int64_t wake_ns, std::int64_t read_deadline_ns) noexcept;

  /// Hands over a model (kept alive by the caller, not used by another loop) to be used from
  /// the next cycle; the first packet computed with it has the model-reloaded flag. Any thread.
  void offer_model(ModelState* m) noexcept { offered_model_.store(m, std::memory_order_release); }
  /// Starts (non-null) or stops (null) recording frames from the next cycle. The previous
  /// writer may be stopped once cycles() has advanced by two. Any thread.
  void set_recorder(drivers::RecordingWriter* w) noexcept { recorder_.store(w, std::memory_order_release); }

  /// Clears the latched faults and restarts the filters and the assembly-mode tracking at
  /// the next cycle (after the fault has been dealt with). Any thread.
  void clear_fault() noexcept { clear_requested_.store(true, std::memory_order_relaxed); }
  double rate_hz() const noexcept { return options_.rate_hz; }

  /// The pose packet of the latest cycle (false before the first). Any thread.
  bool latest_pose(stream::PosePacket& out) const noexcept { return published_pose_.load(out); }
  /// The latest stats packet (false before the first). Any thread.
  bool latest_stats(stream::StatsPacket& out) const noexcept { return published_stats_.load(out); }
  /// The latest filtered sensor counts (false before the first frame). Any thread.
  bool latest_counts(SensorCounts& out) const noexcept { return published_counts_.load(out); }
  /// The monitor's verdict of the latest fresh frame (false before the first). Any thread.
  bool latest_health(Health& out) const noexcept { return published_health_.load(out); }
  const LoopEvents& events() const noexcept { return events_; }
  std::uint64_t cycles() const noexcept { return cycles_.load(std::memory_order_acquire); }
  const ModelState* model() const noexcept { return model_; }
  /// The pose packet of the latest cycle (loop thread, or after run() returned).
  const stream::PosePacket& last_packet() const noexcept { return packet_; }
  /// The flags of the latest pose packet sent. Any thread.
  std::uint16_t latest_flags() const noexcept { return latest_flags_.load(std::memory_order_relaxed); }
  /// Overruns so far (loop thread, or after run() returned).
  std::uint64_t overruns() const noexcept { return overruns_; }

 private:
  void record_interval(std::int64_t wake_ns, std::uint32_t compute_ns) noexcept;
  void emit_stats(std::int64_t now_ns) noexcept;

  device::Source& source_;
  ModelState* model_;
  estimation::Estimator<double> estimator_;
  estimation::Estimator<double> rehearsal_;  ///< the warm-up's (LoopOptions::warm_up)
  LoopOptions options_;
  UdpSender& sender_;
  std::int64_t period_ns_;
  std::uint64_t cycle_limit_;
  std::uint64_t cycles_per_stats_;

  std::atomic<bool> stop_{false};
  std::atomic<bool> clear_requested_{false};
  std::atomic<ModelState*> offered_model_{nullptr};
  std::atomic<drivers::RecordingWriter*> recorder_{nullptr};
  std::atomic<std::uint64_t> cycles_{0};
  std::atomic<std::uint16_t> latest_flags_{0};
  LoopEvents events_;

  device::Frame frame_;
  stream::PosePacket packet_;
  std::uint16_t pending_flags_ = 0;  ///< overrun / model reloaded, for the next packet
  std::int64_t last_start_ns_ = 0;   ///< when the latest cycle started (jitter, source pacing)
  bool last_fresh_ = false;          ///< the latest cycle had a fresh frame
  bool have_frame_seq_ = false;
  std::uint64_t last_frame_seq_ = 0;
  device::BusCounters bus_;  ///< the source's bus at the latest cycle's read
  std::uint64_t bus_fault_cycles_ = 0;

  // Totals and the current stats interval (buffers sized before the loop).
  std::uint64_t overruns_ = 0, lost_input_ = 0, invalid_cycles_ = 0;
  std::vector<std::uint32_t> compute_ns_, jitter_ns_;
  std::size_t interval_n_ = 0, jitter_n_ = 0;
  std::uint32_t compute_max_ = 0, jitter_max_ = 0;
  std::array<std::uint32_t, stream::jitter_buckets> histogram_{};
  std::int64_t interval_start_ns_ = 0, last_wake_ns_ = 0;
  stream::StatsPacket stats_;

  Published<stream::PosePacket> published_pose_;
  Published<stream::StatsPacket> published_stats_;
  Published<SensorCounts> published_counts_;
  Published<Health> published_health_;
};

/// The pose packet's fields from an estimate (model unit, F0): in the stream's world frame
/// (F0 mounted at T_W0) and SI units. Real-time safe.
void to_packet(const estimation::Estimate<double>& e, const Transform<double>& T_W0, double metres_per_unit,
               stream::PosePacket& out) noexcept;

/// SCHED_FIFO at `priority` for the calling thread, and affinity to `cpu` (>= 0): one
/// warning line per failure in `warnings` (nothing if all were applied). True if SCHED_FIFO was.
bool apply_realtime(int priority, int cpu, std::string& warnings);

/// A warning line in `warnings` if the kernel throttles real-time threads
/// (kernel.sched_rt_runtime_us not -1), which stops a spinning SCHED_FIFO loop every second.
void warn_if_rt_throttled(std::string& warnings);

/// Locks the process's memory, present and future (mlockall); a warning line in `warnings`
/// if not permitted. Call before the loop thread starts.
void lock_memory(std::string& warnings);

}  // namespace parakin::hcd
