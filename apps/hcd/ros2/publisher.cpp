// SPDX-License-Identifier: BSD-3-Clause
#include "publisher.hpp"

#include <dds/dds.h>
#include <pthread.h>

#include <algorithm>
#include <cctype>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <vector>

#include "control.hpp"
#include "ros2_msgs.h"

namespace parakin::hcd::ros2 {
namespace {

// REP-2011 hashes of the published types, as ROS 2 Jazzy's generated code carries them
// (test/ros2 computes them again from the .msg definitions).
constexpr const char* pose_stamped_hash = "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8";
constexpr const char* pose_cov_hash = "RIHS01_26432f9803e43727d3c8f668d1fdb3c630f548af631e2f4e31382371bfea3b6e";
constexpr const char* twist_stamped_hash = "RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64";
constexpr const char* joy_hash = "RIHS01_0d356c79cad3401e35ffeb75a96a96e08be3ef896b8b83841d73e890989372c5";
constexpr const char* diagnostic_array_hash = "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e";
constexpr const char* tf_message_hash = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087";

constexpr std::int64_t ns_per_s = 1'000'000'000;

std::int64_t clock_ns(clockid_t id) noexcept {
  timespec t{};
  ::clock_gettime(id, &t);
  return std::int64_t(t.tv_sec) * ns_per_s + t.tv_nsec;
}

builtin_interfaces_msg_dds__Time_ ros_time(std::int64_t unix_ns) noexcept {
  builtin_interfaces_msg_dds__Time_ t;
  t.sec = std::int32_t(unix_ns / ns_per_s);
  t.nanosec = std::uint32_t(unix_ns % ns_per_s);
  return t;
}

/// A ROS name component: letters, digits, underscores and slashes, not starting with a digit.
bool ros_name_ok(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (char ch : s)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '/') return false;
  return s.find("//") == std::string::npos;
}

std::string strip_slashes(std::string s) {
  while (!s.empty() && s.front() == '/') s.erase(0, 1);
  while (!s.empty() && s.back() == '/') s.pop_back();
  return s;
}

const char* yes_no(bool b) { return b ? "true" : "false"; }

}  // namespace

Options options_from(const Config& c, const std::string& model_name) {
  Options o;
  o.domain_id = c.ros2_domain_id;
  o.ns = c.ros2_namespace;
  o.world_frame = c.ros2_world_frame;
  o.handle_frame = c.ros2_handle_frame;
  o.rate_hz = c.ros2_rate;
  o.diagnostics_rate_hz = c.ros2_diagnostics_rate;
  o.tf = c.ros2_tf;
  o.hardware_id = "parakin device " + std::to_string(c.device_id) + " (" + model_name + ")";
  return o;
}

// The DDS entities, and the messages with the storage they point into (built once, filled
// on the publisher thread).
struct Publisher::Dds {
  dds_entity_t participant = 0;
  dds_entity_t pose = 0, pose_cov = 0, twist = 0, joy = 0, diagnostics = 0, tf = 0;

  std::string world_frame, handle_frame;
  geometry_msgs_msg_dds__PoseStamped_ pose_msg{};
  geometry_msgs_msg_dds__PoseWithCovarianceStamped_ pose_cov_msg{};
  geometry_msgs_msg_dds__TwistStamped_ twist_msg{};
  std::int32_t buttons[device::ButtonMap::count]{};
  sensor_msgs_msg_dds__Joy_ joy_msg{};
  geometry_msgs_msg_dds__TransformStamped_ transform{};
  tf2_msgs_msg_dds__TFMessage_ tf_msg{};

  std::string diag_name, diag_message, hardware_id;
  std::vector<std::pair<std::string, std::string>> values;
  std::vector<diagnostic_msgs_msg_dds__KeyValue_> key_values;
  diagnostic_msgs_msg_dds__DiagnosticStatus_ status{};
  diagnostic_msgs_msg_dds__DiagnosticArray_ diag_msg{};

  ~Dds() {
    if (participant > 0) dds_delete(participant);
  }
};

