// SPDX-License-Identifier: BSD-3-Clause
// hcd's ROS 2 publisher against a running loop: a stalled publisher thread never delays a
// cycle (the loop keeps its rate while it is stalled) and, once free, publishes the newest
// cycle, skipping the ones it missed rather than queueing them.

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "backends.hpp"
#include "loop.hpp"
#include "publisher.hpp"

using namespace parakin;
using namespace parakin::hcd;

namespace {

using Clock = std::chrono::steady_clock;

TEST(Ros2Publisher, StalledPublisherNeverDelaysACycle) {
  Config c;
  c.realtime = false;
  c.rate = 500;
  c.duration = 3;
  const std::unique_ptr<ModelState> model = load_model_state(c);
  std::string log;
  double rate = 0;
  const std::unique_ptr<device::Source> source = make_source(c, *model, rate, log);
  UdpSender sender;  // no destination: the poses go to the publisher only
  Loop loop(*source, *model, estimation_settings(c), loop_options(c, rate), sender);

  ros2::Options o = ros2::options_from(c, model->name());
  o.domain_id = int(::getpid() % 200) + 1;
  constexpr auto stall = std::chrono::milliseconds(1500);
  std::atomic<std::uint64_t> cycles_at_stall{0}, cycles_after_stall{0};
  bool stalled = false;
  o.before_cycle = [&] {  // the first publisher cycle after 0.5 s of poses blocks for 1.5 s
    if (stalled || loop.cycles() < 250) return;
    stalled = true;
    cycles_at_stall = loop.cycles();
    std::this_thread::sleep_for(stall);
    cycles_after_stall = loop.cycles();
  };
  ros2::Publisher publisher(o, loop);
  publisher.start();
  const Clock::time_point start = Clock::now();
  loop.run();
  const double took_s = std::chrono::duration<double>(Clock::now() - start).count();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  publisher.stop();

  EXPECT_EQ(loop.cycles(), 1500u);
  ASSERT_TRUE(stalled);
  // While the publisher was blocked the loop went on: 750 cycles at 500 Hz in 1.5 s, fewer
  // where the host is loaded (other tests beside it), none if it waited for the publisher.
  const std::uint64_t during = cycles_after_stall - cycles_at_stall;
  EXPECT_GT(during, 0.4 * 750) << "cycles while the publisher was stalled";
  EXPECT_LT(took_s, 3 + 2.0) << "the loop's 3 s took " << took_s << " s";
  // Afterwards it published the newest cycle, not the backlog.
  EXPECT_EQ(publisher.last_seq(), loop.last_packet().seq);
  EXPECT_GT(publisher.skipped(), 700u);
  EXPECT_GT(publisher.published(), 300u);
  EXPECT_LT(publisher.published(), 1500u - 700u);
}

TEST(Ros2Publisher, RefusesADomainDdsCannotOpen) {
  Config c;
  c.realtime = false;
  const std::unique_ptr<ModelState> model = load_model_state(c);
  std::string log;
  double rate = 0;
  const std::unique_ptr<device::Source> source = make_source(c, *model, rate, log);
  UdpSender sender;
  Loop loop(*source, *model, estimation_settings(c), loop_options(c, rate), sender);
  ros2::Options o = ros2::options_from(c, model->name());
  o.domain_id = 233;  // beyond the DDS port mapping (the config allows 0..232)
  try {
    ros2::Publisher p(o, loop);
    FAIL() << "domain 233 accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("ros2: cannot create a DDS participant on domain 233", 0), 0u) << e.what();
  }
}

}  // namespace
