#include "tools/camsim/scenario_command.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sim/scenario.h"

namespace icewatch::tools {
namespace {

struct Result {
  int code;
  std::string out, err;
};

Result RunCmd(const std::vector<std::string>& args) {
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int code = RunScenarioCommand(args);
  return {code, testing::internal::GetCapturedStdout(), testing::internal::GetCapturedStderr()};
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class ScenarioCommandTest : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("icewatch_scenario_cmd_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

TEST_F(ScenarioCommandTest, WritesALoadableSiteAndItsSummary) {
  const Result r = RunCmd({"--random", "--seed", "12", "--out", Path("a.json")});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const sim::Scenario s = sim::LoadScenario(Path("a.json"));
  EXPECT_EQ(j["name"], "generated-12");
  EXPECT_EQ(s.name, "generated-12");
  EXPECT_EQ(j["gcps"].get<std::size_t>(), s.gcps.size());
  EXPECT_EQ(j["epochs"].size(), s.ice.size());
  ASSERT_EQ(j["cameras"].size(), 2u);
  EXPECT_NEAR(j["cameras"][1]["height_m"].get<double>(), s.cameras[1].enu.z() - s.surface_up_m,
              1e-9);
  EXPECT_FALSE(s.waterline.empty());  // survey imperfections by default
  // The same seed writes the same bytes; --perfect-survey drops the truth fields.
  ASSERT_EQ(RunCmd({"--random", "--seed", "12", "--out", Path("b.json")}).code, 0);
  EXPECT_EQ(Slurp(Path("a.json")), Slurp(Path("b.json")));
  ASSERT_EQ(RunCmd({"--random", "--seed", "12", "--out", Path("c.json"), "--perfect-survey"}).code,
            0);
  EXPECT_TRUE(sim::LoadScenario(Path("c.json")).waterline.empty());
}

TEST_F(ScenarioCommandTest, BadArgumentsAreNamed) {
  Result r = RunCmd({"--seed", "1", "--out", Path("x.json")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--random"), std::string::npos) << r.err;
  r = RunCmd({"--random", "--seed", "-3", "--out", Path("x.json")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--seed"), std::string::npos) << r.err;
  r = RunCmd({"--random", "--seed", "1"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  r = RunCmd({"--random", "--seed", "1", "--out", Path("x.json"), "--min-across", "900"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("min_across_m"), std::string::npos) << r.err;
  r = RunCmd({"--random", "--seed", "1", "--out", Path("x.json"), "--bogus", "1"});
  EXPECT_EQ(r.code, 2);
  r = RunCmd({"--random", "--seed", "1", "--out", Path("no/such/dir/x.json")});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("cannot write"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace icewatch::tools
