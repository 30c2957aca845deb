// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <dirent.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "parakin/io/model_file.hpp"
#include "parakin/io/model_source.hpp"
#include "parakin/model/builtin.hpp"
#include "support/four_branch_designs.hpp"

namespace parakin {
namespace {

void expect_same(const Model<double>& a, const Model<double>& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.unit, b.unit);
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE("branch " + std::to_string(i));
    const Branch<double>&x = a.branches[i], &y = b.branches[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.base.phi, y.base.phi);
    EXPECT_EQ(x.base.r_b, y.base.r_b);
    EXPECT_EQ(x.base.z_b, y.base.z_b);
    EXPECT_EQ(x.base.alpha_b, y.base.alpha_b);
    for (int j = 0; j < 3; ++j) {
      SCOPED_TRACE("joint " + std::to_string(j));
      const Joint<double>&p = x.joints[j], &q = y.joints[j];
      EXPECT_EQ(p.type, q.type);
      EXPECT_EQ(p.theta, q.theta);
      EXPECT_EQ(p.d, q.d);
      EXPECT_EQ(p.a, q.a);
      EXPECT_EQ(p.alpha, q.alpha);
      EXPECT_EQ(p.beta, q.beta);
      EXPECT_EQ(p.lower, q.lower);
      EXPECT_EQ(p.upper, q.upper);
      EXPECT_EQ(x.sensors[j].channel, y.sensors[j].channel);
      EXPECT_EQ(x.sensors[j].gain, y.sensors[j].gain);
      EXPECT_EQ(x.sensors[j].offset, y.sensors[j].offset);
    }
    EXPECT_EQ(x.centre_3, y.centre_3);
    EXPECT_EQ(x.attachment_P, y.attachment_P);
  }
  EXPECT_EQ(a.T_PE.R, b.T_PE.R);
  EXPECT_EQ(a.T_PE.p, b.T_PE.p);
}

void expect_round_trip(const Model<double>& m) {
  const std::string text = format_model(m);
  const Model<double> back = parse_model(text, "round-trip.yaml");
  expect_same(back, m);
  EXPECT_EQ(format_model(back), text);
}

/// Every field away from its default: prismatic joints, Hayati beta (eq. 5.28), finite and
/// one-sided joint limits, base z_b / alpha_b (eq. 5.22), sensors, non-identity T_PE.
Model<double> rich_model() {
  Model<double> m = rsi_nominal_model();
  m.name = "rich \"model\"\twith: odd, characters # é";
  m.unit = LengthUnit::millimetre;
  m.branches[0].joints[1].type = JointType::prismatic;
  m.branches[0].joints[1].theta = 0.125;
  m.branches[0].joints[1].d = 12.5;
  m.branches[0].joints[1].lower = -20.0;
  m.branches[0].joints[1].upper = 35.0;
  m.branches[2].joints[0].type = JointType::prismatic;
  m.branches[2].joints[0].lower = -Constants<double>::infinity();
  m.branches[2].joints[0].upper = 1e-3;
  m.branches[1].joints[0].beta = 0.0012345678901234567;  // Hayati, near-parallel joints 1-2
  m.branches[1].joints[0].d = 0;
  m.branches[1].joints[1].d = -0.0371;
  m.branches[1].joints[2].a = 0.1 + 0.2;  // not the shortest decimal of its neighbourhood
  m.branches[1].base.z_b = -0.0625;
  m.branches[1].base.alpha_b = 1.5707963267948966 + 3e-4;
  m.branches[2].base.r_b = 4.5e-7;
  m.branches[1].centre_3 = {0.01, -0.02, 3.98};
  m.branches[0].sensors[2] = {-1, 0.0, 0.0};
  m.branches[2].name = "C-prime";
  m.T_PE.p = {0.25, -1.5, 3.0};
  m.T_PE.R = rotation_from_rpy(Vector3<double>(0.3, -0.2, 1.1));
  return m;
}

TEST(ModelFile, RoundTripBuiltins) {
  expect_round_trip(example_model());
  expect_round_trip(rsi_nominal_model());
}

TEST(ModelFile, RoundTripEveryField) {
  Model<double> m = rich_model();
  expect_round_trip(m);
  // A rotation that rpy does not reproduce bit for bit is written as a matrix.
  m.T_PE.R = rot_axis(Vector3<double>(1, 2, 3).normalized(), 0.7);
  expect_round_trip(m);
  EXPECT_NE(format_model(m).find("rotation:"), std::string::npos);
  m.unit = LengthUnit::metre;
  expect_round_trip(m);
}

