// armlab.Session: one experiment stepped from Python (sim::Session, the GUI's and the command
// line's session), for notebooks that write their own experiment loop.
#include <memory>
#include <mutex>

#include "app/lab/session_state.h"
#include "python/bind.h"

namespace armlab::python {
namespace {

// A sim::Session with a lock: the GIL is released while it steps, so two Python threads could
// otherwise reach one session at once (it is not thread-safe); the second gets RuntimeError.
struct PySession {
  Scenario scenario;
  std::unique_ptr<sim::Session> session;
  std::mutex busy;
};

class Use {
 public:
  explicit Use(PySession& s) : lock_(s.busy, std::try_to_lock) {
    if (!lock_.owns_lock()) {
      throw std::runtime_error("armlab.Session: in use by another thread (one thread at a time)");
    }
  }

 private:
  std::unique_lock<std::mutex> lock_;
};

const char* StatusName(sim::Session::Status s) {
  switch (s) {
    case sim::Session::Status::kRunning:
      return "running";
    case sim::Session::Status::kFinished:
      return "finished";
    case sim::Session::Status::kDiverged:
      return "diverged";
  }
  return "?";
}

sim::DisturbanceField FieldByName(const std::string& name) {
  std::string known;
  for (int i = 0; i < static_cast<int>(sim::DisturbanceField::kCount); ++i) {
    const auto f = static_cast<sim::DisturbanceField>(i);
    if (name == sim::ToString(f)) return f;
    known += std::string(i ? ", " : "") + sim::ToString(f);
  }
  throw py::value_error("unknown disturbance '" + name + "' (one of " + known + ")");
}

// The gains and the disturbance settings: what the GUI's sliders set.
void BindSettings(py::class_<PySession>& c) {
  c.def(
       "set_gain",
       [](PySession& s, const std::string& name, const py::object& value) {
         Use use(s);
         if (py::isinstance<py::str>(value)) {
           s.session->SetParamText(name, value.cast<std::string>());
         } else {
           s.session->SetParam(name, value.cast<double>());
         }
       },
       py::arg("name"), py::arg("value"),
       "Sets one gain as --set gains.NAME=V does (kind and range checked: ValueError). A "
       "bool takes True/False, an enum its name; a gain that needs a reset (nodes) resets "
       "the controller.")
      .def(
          "gains",
          [](PySession& s) {
            Use use(s);
            py::dict d;
            for (const auto& p : s.session->Params()) d[py::str(p.name)] = *p.value;
            return d;
          },
          "{gain name: value} of the current controller, as it has them")
      .def(
          "set_disturbance",
          [](PySession& s, const std::string& name, double value) {
            const auto f = FieldByName(name);
            Use use(s);
            s.session->SetDisturbance(f, value);
          },
          py::arg("name"), py::arg("value"),
          "Sets one disturbance setting as the GUI's sliders do (per-joint ones on every joint): "
          "coulomb_Nm, viscous_Nms, tau_amp_Nm, tau_freq_rad_s, torque_noise_Nm, q_noise_rad, "
          "force_N, force_along_gravity, force_dir_x/y/z, force_duration_s, impulse_Ns, "
          "force_held, grab_stiffness_N_m")
      .def(
          "disturbances",
          [](PySession& s) {
            Use use(s);
            py::dict d;
            for (int i = 0; i < static_cast<int>(sim::DisturbanceField::kCount); ++i) {
              const auto f = static_cast<sim::DisturbanceField>(i);
              d[sim::ToString(f)] = s.session->Disturbance(f);
            }
            return d;
          },
          "{setting: value} (per-joint settings: the first joint's)");
}

}  // namespace

void BindSession(py::module_& m) {
  py::class_<PySession> c(m, "Session",
                          "One experiment stepped from Python: the session `armlab run` and the "
                          "GUI's loop run (app/lab/session.h). Not for two threads at once.");
  BindSettings(c);
  c.def(py::init([](const Scenario& scenario, const py::object& controller, const py::object& gains,
                    const py::object& set) {
          auto s = std::make_unique<PySession>();
          s->scenario = LoadScenario(scenario.path, RunSets(scenario, controller, gains, set));
          py::gil_scoped_release release;
          s->session = std::make_unique<sim::Session>(s->scenario.scenario);
          return s;
        }),
        py::arg("scenario"), py::arg("controller") = py::none(), py::arg("gains") = py::none(),
        py::arg("set") = py::none(),
        "Builds the reference (IK) and the controller; the arm at q_d(0). controller, gains "
        "and set as for armlab.run.")
      .def(
          "step",
          [](PySession& s, long n) {
            if (n < 0) throw py::value_error("step: n must be >= 0");
            Use use(s);
            return StepTicks(*s.session, n, false);
          },
          py::arg("n") = 1,
          "Steps n control ticks (the GIL released), fewer when the scenario ends (duration_s) "
          "or diverges; returns the ticks stepped. Ctrl+C raises KeyboardInterrupt between two "
          "ticks, the session usable.")
      .def_property_readonly(
          "t", [](PySession& s) { return s.session->time(); }, "simulated time (s)")
      .def_property_readonly("tick", [](PySession& s) { return s.session->tick(); })
      .def_property_readonly(
          "status", [](PySession& s) { return StatusName(s.session->status()); },
          "'running', 'finished' or 'diverged'")
      .def_property_readonly("message", [](PySession& s) { return s.session->message(); })
      .def_property_readonly("dof", [](PySession& s) { return s.session->dof(); })
      .def_property_readonly("controller",
                             [](PySession& s) { return s.session->controller_name(); })
      .def_property_readonly("scenario", [](PySession& s) { return s.scenario; })
      .def(
          "record",
          [](PySession& s) {
            Use use(s);
            return LogDict(*s.session);
          },
          "The log so far: {column name: float64 numpy array} (log.csv's columns)")
      .def_property_readonly(
          "metrics",
          [](PySession& s) {
            Use use(s);
            return MetricsDict(*s.session);
          },
          "metrics.json's fields for the ticks so far (the time figures, wall_time, cpu_time "
          "and the real-time factors, stay 0: step() does not time itself)")
      .def(
          "set_controller",
          [](PySession& s, const std::string& name, const std::string& gain_set) {
            Use use(s);
            s.session->SetController(name, gain_set);
          },
          py::arg("name"), py::arg("gain_set") = "default",
          "Switches the controller (time, plant state, log kept; its own state reset)")
      .def(
          "reset",
          [](PySession& s) {
            Use use(s);
            s.session->Reset();
          },
          "Back to t = 0 (gains and disturbance settings kept)")
      .def(
          "state",
          [](PySession& s) {
            Use use(s);
            sim::SessionState state;
            s.session->SaveState(&state, /*with_history=*/true);
            return py::bytes(sim::StateFileBytes(sim::IdentityOf(*s.session, state), state));
          },
          "The session's full state now (app/lab/session_state.h: plant, controller state, "
          "noise generator, metric sums, event and learning trackers; not the gains or "
          "disturbance settings), as the bytes of a state file (`armlab run --from-state`)")
      .def(
          "restore",
          [](PySession& s, const py::bytes& bytes) {
            Use use(s);
            sim::StateIdentity id;
            sim::SessionState state;
            try {
              sim::ParseStateFile(bytes, "state", &id, &state);
              sim::CheckStateIdentity("state", id, *s.session);
            } catch (const std::exception& e) {
              throw py::value_error(e.what());
            }
            std::string why;
            if (!s.session->RestoreState(state, &why)) throw py::value_error("state: " + why);
          },
          py::arg("state"),
          "Back to a state() of this scenario and controller: the next steps are the ones that "
          "followed it, bit for bit, with this session's gains (set_gain before stepping: a "
          "branch). On this session the record is cut back to the state's tick; on another "
          "it restarts there. ValueError for another scenario, controller or a damaged state")
      .def("__repr__", [](PySession& s) {
        return "<armlab.Session " + s.scenario.scenario.name + " " + s.session->controller_name() +
               " t=" + std::to_string(s.session->time()) + " " + StatusName(s.session->status()) +
               ">";
      });
}

}  // namespace armlab::python
