// The closed-loop vector field: plant ∘ controller ∘ reference, with modes.
//
// One const object serves every integrator.  evaluate(t, x, mode) is a pure,
// smooth function of its arguments between events: discontinuities (time
// breakpoints, the thrust cut-off, input saturation) are carried by `Mode`
// and changed only at located events (docs/model.md §4).  evaluate_naive(t, x) is
// the paper's way (Algorithm 4): the mode is read off t and saturation is a
// clip inside the field; it exists to measure what that costs.
#pragma once

#include "control/controller.hpp"
#include "control/controllers.hpp"
#include "control/law.hpp"
#include "control/mixer.hpp"
#include "model/scenario.hpp"
#include "model/state.hpp"
#include "reference/profile.hpp"

#include <Eigen/LU>

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace quadbench {

// controller.rate (docs/model.md §16): what the law computed at its last
// sample t_k, held until t_{k+1} (zero-order hold).  The field applies
// `thrust` and `torque` (without rotors) or `rotor_thrust` (with
// [vehicle.rotors]) and nothing else of the law; the rest is what the
// output columns show between samples (the law's view at t_k).
struct HeldControl {
  bool active = false;  // false: continuous control (no controller.rate)
  double thrust = 0.0;  // f applied: the law's, cut off or saturated at t_k
  std::array<double, 3> torque{0.0, 0.0, 0.0};  // M applied (saturated at t_k)
  // [vehicle.rotors] (docs/model.md §16): the rotor commands held, the
  // thrusts T the whole mixer (Mixer::mix) chose at t_k for the law's
  // request, and T_d = B⁻¹[f; M] of that request (the rotor_cmd columns).
  // With τ = 0 the rotors apply T as held (the plant gets B·T); with motor
  // lag their speeds relax to ω_cmd = √(T/k_f) (docs/model.md §15).  The only
  // place the field reads the held rotor commands is evaluate_held.
  bool rotors = false;
  std::array<double, 4> rotor_thrust{0.0, 0.0, 0.0, 0.0};
  std::array<double, 4> rotor_command{0.0, 0.0, 0.0, 0.0};
  bool thrust_cut = false;
  double raw_thrust = 0.0;  // the raw commands at t_k (ControlOutput::thrust, torque)
  std::array<double, 3> raw_torque{0.0, 0.0, 0.0};
  double force_norm = 0.0, heading_margin = 1.0;
  std::array<double, 3> xd{0.0, 0.0, 0.0}, vd{0.0, 0.0, 0.0}, wd{0.0, 0.0, 0.0};
  std::array<double, 4> qd{1.0, 0.0, 0.0, 0.0}, qe{1.0, 0.0, 0.0, 0.0};  // (w, x, y, z)
  double sign = 1.0;
  unsigned conditions = 0;
  bool operator==(const HeldControl&) const = default;
};

struct Mode {
  int segment = 0;            // breakpoints passed (Schedule)
  int thrust_saturation = 0;  // −1: f = f_min, +1: f = f_max, 0: f = raw command
  std::array<int, 3> torque_saturation{0, 0, 0};  // per axis, same coding
  bool thrust_fallback = false;  // |A| small: thrust axis held (ThrustMode)
  // controller.heading_singularity = "hold": between the heading_singular
  // and heading_release events Rd is built from `held_heading`, Lee's b1d
  // at the first of them (ThrustMode::held_heading).
  bool heading_hold = false;
  std::array<double, 3> held_heading{0.0, 0.0, 0.0};
  // After heading_release: Rd turns back to Lee's about b3d from
  // return_start for controller.heading_return_seconds, starting at the
  // angle return_angle (held b1d relative to Lee's, about b3d) — until the
  // heading_returned event (ThrustMode::heading_return).
  bool heading_return = false;
  double return_start = 0.0;
  double return_angle = 0.0;
  QuaternionSign sign;           // QOATC's memory h and lift (docs/model.md §10)
  HeldControl held;              // controller.rate: the output held since the last sample
  // [vehicle.rotors]: the mixer's piece (docs/model.md §15), switched by the
  // located rotor_saturation events; unused without rotors.  With
  // controller.rate, the piece the mixer took at the last sample (the
  // decision held with its thrusts, docs/model.md §16).
  MixerPiece rotors;
  bool operator==(const Mode&) const = default;
};

// One evaluation of the closed loop.
struct Evaluation {
  Tangent tangent;
  double thrust = 0.0;         // applied f (after cut-off and saturation)
  Vec3 torque = Vec3::Zero();  // applied M
  bool thrust_cut = false;
  // False for a stage evaluation (ClosedLoop::evaluate with with_outputs
  // false): the ControlOutput members only output columns read are at their
  // defaults until ClosedLoop::complete_outputs fills them in.
  bool has_outputs = true;
  ControlOutput control;       // raw commands and errors
  // [vehicle.rotors] (docs/model.md §15): T_d = B⁻¹[f; M] of the law's
  // request, the thrusts T of the mode's mixer piece (what the motors are
  // commanded, ω_cmd = √(T/k_f)) and the thrusts applied (thrust, torque =
  // B·applied): the mixer's T at τ = 0, k_f ω² of the rotor-speed states
  // with motor lag (τ > 0).  The three are set where `rotors` is, and are
  // not initialised otherwise (read nowhere then): an evaluation without
  // rotors, the hot path of every other scenario, does not zero-fill them.
  // `{}` is Eigen's default constructor, which leaves the entries unset.
  bool rotors = false;
  bool motors = false;  // rotors with motor lag: the state's rotor speeds are the applied ones' source
  Vec4 rotor_command{};
  Vec4 rotor_mixed{};
  Vec4 rotor_thrust{};
};

// A state event: a signed, O(1), smooth root function g(t, x) (tests/RELIABILITY.md
// "Traps": root finding), located by every integrator.
// The name of the hysteresis jump in summaries (docs/model.md §10), wherever it is taken.
inline constexpr const char* kHysteresisJumpName = "hysteresis_jump";
// The time event of a controller sample (docs/model.md §16).
inline constexpr const char* kControlSampleName = "control_sample";
// The state event of a mixer piece's margin (docs/model.md §15); with
// controller.rate, the record of a sample that changed the piece (§16).
inline constexpr const char* kRotorSaturationName = "rotor_saturation";

struct StateEventInfo {
  enum class Kind {
    thrust_min, thrust_max, torque_upper, torque_lower, thrust_singular, heading_singular,
    heading_release, heading_returned,
    hysteresis_jump,  // h·qe.w + δ, falling: h jumps to sgn(qe.w) (docs/model.md §10)
    lift_chart,       // ⟨qe, lift⟩ − ½, falling: the lift is re-anchored (no change in the field)
    // Margin `axis` of the mode's mixer piece (Mixer::margins), falling:
    // the piece changes (docs/model.md §15).
    rotor_saturation,
  };
  StateEventInfo(Kind k, int a, std::string n, bool t = false, std::string w = {})
      : kind(k), axis(a), name(std::move(n)), terminal(t), why(std::move(w)) {}
  Kind kind;
  int axis = 0;  // torque events
  std::string name;
  // A terminal event ends the run where it fires (status failed, `why` in
  // the reason): controller.heading_singularity = "fail".
  bool terminal = false;
  std::string why;
  // True when the mode switch the event causes moves its own function away
  // from zero (the jump: h·η + δ → 2δ; the chart: ⟨qe, lift⟩ − ½ → ½), so
  // the driver re-reads its side after the restart instead of keeping the
  // side it crossed to (right for functions continuous across the switch).
  bool resets_own_function() const { return kind == Kind::hysteresis_jump || kind == Kind::lift_chart; }
  // True for a margin of the mode (rotor_saturation): each mode's margins
  // are ≥ 0 where it holds, so the driver watches every such function for a
  // fall below zero after each restart (side +1), even where a new mode's
  // margin starts at zero to round-off on its own boundary.
  bool is_mode_margin() const { return kind == Kind::rotor_saturation; }
};

// The closed loop is the law's ReferenceSource (control/law.hpp): the law
// reads the references from its compiled profiles.
class ClosedLoop final : public ReferenceSource {
 public:
  // The law of controller.type, from the registry (control/registry.hpp).
  explicit ClosedLoop(const Scenario& scenario);
  // With a law of your own (control/controller.hpp) in place of the
  // scenario's controller.type; null: the registry's law.  It owns no
  // events and no Lyapunov functions (register a ControlLawInfo for
  // those).  Shared, because a ClosedLoop may be copied (and is read from
  // several threads in sweeps).
  ClosedLoop(const Scenario& scenario, std::shared_ptr<const Controller> controller);
  ClosedLoop(const ClosedLoop&) = default;
  ClosedLoop& operator=(const ClosedLoop&) = default;
  ~ClosedLoop() = default;
  const Controller* custom_controller() const { return custom_.get(); }
  // The law in control and what it declares (its registry entry, or for a
  // custom Controller an entry that owns nothing).
  const ControlLawInfo& law_info() const { return law_info_; }

  const Scenario& scenario() const { return scenario_; }
  // J⁻¹ of the plant, computed once (the field's Ω̇ = J⁻¹(M − Ω × JΩ)).
  const Mat3& inertia_inverse() const { return inertia_inverse_; }
  // J⁻¹b by J's LU factorisation (computed once), for solves that must not
  // round through J⁻¹ (lgvi's Ω = J⁻¹Π, integrators/lgvi.hpp).  For a
  // diagonal J (principal axes, as in every scenario shipped) that solve is
  // b_i / J_ii — the same bits (L = I, U = J) — as three independent
  // divisions rather than back substitution's chain of dependent ones, which
  // sits between an lgvi step's start and its first field evaluation.
  Vec3 inertia_solve(const Vec3& b) const {
    return inertia_diagonal_ ? Vec3(b.cwiseQuotient(scenario_.vehicle.inertia.diagonal())) : Vec3(inertia_lu_.solve(b));
  }
  const Schedule& schedule() const { return schedule_; }
  State initial_state() const;
  // [vehicle.rotors]: the mixer (null without rotors).
  const Mixer* mixer() const { return mixer_ ? &*mixer_ : nullptr; }
  // Motor lag (vehicle.rotors.time_constant τ > 0, docs/model.md §15): the
  // state carries the four rotor speeds, State::rotor_speed, with
  // ω̇_i = (ω_cmd,i − ω_i)/τ.  Flat methods then integrate the 22 numbers of
  // pack<22> (ω in entries 18..21), the adaptive methods' error norms include
  // them; without motors (no rotors, or τ = 0) there are 18 and the rotor
  // speeds stay zero.
  bool has_motors() const { return motor_time_constant_ > 0.0; }
  // τ (s); 0 without motor states.
  double motor_time_constant() const { return motor_time_constant_; }
  // The flat packing's size: kMotorStateSize with motors, kStateSize otherwise.
  int state_size() const { return has_motors() ? kMotorStateSize : kStateSize; }
  // ω_cmd,i = √(T_i / k_f) of an evaluation's mixer thrusts (rotors only).
  Vec4 rotor_speed_command(const Evaluation& e) const { return mixer_->speed_command(e.rotor_mixed); }
  // The law's request [f; M] in an evaluation (f = 0 in the cut-off),
  // which the mixer turns into rotor thrusts.
  static Vec4 rotor_request(const Evaluation& e) {
    return Vec4(e.thrust_cut ? 0.0 : e.control.thrust, e.control.torque.x(), e.control.torque.y(),
                e.control.torque.z());
  }
  // The same of the request a sample holds (controller.rate): what
  // rotor_request reads off the field between samples (evaluate_held).
  static Vec4 rotor_request(const HeldControl& h) {
    return Vec4(h.thrust_cut ? 0.0 : h.raw_thrust, h.raw_torque[0], h.raw_torque[1], h.raw_torque[2]);
  }

  // With `with_outputs` false (a stage evaluation: FieldContext::operator())
  // the controller skips what only output columns read (control_gtc…); the
  // tangent, thrust, torque and conditions are the same numbers.
  // With controller.rate the field applies the mode's held output
  // (HeldControl) and the law is not evaluated (docs/model.md §16).
  Evaluation evaluate(double t, const State& x, const Mode& mode, bool with_outputs = true) const {
    return sampled() ? evaluate_held(t, x, mode) : evaluate_law(t, x, mode, with_outputs);
  }
  Evaluation evaluate_naive(double t, const State& x) const;
  // A stage evaluation at (t, x, mode) made whole: the output columns it
  // skipped, computed by the functions the whole evaluation uses, so `e` is
  // then evaluate(t, x, mode) bit for bit (no-op when it already is).  Not a
  // field evaluation (no tangent is computed): a step's end evaluation is a
  // stage evaluation, completed only where a row with derived columns is
  // written there (sim/driver.cpp).
  void complete_outputs(double t, const State& x, const Mode& mode, Evaluation& e) const;

  // Breakpoints after t0 are the time events; names say what happens there.
  const std::string& time_event_name(int breakpoint_index) const {
    return breakpoint_names_[breakpoint_index];
  }

  // controller.rate (docs/model.md §16): sampled-data control.  Every
  // sample after the start is a breakpoint (a time event, `control_sample`);
  // one that is nothing else is "quiet": neither a row of its own nor an
  // entry in the event list (RunResult::control_samples counts them).
  bool sampled() const { return scenario_.controller.rate.has_value(); }
  bool is_control_sample(int breakpoint_index) const {
    return !control_sample_.empty() && control_sample_[static_cast<std::size_t>(breakpoint_index)] != 0;
  }
  bool is_quiet_sample(int breakpoint_index) const {
    return is_control_sample(breakpoint_index) && breakpoint_names_[static_cast<std::size_t>(breakpoint_index)] ==
                                                      kControlSampleName;
  }
  // With controller.heading_singularity = "fail": the event that ends the
  // run when the law, at the sample `mode` holds, was inside the heading
  // margin (the sampled form of the terminal state event heading_singular);
  // null otherwise.
  const StateEventInfo* sampled_terminal(const Mode& mode) const;

  const std::vector<StateEventInfo>& state_events() const { return state_events_; }
  int num_state_events() const { return static_cast<int>(state_events_.size()); }
  // g[i] for every state event; g changes sign where the event fires.
  // Thrust events (|A|, f against its limits) need only the position loop's
  // desired force, computed without the attitude law; torque events need the
  // whole field.  `field_evals`, when given, counts the field evaluations
  // this made (0 or 1), so that drivers report every evaluation.
  void state_event_functions(double t, const State& x, const Mode& mode, double* g,
                             long* field_evals = nullptr) const;
  // The same from an evaluation the caller already has at (t, x, mode).
  void state_event_functions(double t, const Evaluation& e, const Mode& mode, double* g) const;
  // The heading part of ThrustMode in `mode` at t (hold's held axis and
  // return turn): what evaluate() hands the controller.
  void heading_mode(double t, const Mode& mode, ThrustMode& applied) const;
  // True when some event function needs the whole field (torque limits).
  bool events_need_field() const { return events_need_field_; }

  // Mode at the start: breakpoints at or before t0 passed, saturation read
  // from the raw commands.  `field_evals` as above (torque limits only).
  Mode initial_mode(double t0, const State& x, long* field_evals = nullptr) const;
  // After the breakpoint at t: next segment, then saturation re-read (a
  // step in the reference can jump a command straight past its limit).
  Mode after_time_event(double t, const State& x, const Mode& mode, long* field_evals = nullptr) const;
  // After state events: `fired[i]` is the crossing direction of event i
  // (+1 rising, −1 falling, 0 not fired), as CVodeGetRootInfo reports it.
  Mode after_state_events(double t, const State& x, const Mode& mode, const int* fired,
                          long* field_evals = nullptr) const;

  // The sign rule's error quaternion (lifted in `mode`) and sign at (t, x),
  // as the attitude law computes it.  The geometric hybrid's qd comes from
  // its position loop: that costs one field evaluation (counted).
  SignedError sign_error(double t, const State& x, const Mode& mode, long* field_evals) const;
  // What the controller measures ([sensor]: R rotated by the noise of the
  // segment's sample; otherwise x itself).
  const State& sensed(const State& x, int segment, State& buffer) const;
  bool has_sensor() const { return !sensor_noise_.empty(); }

  // True when the hysteresis_jump event is among `fired`.
  bool hysteresis_jump_fired(const int* fired) const;

  // The references and windows at (t, segment), for analyses that need the
  // same targets the controller saw (the Lyapunov functions).
  PositionTarget position_target(double t, int segment) const;
  AttitudeTarget attitude_target(double t, int segment, bool need_matrix = true) const;
  // ReferenceSource: the same, for the law.
  PositionTarget position(double t, int segment) const override { return position_target(t, segment); }
  AttitudeTarget attitude(double t, int segment, bool need_matrix = true) const override {
    return attitude_target(t, segment, need_matrix);
  }
  bool thrust_cut(int segment) const;
  bool override_active(int segment) const;

 private:
  // The law at (t, x) in `mode`, with the mode's cut-off and saturation:
  // the field of continuous control, and what a sample holds.
  Evaluation evaluate_law(double t, const State& x, const Mode& mode, bool with_outputs) const;
  // The field of sampled control: the held output applied.
  Evaluation evaluate_held(double t, const State& x, const Mode& mode) const;
  // A control sample at (t, x): the law evaluated in `mode`, whose decisions
  // are already taken, its output stored in mode.held (counted).
  void take_control_sample(double t, const State& x, Mode& mode, long* field_evals) const;
  ControlOutput control(double t, const State& x, int segment, bool attitude_override,
                        const ThrustMode& applied, const QuaternionSign& sign, bool with_outputs) const;
  // The attitude law's qd at (t, sensed x) (SignedError needs it).
  Eigen::Quaterniond law_target(double t, const State& sensed_x, const Mode& mode, long* field_evals) const;
  void sign_event_values(const Eigen::Quaterniond& qe, double s, double alignment, double* g) const;
  bool uses_sign_rule() const;
  bool window_active(int segment, int start_index, int end_index) const;
  Evaluation assemble(double t, const State& x, double thrust, const Vec3& torque, bool cut,
                      const ControlOutput& control) const;
  // Fills the inputs and the tangent of `e`, whose control part is set.
  void complete(double t, const State& x, double thrust, const Vec3& torque, bool cut, Evaluation& e) const;
  // docs/model.md §17: the air's velocity w(t) and the drag −R D Rᵀ (v − w)/m
  // (only with vehicle.drag).
  Vec3 wind(double t) const;
  Vec3 drag_acceleration(double t, const State& x) const;
  Mode classify(double t, const State& x, Mode mode, long* field_evals) const;
  Mode classify_limits(double t, const State& x, Mode mode, long* field_evals) const;
  // Applies the mixer to e's request and completes e (rotors): the mode's
  // piece in continuous control (docs/model.md §15); under controller.rate,
  // where this runs only at a sample, the whole mixer (§16).
  void apply_rotors(double t, const State& x, const Mode& mode, bool cut, Evaluation& e) const;
  // From e.rotor_mixed: the applied thrusts (the mixer's at τ = 0, k_f ω²
  // with motor lag), the tangent and, with motors, ω̇.
  void apply_rotor_thrusts(double t, const State& x, bool cut, Evaluation& e) const;
  // After a time event (the target or the sensed attitude may jump): the
  // lift re-anchored when ⟨qe, lift⟩ ≤ ½ and, past the jump set, the jump
  // taken there (docs/model.md §10's h⁺ = sgn(qe.w)).
  void update_sign(double t, const State& x, Mode& mode, long* field_evals) const;
  bool sign_uses_lift() const;
  // The law's raw thrust command and |A| without its attitude law (the
  // whole law where it has no thrust command): what the thrust events read.
  ThrustCommand thrust_command(double t, const State& x, const Mode& mode) const;
  void thrust_event_values(double t, const ThrustCommand& c, const Mode& mode, double* g) const;
  // hold: enter at (t, x), holding the b1 column of the Rd in use; leave,
  // starting the return turn.
  void enter_heading_hold(double t, const ThrustCommand& c, const State& x, Mode& mode) const;
  void leave_heading_hold(double t, const ThrustCommand& c, Mode& mode) const;
  // The return turn's φ, φ̇, φ̈ at t (quintic smoothstep from return_angle to 0).
  std::array<double, 3> return_twist(double t, const Mode& mode) const;
  bool uses_geometric_thrust_axis() const;
  double singular_force() const;  // |A| threshold (N)

  Scenario scenario_;
  Schedule schedule_;
  std::array<CompiledProfile, 3> position_;
  CompiledProfile heading_;
  std::array<CompiledProfile, 3> attitude_;  // roll, pitch, yaw
  int cutoff_start_ = -1, cutoff_end_ = -1;
  int override_start_ = -1, override_end_ = -1;
  Mat3 inertia_inverse_ = Mat3::Identity();
  Eigen::PartialPivLU<Mat3> inertia_lu_;
  bool inertia_diagonal_ = false;
  Vehicle controller_vehicle_;  // what the controller believes (docs/model.md §14 (c))
  std::vector<StateEventInfo> state_events_;
  bool events_need_field_ = false;
  std::optional<Mixer> mixer_;  // [vehicle.rotors]
  double motor_time_constant_ = 0.0;  // τ > 0: motor states (has_motors)
  std::vector<std::string> breakpoint_names_;
  // controller.rate: 1 at the breakpoints that are control samples.
  std::vector<char> control_sample_;
  std::vector<StateEventInfo> sampled_terminal_;  // heading "fail" at a sample (0 or 1 entry)
  // [sensor]: the measurement rotation in effect in each segment (empty
  // without a sensor), drawn once here so the field only reads it.
  std::vector<Mat3> sensor_noise_;
  // [environment]'s gust per world axis with ω = 2π f computed once.
  struct GustWave {
    double amplitude, omega, phase;
  };
  std::array<std::vector<GustWave>, 3> gust_;
  std::shared_ptr<const Controller> custom_;  // null: the registry's law of controller.type
  std::shared_ptr<const ControlLaw> law_;
  ControlLawInfo law_info_;
};

}  // namespace quadbench