TEST(ModelFile, InfiniteLimitsWrittenOrOmitted) {
  const std::string text = format_model(example_model());
  EXPECT_NE(text.find("lower: -.inf, upper: .inf"), std::string::npos);
  std::string omitted = text;
  for (const std::string s : {", lower: -.inf", ", upper: .inf"})
    for (std::size_t k; (k = omitted.find(s)) != std::string::npos;) omitted.erase(k, s.size());
  expect_same(parse_model(omitted, "omitted.yaml"), example_model());
}

// The shipped files are the built-ins, byte for byte (regenerate with `parakin model`).
TEST(ModelFile, ShippedModelsAreTheBuiltins) {
  for (const std::string name : {"example", "rsi-nominal"}) {
    SCOPED_TRACE(name);
    Model<double> builtin;
    ASSERT_TRUE(builtin_model(name, builtin));
    const std::string path = std::string(PARAKIN_MODELS_DIR) + "/" + name + ".yaml";
    expect_same(load_model_file(path), builtin);
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_EQ(text.str(), format_model(builtin)) << "regenerate: parakin model --model " << name << " --out " << path;
  }
}

std::string temp_dir() {
  char tmpl[] = "/tmp/parakin-test-model-file-XXXXXX";
  const char* d = ::mkdtemp(tmpl);
  EXPECT_NE(d, nullptr);
  return d ? d : "/tmp";
}

std::vector<std::string> entries(const std::string& dir) {
  std::vector<std::string> out;
  if (DIR* d = ::opendir(dir.c_str())) {
    while (const dirent* e = ::readdir(d))
      if (std::string(e->d_name) != "." && std::string(e->d_name) != "..") out.push_back(e->d_name);
    ::closedir(d);
  }
  return out;
}