Publisher::Publisher(const Options& options, const Loop& loop) : options_(options), loop_(loop), dds_(new Dds) {
  const std::string ns = strip_slashes(options.ns);
  if (!ros_name_ok(ns))
    throw std::runtime_error("ros2: namespace \"" + options.ns + "\" is not a ROS name (letters, digits, _ and /)");
  const auto topic = [&](const std::string& name) { return "/" + ns + "/" + name; };
  topics_ = {
      {topic("pose"), "", "geometry_msgs/msg/PoseStamped", "geometry_msgs::msg::dds_::PoseStamped_", pose_stamped_hash,
       false},
      {topic("pose_with_covariance"), "", "geometry_msgs/msg/PoseWithCovarianceStamped",
       "geometry_msgs::msg::dds_::PoseWithCovarianceStamped_", pose_cov_hash, false},
      {topic("twist"), "", "geometry_msgs/msg/TwistStamped", "geometry_msgs::msg::dds_::TwistStamped_",
       twist_stamped_hash, false},
      {topic("joy"), "", "sensor_msgs/msg/Joy", "sensor_msgs::msg::dds_::Joy_", joy_hash, false},
      {"/diagnostics", "", "diagnostic_msgs/msg/DiagnosticArray", "diagnostic_msgs::msg::dds_::DiagnosticArray_",
       diagnostic_array_hash, true},
  };
  if (options.tf)
    topics_.push_back({"/tf", "", "tf2_msgs/msg/TFMessage", "tf2_msgs::msg::dds_::TFMessage_", tf_message_hash, true});
  for (TopicInfo& t : topics_) t.dds_topic = "rt" + t.ros_topic;

  Dds& d = *dds_;
  dds_qos_t* pqos = dds_create_qos();
  static const char enclave[] = "enclave=/;";  // as ROS 2 participants announce themselves
  dds_qset_userdata(pqos, enclave, sizeof enclave - 1);
  d.participant = dds_create_participant(dds_domainid_t(options.domain_id), pqos, nullptr);
  dds_delete_qos(pqos);
  if (d.participant < 0) {
    const std::string why = dds_strretcode(d.participant);
    delete dds_;
    throw std::runtime_error("ros2: cannot create a DDS participant on domain " + std::to_string(options.domain_id) +
                             " (" + why + "; check CYCLONEDDS_URI)");
  }
  const dds_topic_descriptor_t* descriptors[] = {
      &geometry_msgs_msg_dds__PoseStamped__desc,       &geometry_msgs_msg_dds__PoseWithCovarianceStamped__desc,
      &geometry_msgs_msg_dds__TwistStamped__desc,      &sensor_msgs_msg_dds__Joy__desc,
      &diagnostic_msgs_msg_dds__DiagnosticArray__desc, &tf2_msgs_msg_dds__TFMessage__desc};
  dds_entity_t* writers[] = {&d.pose, &d.pose_cov, &d.twist, &d.joy, &d.diagnostics, &d.tf};
  for (std::size_t i = 0; i < topics_.size(); ++i) {
    const TopicInfo& t = topics_[i];
    const dds_entity_t topic_entity =
        dds_create_topic(d.participant, descriptors[i], t.dds_topic.c_str(), nullptr, nullptr);
    dds_qos_t* q = dds_create_qos();
    // ROS 2's sensor-data profile (best effort, volatile, keep last 5) or, for /diagnostics
    // and /tf, its reliable ones (keep last 10 and 100); a keep-last writer never blocks.
    if (t.reliable)
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(1));
    else
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, t.ros_topic == "/tf" ? 100 : t.reliable ? 10 : 5);
    dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(q, 1, &xcdr1);
    const std::string user_data = std::string("typehash=") + t.type_hash + ";";
    dds_qset_userdata(q, user_data.data(), user_data.size());
    *writers[i] = topic_entity < 0 ? topic_entity : dds_create_writer(d.participant, topic_entity, q, nullptr);
    dds_delete_qos(q);
    if (*writers[i] < 0) {
      const std::string why = dds_strretcode(*writers[i]);
      delete dds_;
      throw std::runtime_error("ros2: cannot create the writer of " + t.dds_topic + " (" + why + ")");
    }
  }

  d.world_frame = options.world_frame;
  d.handle_frame = options.handle_frame;
  char* world = d.world_frame.data();
  d.pose_msg.header.frame_id = world;
  d.pose_cov_msg.header.frame_id = world;
  d.twist_msg.header.frame_id = world;
  d.joy_msg.header.frame_id = world;
  d.joy_msg.buttons._buffer = d.buttons;
  d.joy_msg.buttons._length = d.joy_msg.buttons._maximum = device::ButtonMap::count;
  d.transform.header.frame_id = world;
  d.transform.child_frame_id = d.handle_frame.data();
  d.tf_msg.transforms._buffer = &d.transform;
  d.tf_msg.transforms._length = d.tf_msg.transforms._maximum = 1;
  d.diag_name = "hcd: " + ns;
  d.hardware_id = options.hardware_id;
  d.diag_msg.header.frame_id = const_cast<char*>("");
  d.diag_msg.status._buffer = &d.status;
  d.diag_msg.status._length = d.diag_msg.status._maximum = 1;
}

Publisher::~Publisher() {
  stop();
  delete dds_;
}

void Publisher::start() {
  if (thread_.joinable()) return;
  stop_.store(false);
  thread_ = std::thread([this] {
    ::pthread_setname_np(::pthread_self(), "hcd-ros2");
    run();
  });
}

