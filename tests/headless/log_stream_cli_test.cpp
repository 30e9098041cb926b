// `armlab run`'s streamed log end to end: log.csv byte-identical to the in-memory log of the
// same run, --log-rate and --log-columns by content, their bad values refused before any work,
// and an interrupted run's log whole and marked partial.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/lab/session.h"
#include "tests/common/cli_util.h"

namespace {

using armlab::test::Armlab;
using armlab::test::Asset;
using armlab::test::Exe;
using armlab::test::Read;
using armlab::test::ReadJson;
using armlab::test::Result;
using armlab::test::Shell;
using armlab::test::TempDir;

std::string Spiral() { return Asset("scenarios/paper_spiral.json"); }

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) out.push_back(line);
  return out;
}

std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

TEST(LogStreamCli, RunLogCsvHasTheBytesOfTheInMemoryLogOfTheSameRun) {
  const std::string dir = TempDir("stream_paper");
  const Result r = Armlab("run --scenario " + Spiral() + " --quiet --no-plots --out " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The path before the stream: the whole table in memory, written at the end.
  armlab::sim::Session s(armlab::sim::LoadScenario(Spiral()));
  s.RunToEnd();
  ASSERT_EQ(s.log().rows(), 8000u);
  s.WriteCsv(dir + "/memory.csv");
  const std::string streamed = Read(dir + "/log.csv"), memory = Read(dir + "/memory.csv");
  EXPECT_EQ(streamed.size(), memory.size());
  EXPECT_TRUE(streamed == memory);
  const auto m = ReadJson(dir + "/metrics.json");
  EXPECT_EQ(m["log"]["rows"], 8000);
  EXPECT_EQ(m["log"]["every_ticks"], 1);
  EXPECT_EQ(m["log"]["complete"], true);
}

TEST(LogStreamCli, LogRateAndColumnsWriteEveryTenthTickOfTheNamedGroups) {
  const std::string full = TempDir("stream_full"), small = TempDir("stream_small");
  ASSERT_EQ(Armlab("run --scenario " + Spiral() + " --quiet --no-plots --out " + full).exit_code,
            0);
  const Result r =
      Armlab("run --scenario " + Spiral() +
             " --quiet --no-plots --log-rate 100 --log-columns e_p,tau --out " + small);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> a = Lines(Read(full + "/log.csv"));
  const std::vector<std::string> b = Lines(Read(small + "/log.csv"));
  ASSERT_EQ(a.size(), 8001u);
  ASSERT_EQ(b.size(), 801u);  // 8 s at 100 Hz
  EXPECT_EQ(b[0], "time,e_x_m,e_y_m,e_z_m,tau_1_Nm,tau_2_Nm,tau_3_Nm,tau_4_Nm,tau_5_Nm,tau_6_Nm");
  const std::vector<std::string> names = Cells(a[0]);
  std::vector<size_t> at;
  for (const auto& n : Cells(b[0])) {
    for (size_t c = 0; c < names.size(); ++c) {
      if (names[c] == n) at.push_back(c);
    }
  }
  ASSERT_EQ(at.size(), 10u);
  for (size_t i = 1; i < b.size(); ++i) {
    const std::vector<std::string> row = Cells(b[i]), src = Cells(a[1 + 10 * (i - 1)]);
    ASSERT_EQ(row.size(), 10u) << b[i];
    for (size_t k = 0; k < at.size(); ++k) ASSERT_EQ(row[k], src[at[k]]) << "row " << i;
  }
  const auto m = ReadJson(small + "/metrics.json");
  EXPECT_EQ(m["log"]["rows"], 800);
  EXPECT_EQ(m["log"]["every_ticks"], 10);
  EXPECT_EQ(m["log"]["rate_hz"], 100.0);
  EXPECT_EQ(m["log"]["columns"], nlohmann::json({"time", "e_p", "tau"}));
  // The metrics are the run's, whatever is logged.
  EXPECT_EQ(m["rms_x"], ReadJson(full + "/metrics.json")["rms_x"]);
}

TEST(LogStreamCli, BadLogRateOrColumnsExit2NamingTheFlagBeforeAnyWork) {
  const std::string base = TempDir("stream_bad");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--log-rate 0", "--log-rate"},
      {"--log-rate 300", "--log-rate"},
      {"--log-rate 5000", "--log-rate"},
      {"--log-rate ten", "--log-rate"},
      {"--log-columns q,nope", "--log-columns"},
      {"--log-columns tau,tau", "--log-columns"}};
  int i = 0;
  for (const auto& [flag, name] : cases) {
    const std::string out = base + "/o" + std::to_string(i++);
    const Result r = Armlab("run --scenario " + Spiral() + " " + flag + " --out " + out);
    EXPECT_EQ(r.exit_code, 2) << flag << ": " << r.output;
    EXPECT_NE(r.output.find("armlab: " + name + ": "), std::string::npos) << r.output;
    std::ifstream probe(out + "/metrics.json");
    EXPECT_FALSE(probe.good()) << flag << ": wrote an output";
  }
}

TEST(LogStreamCli, InterruptedRunLeavesWholeRowsMarkedPartial) {
  const std::string dir = TempDir("stream_int");
  const std::string wave = Asset("scenarios/real_arm_wave.json");
  const Result r =
      Shell("sh -c '" + Exe() + " run --scenario " + wave + " --set duration_s=120 --quiet --out " +
                dir + " & pid=$!; sleep 1.5; kill -INT $pid; wait $pid; echo rc=$?'",
            120);
  ASSERT_NE(r.output.find("rc=1"), std::string::npos) << r.output;
  const auto m = ReadJson(dir + "/metrics.json");
  EXPECT_EQ(m["status"], "interrupted");
  EXPECT_EQ(m["log"]["complete"], false);
  const std::string text = Read(dir + "/log.csv");
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');  // no row cut short
  const std::vector<std::string> lines = Lines(text);
  const size_t rows = lines.size() - 1;
  EXPECT_EQ(static_cast<long>(rows), m["log"]["rows"].get<long>());
  EXPECT_EQ(static_cast<long>(rows), m["ticks"].get<long>());
  EXPECT_GT(rows, 0u);
  EXPECT_LT(rows, 120000u);
  const size_t columns = Cells(lines[0]).size();
  EXPECT_EQ(columns, 129u);
  for (size_t i = 1; i < lines.size(); ++i) {
    ASSERT_EQ(Cells(lines[i]).size(), columns) << "row " << i;
  }
  // Consecutive ticks up to the stop.
  const double t_last = std::stod(Cells(lines.back())[0]);
  EXPECT_NEAR(t_last, 0.001 * static_cast<double>(rows - 1), 1e-9);
}

}  // namespace
