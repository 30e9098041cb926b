// The Python module `armlab`: Scenario, run() -> Run, Session (session.cpp), sweep()
// (sweep.cpp). python/README.md is its manual.
#include <Python.h>

#include <memory>
#include <nlohmann/json.hpp>

#include "app/lab/report.h"
#include "python/bind.h"

namespace armlab::python {

std::vector<std::string> SetsFromDict(const py::handle& dict, const std::string& prefix) {
  std::vector<std::string> out;
  if (dict.is_none()) return out;
  if (!py::isinstance<py::dict>(dict)) {
    throw py::type_error("expected a dict {field: value}, got " +
                         py::str(py::type::of(dict)).cast<std::string>());
  }
  const py::object dumps = py::module_::import("json").attr("dumps");
  for (const auto& [key, value] : dict.cast<py::dict>()) {
    py::object v = py::reinterpret_borrow<py::object>(value);
    if (py::hasattr(v, "item") && py::hasattr(v, "dtype")) v = v.attr("item")();  // numpy scalar
    out.push_back(prefix + py::str(key).cast<std::string>() + "=" + dumps(v).cast<std::string>());
  }
  return out;
}

Scenario LoadScenario(const std::string& path, const std::vector<std::string>& sets) {
  Scenario s;
  s.path = path;
  s.sets = sets;
  py::gil_scoped_release release;
  s.scenario = sim::LoadScenario(path, sets);
  return s;
}

std::vector<std::string> RunSets(const Scenario& s, const py::object& controller,
                                 const py::object& gains, const py::object& set) {
  std::vector<std::string> sets = s.sets;
  for (auto& x : SetsFromDict(set)) sets.push_back(std::move(x));
  for (auto& x : SetsFromDict(gains, "gains.")) sets.push_back(std::move(x));
  if (!controller.is_none()) {
    sets.push_back("controller.name=" + nlohmann::json(controller.cast<std::string>()).dump());
  }
  return sets;
}

py::dict LogDict(const sim::Session& session) {
  const sim::Log& log = session.log();
  const auto& names = session.layout().names;
  const size_t rows = log.rows(), cols = names.size();
  py::array_t<double> table({cols, rows});
  {
    double* out = table.mutable_data();
    py::gil_scoped_release release;
    for (size_t r = 0; r < rows; ++r) {
      const double* row = log.Row(r);
      for (size_t c = 0; c < cols; ++c) out[c * rows + r] = row[c];
    }
  }
  py::dict d;
  for (size_t c = 0; c < cols; ++c) {
    d[py::str(names[c])] = table.attr("__getitem__")(c);  // a view: row c, contiguous
  }
  return d;
}

py::object MetricsDict(const sim::Session& session) {
  return py::module_::import("json").attr("loads")(sim::MetricsJson(session));
}

long StepTicks(sim::Session& session, long ticks, bool timed) {
  const long end = static_cast<long>(session.reference().size());
  long done = 0;
  while (done < ticks && session.status() == sim::Session::Status::kRunning) {
    const long before = session.tick();
    const long batch = std::min(kBatchTicks, ticks - done);
    {
      py::gil_scoped_release release;
      if (timed) {
        session.RunToEnd(nullptr, {}, batch);
      } else {
        for (long k = 0; k < batch && session.tick() < end && session.Step(); ++k) {
        }
        // At duration_s: "finished" as RunToEnd says it (also when the trajectory loops).
        if (session.tick() >= end) session.RunToEnd(nullptr, {}, 0);
      }
    }
    const long stepped = session.tick() - before;
    done += stepped;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (stepped == 0) break;
  }
  return done;
}

namespace {

// The outcome of run(): metrics.json's fields, the log, and what produced them.
struct Run {
  py::object metrics;
  py::list events;  // metrics.json's "events": the response metrics per disturbance event
  py::dict log;
  std::string controller, status, message;
  long ticks = 0;
};

Run RunScenario(const Scenario& scenario, const py::object& controller, const py::object& gains,
                const py::object& set) {
  const Scenario s = LoadScenario(scenario.path, RunSets(scenario, controller, gains, set));
  std::unique_ptr<sim::Session> session;
  {
    py::gil_scoped_release release;
    session = std::make_unique<sim::Session>(s.scenario);
  }
  StepTicks(*session, static_cast<long>(session->reference().size()), true);
  Run r;
  r.metrics = MetricsDict(*session);
  const py::dict md = r.metrics.cast<py::dict>();
  if (md.contains("events")) r.events = md["events"].cast<py::list>();
  r.log = LogDict(*session);
  r.controller = session->controller_name();
  r.status = session->status() == sim::Session::Status::kDiverged ? "diverged" : "finished";
  r.message = session->message();
  r.ticks = session->tick();
  return r;
}

}  // namespace

}  // namespace armlab::python