/// save_model_file refuses `bad` (a model that would not read back) with `message`.
template <class M>
void expect_save_refused(const M& bad, const std::string& path, const std::string& message) {
  try {
    save_model_file(bad, path);
    ADD_FAILURE() << "saved a NaN parameter";
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

TEST(ModelFile, SaveIsAtomicAndLoads) {
  const std::string dir = temp_dir(), path = dir + "/m.yaml";
  save_model_file(rich_model(), path);
  expect_same(load_model_file(path), rich_model());
  EXPECT_EQ(entries(dir), std::vector<std::string>{"m.yaml"});  // no temporary left behind

  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  save_model_file(example_model(), path);  // replaces, keeps the permissions
  expect_same(load_model_file(path), example_model());
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
  EXPECT_EQ(entries(dir), std::vector<std::string>{"m.yaml"});

  // A model that would not read back is refused and the old file stays.
  Model<double> bad = example_model();
  bad.branches[1].joints[2].a = std::nan("");
  expect_save_refused(bad, path, "branches[1].joints[2].a: non-finite number");
  expect_same(load_model_file(path), example_model());
  EXPECT_EQ(entries(dir), std::vector<std::string>{"m.yaml"});

  EXPECT_THROW(save_model_file(example_model(), dir + "/no-such-dir/m.yaml"), ModelFileError);
  ::unlink(path.c_str());
  ::rmdir(dir.c_str());
}

TEST(ModelFile, UnreadableFile) {
  try {
    load_model_file("/nonexistent/parakin.yaml");
    FAIL();
  } catch (const ModelFileError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/parakin.yaml: cannot open", 0), 0u) << e.what();
  }
}

// One list of model names: the built-ins, then every shipped file of models/ (and nothing
// else there), each loading as its file does; a path is a file.
TEST(ModelSource, EveryNameLoadsAndAnUnknownOneListsThem) {
  std::vector<std::string> shipped;
  DIR* dir = ::opendir(PARAKIN_MODELS_DIR);
  ASSERT_NE(dir, nullptr);
  while (const dirent* e = ::readdir(dir)) {
    const std::string f = e->d_name;
    if (f.size() > 5 && f.substr(f.size() - 5) == ".yaml") shipped.push_back(f.substr(0, f.size() - 5));
  }
  ::closedir(dir);
  for (const std::string& name : shipped)
    EXPECT_NE(std::find(model_names().begin(), model_names().end(), name), model_names().end()) << name;
  EXPECT_EQ(model_names().size(), shipped.size());
  for (const std::string& name : model_names()) {
    const AnyModel m = load_model_source(name);
    const std::string file = std::string(PARAKIN_MODELS_DIR) + "/" + name + ".yaml";
    const AnyModel f = load_model_source(file);
    EXPECT_EQ(m.four_branch ? format_model(m.four) : format_model(m.model),
              f.four_branch ? format_model(f.four) : format_model(f.model))
        << name;
  }
  try {
    load_model_source("rsi-nomnal");
    ADD_FAILURE();
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("rsi-nomnal: cannot open"), std::string::npos) << e.what();
  }
  try {
    load_named_model("rsi-nomnal");
    ADD_FAILURE();
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown model (models: example, rsi-nominal, rsi-thesis-original"),
              std::string::npos)
        << e.what();
  }
}

TEST(ModelFile, OnlyRegularFilesWithinTheSizeLimitAreRead) {
  const std::string dir = ::testing::TempDir();
  for (const auto& [path, kind] :
       {std::pair<std::string, std::string>{"/dev/zero", "a character device"}, {dir, "a directory"}}) {
    try {
      load_model_file(path);
      ADD_FAILURE() << path << " accepted";
    } catch (const ModelFileError& e) {
      EXPECT_EQ(std::string(e.what()), path + ": not a regular file (" + kind + ")");
    }
  }
  const std::string big = dir + "/big.yaml";
  std::ofstream(big) << format_model(example_model()) << std::string(max_model_file_bytes, '#');
  EXPECT_THROW(load_model_file(big), ModelFileError);
  std::remove(big.c_str());
}

TEST(ModelFile, CrlfLineEndsReadAsLf) {
  std::string text = format_model(rsi_nominal_model()), crlf;
  for (char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  EXPECT_EQ(format_model(parse_model(crlf, "crlf.yaml")), text);
}

/// The example's file with line `offset` after the first line containing `anchor` edited:
/// `from` replaced by `to`. Sets `line` to that line's 1-based number.
std::string edited(const std::string& anchor, int offset, const std::string& from, const std::string& to, int& line) {
  std::istringstream in(format_model(example_model()));
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  int k = -1;
  for (int i = 0; i < int(lines.size()) && k < 0; ++i)
    if (lines[i].find(anchor) != std::string::npos) k = i + offset;
  EXPECT_GE(k, 0) << anchor;
  if (k < 0) return {};
  const std::size_t at = lines[k].find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in: " << lines[k];
  if (at != std::string::npos) lines[k].replace(at, from.size(), to);
  line = k + 1;
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

struct BadFile {
  const char* anchor;
  int offset;
  const char* from;
  const char* to;
  const char* message;  ///< expected after "bad.yaml:LINE: "
};

// Branch "2" is branches[1]; from its name line: base +1, joints[j] +3+j, centre_3 +6,
// attachment_P +7, sensors[j] +9+j.
const BadFile bad_files[] = {
    {"name: \"2\"", 5, ", alpha: 1.5707963267948966", "", "branches[1].joints[2].alpha: missing key"},
    {"name: \"2\"", 5, "alpha: 1.5707963267948966", "alpha: 1.5x",
     "branches[1].joints[2].alpha: not a number (\"1.5x\")"},
    {"name: \"2\"", 5, "alpha: 1.5707963267948966", "alpha: \"1.57\"",
     "branches[1].joints[2].alpha: not a number (quoted"},
    {"name: \"2\"", 5, "alpha: 1.5707963267948966", "alpha: [1, 2]",
     "branches[1].joints[2].alpha: not a number (got a sequence)"},
    {"name: \"2\"", 5, "alpha: 1.5707963267948966", "alpah: 1.5707963267948966",
     "branches[1].joints[2].alpah: unknown key"},
    {"name: \"2\"", 5, ", a: 0", ", a: .nan", "branches[1].joints[2].a: non-finite number (.nan)"},
    {"name: \"2\"", 3, "a: 3.2", "a: -.inf", "branches[1].joints[0].a: non-finite number (-.inf)"},
    {"name: \"2\"", 3, "a: 3.2", "a: 1e999", "branches[1].joints[0].a: number out of range"},
    {"name: \"2\"", 4, "type: revolute", "type: revolut", "branches[1].joints[1].type: unknown joint type \"revolut\""},
    {"name: \"2\"", 4, "lower: -.inf", "lower: .inf", "branches[1].joints[1].lower: non-finite number (.inf"},
    {"name: \"2\"", 4, "lower: -.inf, upper: .inf", "lower: 1, upper: 0.5",
     "branches[1].joints[1]: lower limit 1 is above upper limit 0.5"},
    {"name: \"2\"", 4, "d: 0", "d: 0, d: 1", "branches[1].joints[1].d: duplicate key"},
    {"name: \"2\"", 6, "[0, 0, 4]", "[0, 4]", "branches[1].centre_3: wrong sequence length: expected 3 numbers, got 2"},
    {"name: \"2\"", 7, "attachment_P: [-1.299038105676658, -0.75, 0]", "attachment_P: {x: 1}",
     "branches[1].attachment_P: expected a sequence of 3 numbers, got a mapping"},
    {"name: \"2\"", 1, "r_b: 4.5", "r_b: yes", "branches[1].base.r_b: not a number (\"yes\")"},
    {"name: \"2\"", 1, ", z_b: 0", "", "branches[1].base.z_b: missing key"},
    {"name: \"2\"", 9, "channel: -1", "channel: 1.5", "branches[1].sensors[0].channel: not an integer (\"1.5\")"},
    {"name: \"2\"", 9, "channel: -1", "channel: -2", "branches[1].sensors[0].channel: channel -2 out of range"},
    {"name: \"2\"", 9, "channel: -1", "channel: 32",
     "branches[1].sensors[0].channel: channel 32 out of range (-1 for none, else 0..31)"},
    {"name: \"2\"", 0, "name: \"2\"", "name: \"1\"", "branches[1].name: duplicate branch \"1\""},
    {"name: \"2\"", 0, "name: \"2\"", "name: \"\"", "branches[1].name: empty branch name"},
    {"name: \"2\"", 0, "name: \"2\"", "nam: \"2\"", "branches[1].nam: unknown key"},
    {"name: \"3\"", 6, "centre_3:", "x: 1\n    centre_3:", "branches[2].x: unknown key"},
    {"unit: inch", 0, "inch", "foot", "unit: unsupported unit \"foot\" (expected inch, millimetre or metre)"},
    {"angle_unit: radian", 0, "radian", "degree", "angle_unit: unsupported angle unit \"degree\""},
    {"version: 1", 0, "1", "2", "version: unsupported version 2"},
    {"version: 1", 0, "1", "one", "version: not an integer"},
    {"version: 1", 0, "version: 1", "verison: 1", "version: missing key"},
    {"position: [0, 0, 0]", 0, "position", "positoin", "T_PE.positoin: unknown key"},
    {"rpy: [0, 0, 0]", 0, "rpy: [0, 0, 0]", "rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 2]]",
     "T_PE.rotation: not a rotation matrix"},
    {"rpy: [0, 0, 0]", 0, "rpy: [0, 0, 0]", "rotation: [[1, 0, 0], [0, 1, 0]]",
     "T_PE.rotation: wrong sequence length: expected 3 rows, got 2"},
    {"rpy: [0, 0, 0]", 0, "rpy: [0, 0, 0]", "rpy: [0, 0, x]", "T_PE.rpy[2]: not a number (\"x\")"},
    {"name: \"3\"", 7, "attachment_P: [1.299038105676658, -0.75, 0]", "attachment_P: [1.299038105676658, 3.75, 0]",
     "branches[2].attachment_P: the three attachment_P points are collinear"},
    {"name: \"2\"", 1, "base: {", "base: {phi: [", "YAML syntax error"},
    {"name: \"2\"", 3, "a: 3.2", "a: 1e308", "branches[1].joints[0].a: 1e+308 is not a plausible length (|x| <= "},
    {"name: \"2\"", 5, "alpha: 1.5707963267948966", "alpha: 100",
     "branches[1].joints[2].alpha: 100 is not a plausible angle"},
    {"name: \"2\"", 4, "lower: -.inf", "lower: -1e6", "branches[1].joints[1].lower: -1e+06 is not a plausible angle"},
    {"name: \"2\"", 1, "r_b: 4.5", "r_b: 1e5", "branches[1].base.r_b: 1e+05 is not a plausible length"},
    {"name: \"2\"", 6, "[0, 0, 4]", "[0, 0, 4e4]", "branches[1].centre_3[2]: 40000 is not a plausible length"},
    {"name: \"2\"", 9, "channel: -1, gain: 0", "channel: 5, gain: 0",
     "branches[1].sensors[0].gain: zero on a wired channel"},
    {"name: \"2\"", 9, "gain: 0", "gain: 2", "branches[1].sensors[0].gain: 2 is not a plausible gain"},
    {"name: \"2\"", 9, "offset: 0", "offset: -1e9", "branches[1].sensors[0].offset: -1e+09 is not a plausible offset"},
    {"position: [0, 0, 0]", 0, "[0, 0, 0]", "[0, 0, 1e300]", "T_PE.position[2]: 1e+300 is not a plausible length"},
    {"version: 1", 0, "1", "\"1\"", "version: not an integer (\"1\")"},
    {"name: \"example\"", 0, "\"example\"", "42", "name: not a string (the number 42; quote it)"},
    {"name: \"2\"", 0, "\"2\"", "2", "branches[1].name: not a string (the number 2; quote it)"},
};

TEST(ModelFile, BadFilesNameLineKeyAndReason) {
  for (const BadFile& b : bad_files) {
    int line = 0;
    const std::string text = edited(b.anchor, b.offset, b.from, b.to, line);
    SCOPED_TRACE(b.message);
    try {
      parse_model(text, "bad.yaml");
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const ModelFileError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
      EXPECT_EQ(e.source(), "bad.yaml");
      const std::string prefix = "bad.yaml:" + std::to_string(line) + ": ";
      EXPECT_EQ(what.rfind(prefix, 0), 0u) << what << " (expected line " << line << ")";
      EXPECT_NE(what.find(b.message), std::string::npos) << what;
    }
  }
}

TEST(ModelFile, TwoSensorsOnOneChannelNameBoth) {
  std::string text = format_model(rsi_nominal_model());
  const std::size_t second = text.find("channel: 22");  // branch B's joint 2
  ASSERT_NE(second, std::string::npos);
  text.replace(second, 11, "channel: 18");
  const int line = int(std::count(text.begin(), text.begin() + std::ptrdiff_t(second), '\n')) + 1;
  try {
    parse_model(text, "dup.yaml");
    ADD_FAILURE() << "accepted";
  } catch (const ModelFileError& e) {
    EXPECT_EQ(std::string(e.what()), "dup.yaml:" + std::to_string(line) +
                                         ": branches[1].sensors[1].channel: duplicate channel 18 (also "
                                         "branches[0].sensors[0])");
  }
}

TEST(ModelFile, BadDocuments) {
  const auto message = [](const std::string& text) -> std::string {
    try {
      parse_model(text, "doc.yaml");
    } catch (const ModelFileError& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_EQ(message(""), "doc.yaml:1: empty document (expected a model mapping)");
  EXPECT_EQ(message("- 1\n- 2\n"), "doc.yaml:1: expected a model mapping, got a sequence");
  std::string two = format_model(example_model());
  two = two.substr(0, two.find("  - name: \"3\"")) + "T_PE:\n  position: [0, 0, 0]\n  rpy: [0, 0, 0]\n";
  EXPECT_NE(message(two).find("branches: wrong sequence length: expected 3 branches, got 2"), std::string::npos)
      << message(two);
  const std::string text = format_model(example_model());
  EXPECT_NE(message(text + "extra: 1\n").find(": extra: unknown key"), std::string::npos);
  EXPECT_NE(message(text + "unit: inch\n").find(": unit: duplicate key"), std::string::npos);
  std::string both = text;
  both.insert(both.find("  rpy:"), "  rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n");
  EXPECT_NE(message(both).find("T_PE: both rpy and rotation given"), std::string::npos) << message(both);
  EXPECT_NE(message(text + "---\nversion: 1\n").find(": more than one YAML document"), std::string::npos)
      << message(text + "---\n");
  std::string tagged = text;
  tagged.replace(tagged.find("r_b: 4.5"), 8, "r_b: !!str 4.5");
  EXPECT_NE(message(tagged).find("branches[0].base.r_b: not a number (tagged tag:yaml.org,2002:str)"),
            std::string::npos)
      << message(tagged);
  std::string no_T_PE = text.substr(0, text.find("T_PE:"));
  expect_same(parse_model(no_T_PE, "doc.yaml"), example_model());  // T_PE defaults to identity
  // A ',' outside a flow collection, alone or after a document (fuzz_model_file: yaml-cpp's
  // LoadAll loops on it for ever, filling the memory).
  EXPECT_EQ(message(","), "doc.yaml:1: YAML syntax error: ',' outside a flow sequence or mapping (column 1)");
  EXPECT_EQ(message(",~"), "doc.yaml:1: YAML syntax error: ',' outside a flow sequence or mapping (column 1)");
  EXPECT_EQ(message("[a],"), "doc.yaml:1: YAML syntax error: ',' outside a flow sequence or mapping (column 4)");
  EXPECT_EQ(message("{version: 1},\n"),
            "doc.yaml:1: YAML syntax error: ',' outside a flow sequence or mapping (column 13)");
  EXPECT_EQ(message("- a\n,\n"), "doc.yaml:2: YAML syntax error: ',' outside a flow sequence or mapping (column 1)");
  const int after_text = int(std::count(text.begin(), text.end(), '\n')) + 1;
  EXPECT_EQ(message(text + "---\n---\n"),
            "doc.yaml:" + std::to_string(after_text) + ": more than one YAML document (one model per file)");
}

// --- The four-branch (3-4) form --------------------------------------------------------

/// Every field of both: the two views hold all four branches.
void expect_same(const FourBranchModel<double>& a, const FourBranchModel<double>& b) {
  for (int c = 0; c < 2; ++c) {
    SCOPED_TRACE("view " + std::to_string(c));
    expect_same(a.view(c), b.view(c));
  }
}

/// The constructed design with eight 2-2-2-2 modes (test_fdp_four), its fourth branch made
/// rich: a prismatic joint, limits, sensors, a non-identity T_PE.
FourBranchModel<double> rich_four_branch_model() {
  FourBranchModel<double> m = test::revolute_eight_design().model;
  m.unit = LengthUnit::millimetre;
  m.branches[3].joints[2].type = JointType::prismatic;
  m.branches[3].joints[2].lower = -0.5;
  m.branches[3].sensors[1] = {21, -0.002862, 6.137053};
  m.T_PE.p = {0.25, -1.5, 3.0};
  m.T_PE.R = rot_axis(Vector3<double>(1, 2, 3).normalized(), 0.7);
  return m;
}

TEST(ModelFile, FourBranchRoundTrip) {
  for (const FourBranchModel<double>& m : {test::revolute_eight_design().model, rich_four_branch_model()}) {
    const std::string text = format_model(m);
    const FourBranchModel<double> back = parse_four_branch_model(text, "four.yaml");
    expect_same(back, m);
    EXPECT_EQ(format_model(back), text);
    const AnyModel any = parse_any_model(text, "four.yaml");
    EXPECT_TRUE(any.four_branch);
    expect_same(any.four, m);
  }
  const AnyModel three = parse_any_model(format_model(example_model()), "three.yaml");
  EXPECT_FALSE(three.four_branch);
  expect_same(three.model, example_model());

  const std::string dir = temp_dir(), path = dir + "/four.yaml";
  save_model_file(rich_four_branch_model(), path);
  expect_same(load_four_branch_model_file(path), rich_four_branch_model());
  expect_same(load_any_model_file(path).four, rich_four_branch_model());
  FourBranchModel<double> bad = rich_four_branch_model();
  bad.branches[3].joints[0].d = std::nan("");
  expect_save_refused(bad, path, "branches[3].joints[0].d: non-finite number");
  expect_same(load_four_branch_model_file(path), rich_four_branch_model());  // the old file stays
  EXPECT_EQ(entries(dir), std::vector<std::string>{"four.yaml"});
  ::unlink(path.c_str());
  ::rmdir(dir.c_str());
}

// models/four-branch-eight-modes.yaml is the constructed eight-mode design, byte for byte
// (regenerate: PARAKIN_WRITE_MODELS=1 test_model_file --gtest_filter='*ShippedFourBranch*').
TEST(ModelFile, ShippedFourBranchModelIsTheEightModeDesign) {
  FourBranchModel<double> m = test::revolute_eight_design().model;
  m.name = "four-branch-eight-modes";
  const std::string path = std::string(PARAKIN_MODELS_DIR) + "/four-branch-eight-modes.yaml";
  if (std::getenv("PARAKIN_WRITE_MODELS")) save_model_file(m, path);
  expect_same(load_four_branch_model_file(path), m);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), format_model(m));
}

/// The error of parsing `text` as `form` (3, 4 or 0 = either), "accepted" if none.
std::string four_error(const std::string& text, int form) {
  try {
    if (form == 3) parse_model(text, "four.yaml");
    if (form == 4) parse_four_branch_model(text, "four.yaml");
    if (form == 0) parse_any_model(text, "four.yaml");
  } catch (const ModelFileError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    return e.what();
  }
  return "accepted";
}

/// 1-based number of the line of `text` holding the n-th (0-based) occurrence of `key`.
int line_of(const std::string& text, const std::string& key, int n) {
  std::size_t at = 0;
  for (int k = 0; k <= n; ++k) at = text.find(key, k ? at + 1 : 0);
  return 1 + int(std::count(text.begin(), text.begin() + std::ptrdiff_t(at), '\n'));
}

TEST(ModelFile, FourBranchBadFiles) {
  FourBranchModel<double> m = test::revolute_eight_design().model;
  const std::string good = format_model(m);
  EXPECT_EQ(four_error(good, 4), "accepted");
  EXPECT_EQ(four_error(good, 0), "accepted");

  // The concurrent branches must meet: branches[1].attachment_P differs from branches[0]'s.
  FourBranchModel<double> apart = m;
  apart.branches[1].attachment_P.x() += 1e-9;
  const std::string apart_text = format_model(apart);
  EXPECT_EQ(four_error(apart_text, 4),
            "four.yaml:" + std::to_string(line_of(apart_text, "attachment_P:", 1)) +
                ": branches[1].attachment_P: not equal to branches[0].attachment_P (the concurrent branches 0 and 1 "
                "of the 3-4 form meet at one platform point)");
  EXPECT_NE(four_error(apart_text, 0).find("branches[1].attachment_P: not equal"), std::string::npos);

  // The platform triangle p_01 p_2 p_3 (branches 0, 2, 3) must not be collinear; branches
  // 0, 1, 2 (two of them the same point) are not the triangle of this form.
  FourBranchModel<double> flat = m;
  flat.branches[3].attachment_P = 2.0 * flat.branches[2].attachment_P - flat.branches[0].attachment_P;
  const std::string flat_text = format_model(flat);
  EXPECT_EQ(four_error(flat_text, 4),
            "four.yaml:" + std::to_string(line_of(flat_text, "attachment_P:", 3)) +
                ": branches[3].attachment_P: the attachment_P points of branches 0, 2 and 3 are collinear (the "
                "platform frame is undefined)");

  // Four distinct branch names.
  FourBranchModel<double> twice = m;
  twice.branches[3].name = twice.branches[1].name;
  const std::string twice_text = format_model(twice);
  EXPECT_EQ(four_error(twice_text, 4), "four.yaml:" + std::to_string(line_of(twice_text, "- name:", 3)) +
                                           ": branches[3].name: duplicate branch \"D\" (also branches[1])");

  // The per-field checks apply to every branch, the fourth included.
  std::string typo = good;
  typo.replace(typo.rfind("alpha:"), 6, "alpah:");
  EXPECT_NE(four_error(typo, 4).find(": branches[3].joints[2].alpah: unknown key"), std::string::npos)
      << four_error(typo, 4);

  // The wrong form for the reader, and branch counts of neither form.
  const int branches_line = line_of(good, "branches:", 0) + 1;
  EXPECT_EQ(four_error(good, 3), "four.yaml:" + std::to_string(branches_line) +
                                     ": branches: wrong sequence length: expected 3 branches, got 4 (a four-branch "
                                     "3-4 model, not accepted here)");
  EXPECT_NE(four_error(format_model(example_model()), 4)
                .find(": branches: wrong sequence length: expected 4 branches, got 3 (a three-branch model, not "
                      "the four-branch 3-4 form)"),
            std::string::npos);
  std::string five = good;
  const std::size_t b3 = five.find("  - name:", five.find("  - name: \"C\""));
  const std::size_t end = five.find("T_PE:");
  std::string extra = five.substr(b3, end - b3);
  extra.replace(extra.find("name: \""), 8, "name: \"E");
  five.insert(end, extra);
  EXPECT_NE(four_error(five, 0).find(": branches: wrong sequence length: expected 3 branches (or 4: the 3-4 form), "
                                     "got 5"),
            std::string::npos)
      << four_error(five, 0);
  EXPECT_NE(four_error(five, 4).find(": branches: wrong sequence length: expected 4 branches, got 5"),
            std::string::npos)
      << four_error(five, 4);
}

}  // namespace
}  // namespace parakin
