// Running the real `armlab` binary (ARMLAB_EXE) from a test, and reading what it wrote.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace armlab::test {

struct Result {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// Runs a shell command line, stdout and stderr captured; timeout_s > 0 bounds it with
// `timeout` (exit code 124 on a hang).
inline Result Shell(const std::string& cmd, int timeout_s = 0) {
  const std::string bounded =
      (timeout_s > 0 ? "timeout " + std::to_string(timeout_s) + " " : std::string()) + cmd;
  Result r;
  FILE* p = popen((bounded + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) r.output.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline std::string Exe() { return std::string("'") + ARMLAB_EXE + "'"; }

inline Result Armlab(const std::string& args, int timeout_s = 0) {
  return Shell(Exe() + " " + args, timeout_s);
}

inline std::string Asset(const std::string& name) {
  return std::string(ARMLAB_SOURCE_DIR) + "/assets/" + name;
}

inline std::string Scenario(const std::string& name) { return Asset("scenarios/" + name); }

// The test binary's temp folder: CLI_TEST_TMP, or the headless tests' HEADLESS_TEST_TMP.
#ifndef CLI_TEST_TMP
#define CLI_TEST_TMP HEADLESS_TEST_TMP
#endif

// A fresh directory per test under the build tree's temp folder.
inline std::string TempDir(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(CLI_TEST_TMP) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

inline std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Writes `text` to DIR/NAME; returns the path.
inline std::string Write(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

inline nlohmann::json ReadJson(const std::string& path) {
  return nlohmann::json::parse(Read(path));
}

// A CSV with a header line: the columns by name.
struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
  int Column(const std::string& name) const {
    for (size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return static_cast<int>(i);
    }
    return -1;
  }
  const std::vector<double>& operator[](const std::string& name) const {
    static const std::vector<double> empty;
    const int c = Column(name);
    return c < 0 ? empty : columns[static_cast<size_t>(c)];
  }
  size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
};

inline Csv ReadCsv(const std::string& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return csv;
  std::stringstream hs(line);
  for (std::string cell; std::getline(hs, cell, ',');) csv.names.push_back(cell);
  csv.columns.resize(csv.names.size());
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    size_t c = 0;
    for (std::string cell; std::getline(ls, cell, ',') && c < csv.columns.size(); ++c) {
      csv.columns[c].push_back(std::strtod(cell.c_str(), nullptr));
    }
  }
  return csv;
}

}  // namespace armlab::test
