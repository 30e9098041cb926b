// Shared pieces of the Python module `armlab` (python/README.md): the scenario handle, the
// conversions of a log and of metrics.json into Python objects, and the stepping loop that
// releases the GIL and checks for Ctrl+C between batches. The module is a front end: every
// figure comes from the libraries `armlab` itself runs (app/lab), nothing is computed here.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "app/lab/scenario.h"
#include "app/lab/session.h"

namespace armlab::python {

namespace py = pybind11;

// A scenario as `armlab run --scenario FILE --set ...` reads it: the file, the overrides (JSON
// values as text, the command line's `--set key=value`) and the validated result.
struct Scenario {
  std::string path;
  std::vector<std::string> sets;
  sim::Scenario scenario;
};

// `key=value` strings from a dict {key: value}; each value as JSON text (json.dumps: numbers
// by their shortest round-trip repr, so 0.1 stays 0.1; str, bool, lists as JSON).
std::vector<std::string> SetsFromDict(const py::handle& dict, const std::string& prefix = "");
// Loads path with sets (sim::LoadScenario, the GIL released: it reads the URDF).
Scenario LoadScenario(const std::string& path, const std::vector<std::string>& sets);
// The scenario's sets plus controller / gains / set arguments, as `armlab run --controller C
// --set gains.X=V` adds them (the controller last, as cmd_run.cpp does).
std::vector<std::string> RunSets(const Scenario& s, const py::object& controller,
                                 const py::object& gains, const py::object& set);

// The log's rows as {column name: float64 array}: one (columns x rows) array whose rows are
// the columns (each contiguous), handed out as views.
py::dict LogDict(const sim::Session& session);
// metrics.json of the session (sim::MetricsJson) through Python's json.loads: the same
// doubles, so print() shows the same digits as the file.
py::object MetricsDict(const sim::Session& session);

// Steps up to `ticks` ticks, stopping at the end of the scenario (duration_s, as RunToEnd) or
// on divergence, in batches with the GIL released; between batches PyErr_CheckSignals, so that
// Ctrl+C raises KeyboardInterrupt (py::error_already_set) with the session between two ticks.
// Returns the ticks stepped. timed: through RunToEnd (metrics.json's wall and CPU times, as
// `armlab run` measures them: run()); otherwise Session::Step() alone (Session.step: RunToEnd's
// thread-CPU clock costs ~4.7 us a call on this virtual machine, more than a third of a tick).
long StepTicks(sim::Session& session, long ticks, bool timed);
constexpr long kBatchTicks = 200;  // ~2.5 ms of the paper scenario: Ctrl+C answers at once

void BindSession(py::module_& m);
void BindSweep(py::module_& m);

}  // namespace armlab::python
