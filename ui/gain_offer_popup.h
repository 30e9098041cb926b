// "Apply now or at the next reset": a gain set (Load gains, Tune > Apply, a gain-set file), or a
// slider jump past 2x, while a run is under way (t > 0) waits here until the user picks in a small
// modal popup: now (ramped over the ramp beside Load gains) or held by the loop for its next reset
// (Command::at_reset); optionally with the networks' weights reset. It owns the offer waiting,
// the ramp and the slider jump being held; the gains go out through the lab's callbacks (the
// live gain table and the command queue are the lab's).
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace armlab::ui {

class GainOfferPopup {
 public:
  using Gains = std::vector<std::pair<std::string, double>>;  // by name
  // One gain to the loop by name: now (ramped over ramp_s when > 0) or held for its next reset.
  using SetGainFn =
      std::function<void(const std::string& name, double value, double ramp_s, bool at_reset)>;
  // reset_weights: the controller's weights and observer reset now (Command kResetWeights).
  // on_item: after a widget worth locating (the lab's widget map).
  GainOfferPopup(SetGainFn set_gain, std::function<void()> reset_weights,
                 std::function<void(const char*)> on_item)
      : set_gain_(std::move(set_gain)),
        reset_weights_(std::move(reset_weights)),
        on_item_(std::move(on_item)) {}

  // Gains by name: at once, ramped over ramp_s, or held for the next reset (which then resets
  // the weights too, when asked); returns the note that says which ("3 gains of rbf_ndo from
  // F.json, ramped over 0.2 s").
  std::string Post(const Gains& gains, bool at_reset, double ramp_s, bool reset_weights,
                   const std::string& what);
  // The gains wait for the user's pick: `what` names them ("3 gains of rbf_ndo from F.json"),
  // `file` is the gain-set file they come from (empty: none), `controller` whose they are.
  void Offer(std::string what, Gains gains, const std::string& file, const std::string& controller);
  // What a pick posted: the note, and the file and controller the offer came with.
  struct Applied {
    std::string note, file, controller;
  };
  // Draws the popup while an offer waits (in the middle of the window: it covers, never moves,
  // the panel's widgets); true when the user's pick posted its gains this frame (cancel: false).
  bool Draw(Applied* applied);
  // The ramp's slider ("apply now": its simulated time), one row with Load gains.
  void DrawRamp();
  double ramp_s() const { return ramp_s_; }
  // Right after a real gain's slider (`before`: its value before the frame; `changed`: the
  // slider moved it to `value`): while a run is under way (`running`), a drag or a typed value
  // past 2x (or under 1/2) of the value at its start is not sent as it goes: on the release it
  // is offered. Returns whether to send the change now.
  bool HoldJump(const std::string& name, double before, double value, bool changed, bool running);
  static bool IsJump(double from, double to);  // multiplied or divided by more than 2
  // The divergence watch warned in the live run: an offer opens with "reset the weights" ticked
  // (else as the user left it).
  void SetRunaway(bool runaway) { runaway_ = runaway; }
  bool resets_weights() const { return offer_.open && offer_.reset_weights; }  // as shown

 private:
  SetGainFn set_gain_;
  std::function<void()> reset_weights_;
  std::function<void(const char*)> on_item_;
  double ramp_s_ = 0.2;  // "apply now": the ramp's simulated time
  bool runaway_ = false;
  struct Waiting {
    bool open = false;
    std::string what;
    Gains gains;
    bool reset_weights = false;
    std::string file, controller;  // the gain-set file it comes from (empty: none), for whom
  } offer_;
  std::string jump_held_;  // the real gain whose drag went past 2x (posted on release, asked)
  double jump_from_ = 0.0;
};

}  // namespace armlab::ui
