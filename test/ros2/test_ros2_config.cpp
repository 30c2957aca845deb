// SPDX-License-Identifier: BSD-3-Clause
// hcd's ros2: configuration section: YAML under `ros2:`, flags --ros2-*, the printed
// configuration read back to the same values, and one line naming each bad key or value.

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <random>

#include "config.hpp"

using namespace parakin::hcd;

namespace {

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

std::string error_of(const std::vector<std::string>& args) {
  try {
    parse_command_line(args);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Ros2Config, SectionAndFlagsSetTheSameKeys) {
  const std::string f = write_file("ros2.yaml",
                                   "ros2:\n  enable: true\n  domain_id: 7\n  namespace: /left_hand/\n"
                                   "  tf: true\n  rate: 250\n");
  const Config c = parse_command_line({"--config", f}).config;
  EXPECT_TRUE(c.ros2_enable);
  EXPECT_EQ(c.ros2_domain_id, 7);
  EXPECT_EQ(c.ros2_namespace, "left_hand");  // the slashes dropped
  EXPECT_TRUE(c.ros2_tf);
  EXPECT_EQ(c.ros2_rate, 250);
  const Config d = parse_command_line({"--ros2-enable", "true", "--ros2-domain-id", "7", "--ros2-namespace",
                                       "left_hand", "--ros2-tf=true", "--ros2-rate", "250"})
                       .config;
  EXPECT_EQ(format_config(c), format_config(d));
  // A flag overrides the file.
  EXPECT_EQ(parse_command_line({"--config", f, "--ros2-domain-id", "9"}).config.ros2_domain_id, 9);
}

TEST(Ros2Config, PrintedConfigReadsBackForRandomValues) {
  std::mt19937 rng(23);
  const char* names[] = {"hand_controller", "a/b", "left_hand/master", "x9", "_private"};
  for (int trial = 0; trial < 50; ++trial) {
    Config c;
    c.ros2_enable = rng() % 2;
    c.ros2_domain_id = int(rng() % 233);
    c.ros2_namespace = names[rng() % 5];
    c.ros2_world_frame = names[rng() % 5];
    c.ros2_handle_frame = names[rng() % 5];
    c.ros2_rate = double(rng() % 10001);
    c.ros2_diagnostics_rate = 0.1 + double(rng() % 999) / 10;
    c.ros2_tf = rng() % 2;
    const std::string printed = format_config(c);
    Config back;
    load_config_file(write_file("printed.yaml", printed), back);
    EXPECT_EQ(format_config(back), printed) << printed;
    EXPECT_EQ(back.ros2_domain_id, c.ros2_domain_id);
    EXPECT_EQ(back.ros2_namespace, c.ros2_namespace);
  }
}

TEST(Ros2Config, BadInputIsOneLineNamingIt) {
  const auto file_error = [](const std::string& text) {
    Config c;
    try {
      load_config_file(write_file("bad.yaml", text), c);
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      return what.substr(what.find(".yaml:") + 5);
    }
    return std::string();
  };
  EXPECT_EQ(file_error("ros2_enable: true\n"), ":1: ros2_enable: unknown key (under ros2: it is enable)");
  EXPECT_EQ(file_error("ros2:\n  enabel: true\n"), ":2: ros2: enabel: unknown key");
  EXPECT_EQ(file_error("ros2: 3\n"), ":1: ros2: must be a map of key: value (docs/ros2.md)");
  EXPECT_EQ(file_error("ros2:\n  domain_id: x\n"), ":2: ros2: domain_id: not an integer (\"x\")");
  EXPECT_EQ(file_error("ros2: {}\nros2: {}\n"), ":2: ros2: duplicate key");
  EXPECT_EQ(error_of({"--ros2-domain-id", "233"}), "--ros2-domain-id: 233 not in [0, 232]");
  EXPECT_EQ(error_of({"--ros2-namespace", "9abc"}),
            "--ros2-namespace: not a ROS name: letters, digits, _ and /, not starting with a digit (\"9abc\")");
  EXPECT_NE(error_of({"--ros2-world-frame", "a b"}).find("not a ROS name"), std::string::npos);
  EXPECT_NE(error_of({"--ros2-handle-frame", "a//b"}).find("not a ROS name"), std::string::npos);
  EXPECT_NE(error_of({"--ros2-diagnostics-rate", "0"}).find("--ros2-diagnostics-rate: 0 not in"), std::string::npos);
}

}  // namespace
