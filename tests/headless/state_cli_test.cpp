// `armlab run --save-state-at T --state-out FILE` and `--from-state FILE` (app/lab/
// session_state.h) through the real command line: the continued run's log.csv rows equal the
// saved run's after T byte for byte; --set branches from the same moment; a damaged, truncated
// or foreign state file is refused with exit 2 naming the file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "tests/common/cli_util.h"

namespace {

using namespace armlab::test;

std::vector<std::string> Lines(const std::string& path) {
  std::vector<std::string> lines;
  std::istringstream in(Read(path));
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// The rows of log.csv whose time (the first column) is at least t.
std::vector<std::string> RowsFrom(const std::vector<std::string>& lines, double t) {
  std::vector<std::string> out;
  for (size_t i = 1; i < lines.size(); ++i) {
    if (std::stod(lines[i].substr(0, lines[i].find(','))) >= t - 1e-9) out.push_back(lines[i]);
  }
  return out;
}

const std::string kPaper = " --scenario '" + Scenario("paper_spiral.json") + "' --set duration_s=4";

// One saved run shared by the tests below (4 s of the paper's scenario, the state at 3 s).
struct Saved {
  std::string dir, state;
  std::vector<std::string> log;
};
const Saved& SavedRun() {
  static const Saved saved = [] {
    Saved s;
    // One folder per test process: ctest runs these tests in parallel, each process makes its
    // own saved run (a shared folder made the second wait on the first's lock).
    s.dir = TempDir("state_cli_" + std::to_string(::getpid()));
    s.state = s.dir + "/s.bin";
    const Result r = Armlab("run" + kPaper + " --save-state-at 3 --state-out '" + s.state +
                            "' --out '" + s.dir + "/a' --no-plots");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    s.log = Lines(s.dir + "/a/log.csv");
    return s;
  }();
  return saved;
}

TEST(StateCli, FromStateReproducesTheLogRowsAfterTheSavedTime) {
  const Saved& s = SavedRun();
  ASSERT_EQ(s.log.size(), 4001u);
  const Result r =
      Armlab("run" + kPaper + " --from-state '" + s.state + "' --out '" + s.dir + "/b' --no-plots");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> b = Lines(s.dir + "/b/log.csv");
  ASSERT_EQ(b.size(), 1001u);
  EXPECT_EQ(b[0], s.log[0]) << "the same header";
  const std::vector<std::string> after = RowsFrom(s.log, 3.0);
  ASSERT_EQ(after.size(), 1000u);
  EXPECT_EQ(b[1].substr(0, 2), "3,") << b[1].substr(0, 40);
  EXPECT_TRUE(std::vector<std::string>(b.begin() + 1, b.end()) == after)
      << "the rows after t = 3 s differ";
  // metrics.json: the whole run's figures (the sums are part of the state).
  const auto ma = ReadJson(s.dir + "/a/metrics.json"), mb = ReadJson(s.dir + "/b/metrics.json");
  for (const char* key : {"mse_x", "rms_y", "max_error", "peak_torque_max", "chattering"}) {
    if (!ma.contains(key)) continue;
    EXPECT_EQ(ma[key], mb[key]) << key;
  }
  EXPECT_EQ(ma["rms_x"], mb["rms_x"]);
}

TEST(StateCli, StateOutWithoutOutStopsAtTheSavedTime) {
  const Saved& s = SavedRun();
  const std::string state = s.dir + "/only.bin";
  // The form: no --out, the run stops at T and writes the state only.
  const Result r = Armlab("run" + kPaper + " --save-state-at 3 --state-out '" + state + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote " + state + " (t = 3 s)"), std::string::npos) << r.output;
  const Result c = Armlab("run" + kPaper + " --from-state '" + state + "' --out '" + s.dir +
                          "/c' --no-plots --quiet");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  const std::vector<std::string> rows = Lines(s.dir + "/c/log.csv");
  EXPECT_TRUE(std::vector<std::string>(rows.begin() + 1, rows.end()) == RowsFrom(s.log, 3.0));
}

TEST(StateCli, SetGainsBranchesFromTheSavedMoment) {
  const Saved& s = SavedRun();
  const Result r = Armlab("run" + kPaper + " --from-state '" + s.state +
                          "' --set gains.kv=60 --out '" + s.dir + "/kv' --no-plots --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Csv branch = ReadCsv(s.dir + "/kv/log.csv");
  const Csv base = ReadCsv(s.dir + "/a/log.csv");
  ASSERT_EQ(branch.rows(), 1000u);
  // The first row is the saved moment's state (q, q_d), with the new gains' torque.
  EXPECT_EQ(branch["q_2_rad"][0], base["q_2_rad"][3000]);
  EXPECT_EQ(branch["time"][0], 3.0);
  EXPECT_NE(branch["tau_2_Nm"][0], base["tau_2_Nm"][3000]);
  EXPECT_NE(branch["q_2_rad"][500], base["q_2_rad"][3500]);
}

TEST(StateCli, RefusesADamagedTruncatedOrForeignStateFile) {
  const Saved& s = SavedRun();
  const std::string bytes = Read(s.state);
  ASSERT_GT(bytes.size(), 1000u);
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x01);
  const std::string flip = Write(s.dir, "flipped.bin", flipped);
  const std::string cut = Write(s.dir, "truncated.bin", bytes.substr(0, bytes.size() - 100));
  struct Case {
    std::string args, file, says;
  };
  const std::vector<Case> cases = {
      {kPaper, flip, "damaged or truncated"},
      {kPaper, cut, "damaged or truncated"},
      {" --scenario '" + Scenario("no_disturbance.json") + "' --set duration_s=4", s.state,
       "scenario 'paper_spiral'"},
      {kPaper + " --controller smc_ndo", s.state, "controller rbf_ndo (this run: smc_ndo)"},
      {kPaper + " --set duration_s=5", s.state, "duration_s"},
  };
  for (const Case& c : cases) {
    const Result r = Armlab("run" + c.args + " --from-state '" + c.file + "' --out '" + s.dir +
                            "/refused' --quiet");
    EXPECT_EQ(r.exit_code, 2) << c.file << ": " << r.output;
    EXPECT_NE(r.output.find(c.file + ": "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.says), std::string::npos) << r.output;
  }
}

TEST(StateCli, BadStateFlagsExitTwoBeforeAnyWork) {
  const Saved& s = SavedRun();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {" --save-state-at 3 --out '" + s.dir + "/x'", "--save-state-at and --state-out"},
      {" --save-state-at 9 --state-out '" + s.dir + "/x.bin'", "after the run's end"},
      {" --save-state-at nan --state-out '" + s.dir + "/x.bin'", "--save-state-at"},
      {" --from-state /dev/null --out '" + s.dir + "/x'",
       "/dev/null: the state file is a character"},
      {" --from-state '" + Write(s.dir, "empty.bin", "") + "' --out '" + s.dir + "/x'",
       "empty.bin: not a state file armlab wrote"},
      {" --from-state '" + s.dir + "' --out '" + s.dir + "/x'", "directory"},
      {" --from-state '" + s.state + "'", "--from-state needs --out"},
  };
  for (const auto& [args, says] : cases) {
    const Result r = Armlab("run" + kPaper + args, 60);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << args << ": " << r.output;
  }
}

}  // namespace