void Publisher::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

namespace {

/// Fills the messages of one pose packet; `stamp_ns` is its sample time on CLOCK_REALTIME.
void fill_pose(const stream::PosePacket& p, std::int64_t stamp_ns, bool fill_tf,
               geometry_msgs_msg_dds__PoseStamped_& pose, geometry_msgs_msg_dds__PoseWithCovarianceStamped_& pose_cov,
               geometry_msgs_msg_dds__TwistStamped_& twist, sensor_msgs_msg_dds__Joy_& joy,
               geometry_msgs_msg_dds__TransformStamped_& transform) noexcept {
  const builtin_interfaces_msg_dds__Time_ stamp = ros_time(stamp_ns);
  pose.header.stamp = pose_cov.header.stamp = twist.header.stamp = joy.header.stamp = stamp;
  geometry_msgs_msg_dds__Pose_& q = pose.pose;
  q.position = {p.position[0], p.position[1], p.position[2]};
  q.orientation = {p.quaternion[1], p.quaternion[2], p.quaternion[3], p.quaternion[0]};  // ROS: x y z w
  pose_cov.pose.pose = q;
  std::memcpy(pose_cov.pose.covariance, p.covariance.data(), sizeof pose_cov.pose.covariance);
  twist.twist.linear = {p.linear_velocity[0], p.linear_velocity[1], p.linear_velocity[2]};
  twist.twist.angular = {p.angular_velocity[0], p.angular_velocity[1], p.angular_velocity[2]};
  for (std::uint32_t i = 0; i < joy.buttons._length; ++i) joy.buttons._buffer[i] = (p.buttons >> i) & 1u;
  if (fill_tf) {
    transform.header.stamp = stamp;
    transform.transform.translation = {q.position.x, q.position.y, q.position.z};
    transform.transform.rotation = q.orientation;
  }
}

}  // namespace

