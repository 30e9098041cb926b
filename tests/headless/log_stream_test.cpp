// The streamed log (app/lab/log_stream.h) in-process: the same bytes as the in-memory log, the
// sampled rows and column groups, the decimated copy's extremes, the flags' validation; and the
// reference that holds its last sample (a long run's reference stored once).
#include "app/lab/log_stream.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/lab/reference.h"
#include "app/lab/session.h"

namespace armlab::sim {
namespace {

std::string Tmp(const std::string& name) {
  const std::string dir = std::string(HEADLESS_TEST_TMP) + "/log_stream";
  std::filesystem::create_directories(dir);
  return dir + "/" + name;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) out.push_back(line);
  return out;
}

Scenario Paper(double duration_s) {
  Scenario sc = LoadScenario(std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json",
                             {"duration_s=" + std::to_string(duration_s)});
  return sc;
}

// A streamed run: the session keeps one row, the stream writes the file.
std::string StreamedCsv(const Scenario& sc, const std::string& path, LogStream::Options o,
                        LogStream* stream) {
  SessionOptions so;
  so.log_capacity = 1;
  so.log_ring = true;
  so.log_observer = stream;
  Session s(sc, so);
  o.path = path;
  o.ticks = s.reference().size();
  stream->Open(o, s.layout(), RunLogAttributes(s));
  s.RunToEnd();
  EXPECT_EQ(s.log().rows(), 1u);  // the session's table stayed at its one row
  stream->Close();
  return ReadAll(path);
}

TEST(LogStream, StreamedCsvHasTheBytesOfTheInMemoryLog) {
  const Scenario sc = Paper(2.0);
  Session full(sc);
  full.RunToEnd();
  full.WriteCsv(Tmp("memory.csv"));
  LogStream stream;
  LogStream::Options o;
  o.buffer_rows = 7;  // not a divisor of the rows: the last partial buffer is written too
  const std::string streamed = StreamedCsv(sc, Tmp("streamed.csv"), o, &stream);
  const std::string memory = ReadAll(Tmp("memory.csv"));
  EXPECT_EQ(stream.rows_written(), 2000);
  EXPECT_EQ(Lines(streamed).size(), 2001u);
  EXPECT_TRUE(streamed == memory) << "streamed " << streamed.size() << " bytes, in memory "
                                  << memory.size();
}

TEST(LogStream, RateAndColumnGroupsKeepEveryNthTickOfTheNamedGroups) {
  const Scenario sc = Paper(1.0);
  Session full(sc);
  full.RunToEnd();
  full.WriteCsv(Tmp("full.csv"));
  const std::vector<std::string> all = Lines(ReadAll(Tmp("full.csv")));
  LogStream stream;
  LogStream::Options o;
  o.every = LogRateStride(50.0, 1000.0);
  ASSERT_EQ(o.every, 20);
  o.columns = ParseLogColumns(full.layout(), "tau,q");  // in the layout's order, time first
  const std::vector<std::string> lines = Lines(StreamedCsv(sc, Tmp("sampled.csv"), o, &stream));
  ASSERT_EQ(lines.size(), 1u + 50u);  // ticks 0, 20, ..., 980
  EXPECT_EQ(lines[0],
            "time,q_1_rad,q_2_rad,q_3_rad,q_4_rad,q_5_rad,q_6_rad,tau_1_Nm,tau_2_Nm,tau_3_Nm,"
            "tau_4_Nm,tau_5_Nm,tau_6_Nm");
  const LogLayout& L = full.layout();
  for (size_t i = 1; i < lines.size(); ++i) {
    // The same cells as the full log's row of tick 20 (i - 1).
    std::vector<std::string> want, got;
    std::stringstream fs(all[1 + 20 * (i - 1)]), gs(lines[i]);
    for (std::string c; std::getline(fs, c, ',');) want.push_back(c);
    for (std::string c; std::getline(gs, c, ',');) got.push_back(c);
    ASSERT_EQ(got.size(), 13u) << lines[i];
    EXPECT_EQ(got[0], want[static_cast<size_t>(L.time)]);
    for (int j = 0; j < 6; ++j) {
      EXPECT_EQ(got[1 + static_cast<size_t>(j)], want[static_cast<size_t>(L.q + j)]);
      EXPECT_EQ(got[7 + static_cast<size_t>(j)], want[static_cast<size_t>(L.tau + j)]);
    }
  }
  EXPECT_EQ(lines.back().substr(0, 4), "0.98");
}

TEST(LogStream, FlagValuesAreRefusedNamingTheFlag) {
  const LogLayout L = MakeLayout(6);
  for (double hz : {0.0, -5.0, 300.0, 2000.0, std::nan("")}) {
    try {
      LogRateStride(hz, 1000.0);
      ADD_FAILURE() << hz << " Hz accepted";
    } catch (const ScenarioError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--log-rate: ", 0), 0u) << e.what();
    }
  }
  EXPECT_EQ(LogRateStride(1000.0, 1000.0), 1);
  EXPECT_EQ(LogRateStride(250.0, 1000.0), 4);
  for (const char* groups : {"", "q,bogus", "q,q", "q,,tau", "Q"}) {
    try {
      ParseLogColumns(L, groups);
      ADD_FAILURE() << "'" << groups << "' accepted";
    } catch (const ScenarioError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--log-columns: ", 0), 0u) << e.what();
    }
  }
  EXPECT_EQ(ParseLogColumns(L, "all").size(), L.channels.size());
  EXPECT_EQ(ParseLogColumns(L, "time").size(), 1u);
  EXPECT_EQ(ParseLogColumns(L, "e_rot,time"), (std::vector<int>{0, L.e_rot}));
  const std::string list = LogColumnGroupList();
  EXPECT_EQ(list.rfind("time,q_d,q,qd_d,qd,e,p_d,p,R_d,R,e_p,e_rot,tau,", 0), 0u) << list;
}

TEST(PlotHistory, KeepsEveryBucketsExtremesWithinItsBudget) {
  // 100,000 ticks of a slow sine with one spike up and one down, in 64 buckets.
  PlotHistory h;
  const size_t ticks = 100000;
  h.Configure(2, 0, ticks, 64);
  double row[2];
  for (size_t k = 0; k < ticks; ++k) {
    row[0] = 0.001 * static_cast<double>(k);
    row[1] = std::sin(row[0]);
    if (k == 31337) row[1] = 50.0;
    if (k == 77777) row[1] = -40.0;
    if (k == 500) row[1] = std::nan("");  // left out
    h.Add(row);
  }
  std::vector<double> t, y;
  h.Series(1, &t, &y);
  ASSERT_LE(t.size(), 128u);
  ASSERT_GE(t.size(), 64u);
  EXPECT_EQ(*std::max_element(y.begin(), y.end()), 50.0);
  EXPECT_EQ(*std::min_element(y.begin(), y.end()), -40.0);
  EXPECT_DOUBLE_EQ(t[static_cast<size_t>(std::max_element(y.begin(), y.end()) - y.begin())],
                   31.337);
  for (size_t i = 1; i < t.size(); ++i) ASSERT_LT(t[i - 1], t[i]) << i;  // time order
  for (double v : y) ASSERT_TRUE(std::isfinite(v));
  // A run no longer than the buckets is kept whole.
  PlotHistory small;
  small.Configure(2, 0, 10, 64);
  for (int k = 0; k < 10; ++k) {
    row[0] = k;
    row[1] = k * k;
    small.Add(row);
  }
  small.Series(1, &t, &y);
  ASSERT_EQ(y.size(), 10u);
  EXPECT_EQ(y[9], 81.0);
}

TEST(ReferenceHold, AJointPathPastItsLastWaypointIsStoredOnceAndRunsAsIfExpanded) {
  const std::string wave = std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/real_arm_wave.json";
  const Scenario sc = LoadScenario(wave, {"duration_s=12"});
  const auto held = BuildSharedReference(sc);
  EXPECT_EQ(held->size(), 12000u);
  EXPECT_EQ(held->stored(), 7001u);  // the waypoints end at 7 s: ticks 0 .. 7000
  EXPECT_EQ(held->Sample(11999), 7000u);
  // The same reference through its file holds every tick (the file's layout): a session on
  // either writes the same log, bit for bit.
  const std::string file = Tmp("wave_reference.bin");
  WriteReferenceFile(file, *held, ReferenceKey(sc));
  const auto expanded = ReadReferenceFile(file, ReferenceKey(sc));
  ASSERT_TRUE(expanded);
  EXPECT_EQ(expanded->stored(), 12000u);
  Session a(sc, held), b(sc, expanded);
  a.RunToEnd();
  b.RunToEnd();
  ASSERT_EQ(a.log().rows(), 12000u);
  ASSERT_EQ(b.log().rows(), a.log().rows());
  for (size_t r = 0; r < a.log().rows(); r += 997) {
    for (int c = 0; c < a.log().columns(); ++c) {
      ASSERT_EQ(a.log().Row(r)[c], b.log().Row(r)[c]) << "row " << r << " column " << c;
    }
  }
  const double* last_a = a.log().Row(a.log().rows() - 1);
  const double* last_b = b.log().Row(b.log().rows() - 1);
  for (int c = 0; c < a.log().columns(); ++c) EXPECT_EQ(last_a[c], last_b[c]) << c;
  EXPECT_EQ(a.metrics().rms_m.x(), b.metrics().rms_m.x());
}

}  // namespace
}  // namespace armlab::sim
