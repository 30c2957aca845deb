// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// hcd's ROS 2 topics over DDS (docs/ros2.md): a thread at normal priority that takes the
/// loop's latest pose, health and stats through the loop's lock-free hand-over
/// (Loop::latest_pose, latest_health, latest_stats) and writes them with Eclipse Cyclone DDS
/// under ROS 2's names (`rt/` topics, `pkg::msg::dds_::Type_` types, the REP-2011 type hash in
/// USER_DATA), so that ROS 2 nodes on the same domain read them as they are. The loop thread
/// makes no DDS call and never waits for this one: a slow or absent subscriber, or a stalled
/// publisher, only makes this thread skip to the newest cycle.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>

#include "config.hpp"
#include "loop.hpp"

namespace parakin::hcd::ros2 {

struct Options {
  int domain_id = 0;                                    ///< DDS domain = ROS_DOMAIN_ID
  std::string ns = "hand_controller";                   ///< topic namespace: /NS/pose, ...
  std::string world_frame = "world";                    ///< frame_id of the pose, twist and /tf
  std::string handle_frame = "hand_controller_handle";  ///< child frame of /tf
  double rate_hz = 0;  ///< pose, twist, joy (and /tf); 0: every cycle (up to 2 kHz polls)
  double diagnostics_rate_hz = 1;
  bool tf = false;          ///< also publish world -> handle on /tf
  std::string hardware_id;  ///< DiagnosticStatus.hardware_id
  /// Called on the publisher thread before each of its cycles (tests stall it here).
  std::function<void()> before_cycle;
};

/// The options of hcd's configuration (the ros2_* keys).
Options options_from(const Config& c, const std::string& model_name);

/// One topic of the publisher: its ROS name, the DDS names it maps to and its hash.
struct TopicInfo {
  std::string ros_topic;  ///< /hand_controller/pose
  std::string dds_topic;  ///< rt/hand_controller/pose
  const char* ros_type;   ///< geometry_msgs/msg/PoseStamped
  const char* dds_type;   ///< geometry_msgs::msg::dds_::PoseStamped_
  const char* type_hash;  ///< RIHS01_...
  bool reliable;          ///< reliable (else best effort, the sensor-data QoS)
};

class Publisher {
 public:
  /// Creates the participant, topics and writers (setup time; throws std::runtime_error
  /// with one line "ros2: ..." when DDS cannot start). Publishes nothing before start().
  Publisher(const Options& options, const Loop& loop);
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  void start();
  /// Stops and joins the thread (within one of its periods, at most 50 ms).
  void stop();

  const std::vector<TopicInfo>& topics() const noexcept { return topics_; }
  /// Pose samples written (each on pose, pose_cov, twist, joy and /tf when on).
  std::uint64_t published() const noexcept { return published_.load(std::memory_order_relaxed); }
  /// Loop cycles that came and went between two publisher cycles, not published.
  std::uint64_t skipped() const noexcept { return skipped_.load(std::memory_order_relaxed); }
  /// seq of the latest pose packet published.
  std::uint64_t last_seq() const noexcept { return last_seq_.load(std::memory_order_relaxed); }

 private:
  struct Dds;
  void run();

  Options options_;
  const Loop& loop_;
  std::vector<TopicInfo> topics_;
  Dds* dds_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> published_{0}, skipped_{0}, last_seq_{0};
};

}  // namespace parakin::hcd::ros2