void Publisher::run() {
  Dds& d = *dds_;
  // Every cycle (rate 0): polled at twice the loop rate, so that few cycles fall between two
  // polls, and at most max_poll_hz (a faster loop is published at about that rate).
  constexpr double max_poll_hz = 2000;
  const double rate = options_.rate_hz > 0 ? options_.rate_hz : std::min(2 * loop_.rate_hz(), max_poll_hz);
  const std::int64_t period_ns = std::max<std::int64_t>(std::llround(1e9 / rate), 1);
  const std::int64_t diag_period_ns = std::llround(1e9 / options_.diagnostics_rate_hz);
  constexpr std::int64_t max_sleep_ns = 50'000'000;  // how long stop() may wait
  // Sample times are CLOCK_MONOTONIC; ROS stamps are CLOCK_REALTIME: the offset between the
  // two, measured again at every diagnostics tick (so that a stepped wall clock is followed).
  std::int64_t offset_ns = clock_ns(CLOCK_REALTIME) - clock_ns(CLOCK_MONOTONIC);
  std::int64_t next_ns = clock_ns(CLOCK_MONOTONIC), next_diag_ns = next_ns + diag_period_ns;
  bool have_seq = false;
  std::uint64_t seq = 0;
  stream::PosePacket p;
  while (!stop_.load(std::memory_order_relaxed)) {
    next_ns += period_ns;
    std::int64_t now_ns = clock_ns(CLOCK_MONOTONIC);
    if (next_ns < now_ns - period_ns) next_ns = now_ns;  // fell behind (stalled): do not catch up
    while (now_ns < next_ns && !stop_.load(std::memory_order_relaxed)) {
      const std::int64_t until = std::min(next_ns, now_ns + max_sleep_ns);
      const timespec t{time_t(until / ns_per_s), long(until % ns_per_s)};
      ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr);
      now_ns = clock_ns(CLOCK_MONOTONIC);
    }
    if (options_.before_cycle) options_.before_cycle();

    if (loop_.latest_pose(p) && (!have_seq || p.seq != seq)) {
      if (have_seq && p.seq > seq + 1) skipped_.fetch_add(p.seq - seq - 1, std::memory_order_relaxed);
      have_seq = true;
      seq = p.seq;
      last_seq_.store(seq, std::memory_order_relaxed);
      // The pose topics carry valid poses only (why not: /diagnostics); the buttons always.
      fill_pose(p, std::int64_t(p.t_mono_ns) + offset_ns, options_.tf, d.pose_msg, d.pose_cov_msg, d.twist_msg,
                d.joy_msg, d.transform);
      if (p.flags & stream::flag::pose_valid) {
        dds_write(d.pose, &d.pose_msg);
        dds_write(d.pose_cov, &d.pose_cov_msg);
        dds_write(d.twist, &d.twist_msg);
        if (options_.tf) dds_write(d.tf, &d.tf_msg);
      }
      dds_write(d.joy, &d.joy_msg);
      published_.fetch_add(1, std::memory_order_relaxed);
    }

    now_ns = clock_ns(CLOCK_MONOTONIC);
    if (now_ns < next_diag_ns) continue;
    next_diag_ns = std::max(next_diag_ns + diag_period_ns, now_ns);
    offset_ns = clock_ns(CLOCK_REALTIME) - clock_ns(CLOCK_MONOTONIC);

    // /diagnostics: the latest pose's flags, the monitor's verdict and the loop's counters.
    Health h;
    const bool have_health = loop_.latest_health(h);
    stream::StatsPacket s;
    const bool have_stats = loop_.latest_stats(s);
    const std::uint16_t f = have_seq ? p.flags : 0;
    using namespace stream::flag;
    std::uint8_t level = 0;  // DiagnosticStatus OK, WARN, ERROR, STALE
    if (!have_seq)
      level = 3;
    else if (!(f & pose_valid) || ((f & fault_detected) && !(f & degraded)))
      level = 2;  // no pose, or not isolated
    else if ((f & (degraded | fault_detected | ambiguous_mode | near_uncertainty | stale_input | bus_fault)) ||
             (have_health && h.latched_channels))
      level = 1;
    d.diag_message = !have_seq           ? "no pose yet"
                     : !(f & pose_valid) ? "pose not valid"
                     : level == 0        ? (f & pose_frozen ? "pose frozen (deadman released)" : "ok")
                                         : "pose valid, with warnings";
    if (have_health) d.diag_message += ": " + describe(h);
    char b[64];
    d.values.clear();
    const auto add = [&](const char* key, std::string value) { d.values.emplace_back(key, std::move(value)); };
    std::snprintf(b, sizeof b, "0x%04x", f);
    add("flags", b);
    add("seq", std::to_string(seq));
    add("pose_valid", yes_no(f & pose_valid));
    add("degraded", yes_no(f & degraded));
    add("fault_detected", yes_no(f & fault_detected));
    add("ambiguous_mode", yes_no(f & ambiguous_mode));
    add("near_uncertainty", yes_no(f & near_uncertainty));
    add("stale_input", yes_no(f & stale_input));
    add("pose_frozen", yes_no(f & pose_frozen));
    add("bus_fault", yes_no(f & bus_fault));
    std::snprintf(b, sizeof b, "0x%02x", have_seq ? p.buttons : 0);
    add("buttons", b);
    if (have_health) {
      add("mode", fault::to_string(h.mode));
      add("fault_status", fault::to_string(h.status));
      add("isolated_channel", std::to_string(h.isolated_channel));
      std::string latched;
      for (int ch = 0; ch < device::max_channels; ++ch)
        if ((h.latched_channels >> ch) & 1u) latched += (latched.empty() ? "" : ",") + std::to_string(ch);
      add("latched_channels", latched.empty() ? "none" : latched);
      std::snprintf(b, sizeof b, "%.4f", h.conditioning);
      add("conditioning", b);
    }
    if (have_stats) {
      add("cycles", std::to_string(s.cycles));
      add("rate_hz", std::to_string(s.rate_hz));
      add("overruns", std::to_string(s.overruns));
      add("lost_input_frames", std::to_string(s.lost_input_frames));
      add("invalid_cycles", std::to_string(s.invalid_cycles));
      std::snprintf(b, sizeof b, "%.1f", s.compute_p99_ns / 1e3);
      add("compute_p99_us", b);
      std::snprintf(b, sizeof b, "%.1f", s.jitter_p99_ns / 1e3);
      add("jitter_p99_us", b);
      if (s.bus_state != stream::BusState::none) {
        add("bus_state", stream::bus_state_name(s.bus_state));
        add("bus_error_frames", std::to_string(s.bus_error_frames));
        add("bus_off_events", std::to_string(s.bus_offs));
        add("bus_dropped_frames", std::to_string(s.rx_queue_dropped + s.controller_overflows));
      }
    }
    add("ros2_published", std::to_string(published()));
    add("ros2_skipped", std::to_string(skipped()));
    d.key_values.resize(d.values.size());
    for (std::size_t i = 0; i < d.values.size(); ++i)
      d.key_values[i] = {d.values[i].first.data(), d.values[i].second.data()};
    d.status.level = level;
    d.status.name = d.diag_name.data();
    d.status.message = d.diag_message.data();
    d.status.hardware_id = d.hardware_id.data();
    d.status.values._buffer = d.key_values.data();
    d.status.values._length = d.status.values._maximum = std::uint32_t(d.key_values.size());
    d.diag_msg.header.stamp = ros_time(clock_ns(CLOCK_REALTIME));
    dds_write(d.diagnostics, &d.diag_msg);
  }
}

}  // namespace parakin::hcd::ros2