PYBIND11_MODULE(armlab, m) {
  namespace py = pybind11;
  using namespace armlab::python;
  m.doc() =
      "armlab: the tracking-control lab of the Seed Noid R7F arm (python/README.md). The same "
      "libraries as the `armlab` command line: Scenario.load, run, Session, sweep.";
  // Bad input (a scenario field, a gain, a value of the wrong kind): ValueError with the
  // message `armlab` prints (file and field).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const armlab::ModelError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  py::class_<Scenario>(m, "Scenario",
                       "A scenario file as `armlab run --scenario FILE --set ...` reads it.")
      .def_static(
          "load",
          [](const std::string& path, const py::object& set) {
            return LoadScenario(path, SetsFromDict(set));
          },
          py::arg("path"), py::arg("set") = py::none(),
          "Reads and validates a scenario (docs/headless.md). set: {field path: value}, the "
          "command line's --set (e.g. {'duration_s': 2, 'gains.lambda': 20}). Bad input "
          "raises ValueError naming the file and the field.")
      .def_property_readonly("path", [](const Scenario& s) { return s.path; })
      .def_property_readonly(
          "overrides", [](const Scenario& s) { return s.sets; },
          "the --set strings (field=JSON value) it was loaded with")
      .def_property_readonly("name", [](const Scenario& s) { return s.scenario.name; })
      .def_property_readonly("description",
                             [](const Scenario& s) { return s.scenario.description; })
      .def_property_readonly("urdf", [](const Scenario& s) { return s.scenario.urdf; })
      .def_property_readonly("duration_s", [](const Scenario& s) { return s.scenario.duration_s; })
      .def_property_readonly("control_hz",
                             [](const Scenario& s) { return s.scenario.rates.control_hz; })
      .def_property_readonly("controller",
                             [](const Scenario& s) { return s.scenario.controller.name; })
      .def_property_readonly("gain_set",
                             [](const Scenario& s) { return s.scenario.controller.gain_set; })
      .def(
          "with_set",
          [](const Scenario& s, const py::object& set) {
            std::vector<std::string> sets = s.sets;
            for (auto& x : SetsFromDict(set)) sets.push_back(std::move(x));
            return LoadScenario(s.path, sets);
          },
          py::arg("set"), "The same scenario with more overrides (validated again).")
      .def("__repr__", [](const Scenario& s) {
        return "<armlab.Scenario " + s.scenario.name + " from " + s.path + ", " +
               std::to_string(s.sets.size()) + " override(s)>";
      });

  py::class_<Run>(m, "Run", "The outcome of armlab.run (the files `armlab run` writes).")
      .def_readonly("metrics", &Run::metrics,
                    "metrics.json's fields (dict): the same values, to every digit")
      .def_readonly("events", &Run::events,
                    "the response metrics of every disturbance event (metrics.json's "
                    "\"events\": a dict each, with its time, kind, peak tip deviation, time to "
                    "the peak, settling time, IAE, ITAE, peak and RMS torque)")
      .def_readonly("log", &Run::log,
                    "log.csv's columns: {column name: float64 numpy array}, in the CSV's "
                    "order (pandas.DataFrame(run.log) makes a table of it)")
      .def_readonly("controller", &Run::controller)
      .def_readonly("status", &Run::status, "'finished' or 'diverged'")
      .def_readonly("message", &Run::message, "why it diverged, or ''")
      .def_readonly("ticks", &Run::ticks)
      .def("__repr__", [](const Run& r) {
        return "<armlab.Run " + r.controller + " " + r.status + " after " +
               std::to_string(r.ticks) + " ticks>";
      });

  m.def("run", &RunScenario, py::arg("scenario"), py::arg("controller") = py::none(),
        py::arg("gains") = py::none(), py::arg("set") = py::none(),
        "One headless run, as `armlab run --scenario F [--controller C] [--set gains.X=V ...]`: "
        "returns Run (metrics, log). gains: {name: value}; set: more scenario overrides. "
        "Ctrl+C raises KeyboardInterrupt.");

  BindSession(m);
  BindSweep(m);
}
