// The scenario schema table (see schema.hpp).  The order of the entries is
// the order of SCHEMA.md and of every "allowed here" list the loader prints.
#include "scenario/schema.hpp"

#include "control/registry.hpp"
#include "io/format.hpp"
#include "model/experiment.hpp"
#include "scenario/experiment_toml.hpp"

#include <algorithm>
#include <deque>
#include <iterator>
#include <stdexcept>
#include <string>

namespace quadbench::schema {

namespace {

template <auto... Ms>
Access<Scenario> in() {
  return member<Scenario, Ms...>();
}
template <auto M>
Access<ProfileTerm> in_term() {
  return member<ProfileTerm, M>();
}

using S = Scenario;
using C = ControllerParams;
using Sim = SimulationSettings;

constexpr Range kPositive{.min = {.value = 0.0, .open = true}};
constexpr Range kNonNegative{.min = {.value = 0.0}};
constexpr Range kOpenUnit{.min = {.value = 0.0, .open = true}, .max = {.value = 1.0, .open = true}};
constexpr Range kUpToTFinal{.min = {.value = 0.0, .open = true}, .max = {.value = {}, .open = false, .ref = "t_final"}, .separate = true};

// SCHEMA.md's text of a default list of numbers, kept as long as the
// tables that point to it (for the lists whose one spelling is in code).
std::string_view list_text(const std::vector<double>& values) {
  static std::deque<std::string> kept;
  std::string text = "`[";
  for (std::size_t i = 0; i < values.size(); ++i) text += (i ? ", " : "") + format_number(values[i]);
  return kept.emplace_back(text + "]`");
}

// controller.type's choices when a file is read: every registered law.
std::vector<std::string> controller_names() {
  std::vector<std::string> names;
  for (const ControlLawInfo& law : controller_registry()) names.push_back(law.name);
  return names;
}

std::vector<Key> make_table() {
  // clang-format off
  return {
  // ------------------------------------------------------------ [scenario]
  {.name = "scenario", .type = Type::table, .need = Need::required, .doc = "what the experiment is"},
  {.name = "scenario.name", .type = Type::string, .need = Need::required,
   .doc = "the canonical files use the file's stem", .non_empty = true, .store = in<&S::name>()},
  {.name = "scenario.description", .type = Type::string, .need = Need::required,
   .doc = "cite the paper section/algorithm/figures reproduced; say what the paper left open and what was chosen",
   .store = in<&S::description>()},
  {.name = "scenario.model", .type = Type::choice, .need = Need::required, .choices = {"full", "attitude"},
   .doc = "`\"full\"`: state `(p, v, R, Ω)`; `\"attitude\"`: `(R, Ω)` only (docs/model.md §3.2)",
   .store = in<&S::model>()},

  {.name = "vehicle_file", .type = Type::string,
   .doc = "a file of one `[vehicle]` table (e.g. `\"vehicles/hummingbird.toml\"`), relative to this file: its keys "
          "fill this file's `[vehicle]` where it has none (this file's keys win, `[vehicle.rotors]` key by key)",
   .non_empty = true, .store = in<&S::vehicle_file>()},

  // ------------------------------------------------------------- [vehicle]
  {.name = "vehicle", .type = Type::table, .need = Need::required, .doc = "the plant"},
  {.name = "vehicle.mass", .type = Type::number, .need = Need::required, .range = kPositive, .unit = "kg",
   .doc = "vehicle mass", .store = in<&S::vehicle, &Vehicle::mass>()},
  {.name = "vehicle.gravity", .type = Type::number, .need = Need::required, .range = kNonNegative, .unit = "m/s²",
   .doc = "gravitational acceleration, acts along `-e3`", .store = in<&S::vehicle, &Vehicle::gravity>()},
  {.name = "vehicle.inertia", .type = Type::inertia, .need = Need::required, .unit = "kg·m²",
   .doc = "body frame. Diagonal form: each `> 0`. Full form: symmetric to `1e-12` relative to the largest "
          "entry, and positive definite"},
  {.name = "vehicle.saturation", .type = Type::table,
   .doc = "actuator limits, allowed for any model; each key optional, an absent key means \"no limit\""},
  {.name = "vehicle.saturation.thrust_min", .type = Type::number, .unit = "N",
   .doc = "any finite value (`0.0`: a propeller cannot pull)",
   .store = in<&S::vehicle, &Vehicle::saturation, &Saturation::thrust_min>()},
  {.name = "vehicle.saturation.thrust_max", .type = Type::number, .range = {.min = {.value = {}, .open = true, .ref = "thrust_min"}},
   .unit = "N", .doc = "checked against `thrust_min` when both are given",
   .store = in<&S::vehicle, &Vehicle::saturation, &Saturation::thrust_max>()},
  {.name = "vehicle.saturation.torque_max", .type = Type::vec3, .range = kPositive, .unit = "N·m",
   .doc = "per-axis limit \\|M_i\\| <= torque_max_i",
   .store = in<&S::vehicle, &Vehicle::saturation, &Saturation::torque_max>()},
  // Rotor drag and the air it acts against (docs/model.md §17).
  {.name = "vehicle.drag", .type = Type::vec3, .range = kNonNegative, .unit = "kg/s",
   .doc = "`[d_x, d_y, d_z]`: linear rotor drag `D = diag(d)` in the body frame, adding `−R D Rᵀ (v − w)` to "
          "`m v̇` (`w`: `[environment]`'s wind); the controllers do not compensate it (docs/model.md §17). Full "
          "model only",
   .default_text = "absent: no drag", .store = in<&S::vehicle, &Vehicle::drag>()},

  {.name = "vehicle.rotors", .type = Type::table,
   .doc = "the rotor-level vehicle (docs/model.md §15): the law's `(f, M)` goes through a mixer to four rotors, "
          "whose limits are then the plant's (refused together with `[vehicle.saturation]`; `scenario.model = "
          "\"full\"` only)"},
  {.name = "vehicle.rotors.configuration", .type = Type::choice, .choices = {"x", "plus"},
   .doc = "body x forward, y left: `\"x\"` rotor i at `ℓ/√2·(1,1), (1,−1), (−1,−1), (−1,1)`; `\"plus\"` at "
          "`ℓ·(1,0), (0,−1), (−1,0), (0,1)`",
   .store = in<&S::vehicle, &Vehicle::rotors, &RotorSpec::configuration>()},
  {.name = "vehicle.rotors.arm_length", .type = Type::number, .need = Need::required, .range = kPositive, .unit = "m",
   .doc = "ℓ, hub to rotor", .store = in<&S::vehicle, &Vehicle::rotors, &RotorSpec::arm_length>()},
  {.name = "vehicle.rotors.spin", .type = Type::array,
   .doc = "4 integers, each `1` or `-1`: `s_i = 1` puts rotor i's reaction torque `+c·T_i` on body `+z`, "
          "`c = k_m/k_f`; the mixer needs an invertible allocation (two of each)",
   .default_text = "`[1, -1, 1, -1]`", .shown_type = "array of 4 integers"},
  {.name = "vehicle.rotors.thrust_coefficient", .type = Type::number, .need = Need::required, .range = kPositive,
   .unit = "N/(rad/s)²", .doc = "k_f: `T_i = k_f ω_i²`",
   .store = in<&S::vehicle, &Vehicle::rotors, &RotorSpec::thrust_coefficient>()},
  {.name = "vehicle.rotors.torque_coefficient", .type = Type::number, .need = Need::required, .range = kPositive,
   .unit = "N·m/(rad/s)²", .doc = "k_m: reaction torque `k_m ω_i²`",
   .store = in<&S::vehicle, &Vehicle::rotors, &RotorSpec::torque_coefficient>()},
  {.name = "vehicle.rotors.speed_min", .type = Type::number, .range = kNonNegative, .unit = "rad/s",
   .doc = "ω_min: `T_min = k_f ω_min²`", .default_text = "`0.0`",
   .store = in<&S::vehicle, &Vehicle::rotors, &RotorSpec::speed_min>()},
  {.name = "vehicle.rotors.speed_max", .type = Type::number, .need = Need::required,
   .range = {.min = {.value = {}, .open = true, .ref = "speed_min"}}, .unit = "rad/s",
   .doc = "ω_max: `T_max = k_f ω_max²`; must exceed `speed_min`",
   .store = in<&S::vehicle, &Vehicle::rotors, &RotorSpec::speed_max>()},
  {.name = "vehicle.rotors.time_constant", .type = Type::number, .range = kNonNegative, .unit = "s",
   .doc = "τ, the motors' first-order lag: `0` the rotor speeds follow their commands at once; `> 0` the state "
          "gains the four rotor speeds, `ω̇_i = (ω_cmd,i − ω_i)/τ`, and the rotors deliver `k_f ω_i²` "
          "(docs/model.md §15). A small τ makes the closed loop stiff (eigenvalue ≈ `−1/τ`)",
   .default_text = "`0.0`", .store = in<&S::vehicle, &Vehicle::rotors, &RotorSpec::time_constant>()},
  {.name = "vehicle.rotors.mixer", .type = Type::choice, .choices = {"clip", "prioritized"},
   .doc = "`\"clip\"`: each rotor of `B⁻¹[f; M]` clamped; `\"prioritized\"`: roll and pitch first, then "
          "collective, then yaw (Faessler, Falanga & Scaramuzza 2017). Every change of the mixer's piece is the "
          "located event `rotor_saturation`",
   .store = in<&S::vehicle, &Vehicle::rotors, &RotorSpec::mixer>()},

  // ---------------------------------------------------------- [controller]
  {.name = "controller", .type = Type::table, .need = Need::required, .doc = "the control law and its gains"},
  {.name = "controller.type", .type = Type::choice, .need = Need::required,
   .doc = "the control law (docs/model.md §3.1–§3.4, docs/controllers.md); decides which other keys exist",
   .selects = true, .live_choices = controller_names, .store = in<&S::controller, &C::type>()},
  {.name = "controller.kx", .type = Type::vec3, .need = Need::required, .range = kPositive,
   .law_specific = true, .unit = "N/m",
   .doc = "diagonal position gains, per world axis", .store = in<&S::controller, &C::kx>()},
  {.name = "controller.kv", .type = Type::vec3, .need = Need::required, .range = kPositive,
   .law_specific = true, .unit = "N·s/m",
   .doc = "diagonal velocity gains, per world axis", .store = in<&S::controller, &C::kv>()},
  {.name = "controller.kR", .type = Type::number, .need = Need::required, .range = kPositive, .law_specific = true,
   .unit = "N·m", .doc = "geometric attitude gain (GTC)", .store = in<&S::controller, &C::kR>()},
  {.name = "controller.kq", .type = Type::number, .need = Need::required, .range = kPositive,
   .law_specific = true, .unit = "N·m",
   .doc = "quaternion attitude gain", .store = in<&S::controller, &C::kq>()},
  {.name = "controller.kOmega", .type = Type::number, .need = Need::required, .range = kPositive,
   .unit = "N·m·s", .doc = "angular-velocity gain", .store = in<&S::controller, &C::kOmega>()},
  {.name = "controller.feedforward", .type = Type::choice, .need = Need::required, .choices = {"exact", "none"},
   .law_specific = true,
   .doc = "`\"exact\"` (Ωd, Ω̇d computed exactly, docs/model.md §3.1) or `\"none\"` (Eq. 19 as printed)",
   .store = in<&S::controller, &C::feedforward>()},
  {.name = "controller.sign_mode", .type = Type::choice, .need = Need::conditional,
   .when = "yes, or its old spelling `sign_fix`", .choices = {"none", "memoryless", "hysteresis"},
   .law_specific = true,
   .doc = "QOATC's sign `s` in `M = −kq s qe.xyz − …` (docs/model.md §3.2, §10): `\"memoryless\"` `s = sign(qe.w)` (the "
          "paper's sign fix, discontinuous at a 180° error), `\"none\"` `s = 1` (unwinds), `\"hysteresis\"` `s = h`, "
          "a memory in the mode that jumps to `sgn(qe.w)` when `h·qe.w ≤ −δ` (Mayhew, Sanfelice & Teel 2011; the "
          "located state event `hysteresis_jump`)",
   .store = in<&S::controller, &C::sign_mode>()},
  {.name = "controller.hysteresis", .type = Type::number, .need = Need::conditional,
   .when = "with `sign_mode = \"hysteresis\"`", .range = {.min = {.value = 0.0, .open = true},
   .max = {.value = 1.0, .open = true}, .symbol = "delta"},
   .law_specific = true, .unit = "1",
   .doc = "the width δ; allowed (checked, unused) with the other rules, so one file serves all three through "
          "`--set controller.sign_mode=…`",
   .store = in<&S::controller, &C::hysteresis>()},
  {.name = "controller.sign_fix", .type = Type::boolean, .need = Need::conditional, .when = "instead of `sign_mode`",
   .law_specific = true,
   .doc = "the old spelling of `sign_mode`, still read: `true` = `\"memoryless\"`, `false` = `\"none\"`. Give one of "
          "the two; a `--set` of either spelling replaces the other in the file (so `--set "
          "controller.sign_fix=false` works on a file that says `sign_mode`); both in the file, or both from "
          "`--set`, is refused. Every shipped file says `sign_mode`"},
  {.name = "controller.gyro_compensation", .type = Type::boolean, .need = Need::required,
   .law_specific = true,
   .doc = "add `Ω × JΩ` to the torque", .store = in<&S::controller, &C::gyro_compensation>()},
  {.name = "controller.c1", .type = Type::number, .range = kPositive, .unit = "kg/s",
   .doc = "cross term of the Lyapunov function (docs/model.md §8); absent → the Lyapunov module chooses",
   .store = in<&S::controller, &C::c1>()},
  {.name = "controller.c2", .type = Type::number, .range = kPositive, .unit = "N·m·s",
   .doc = "cross term of the Lyapunov function (docs/model.md §8); absent → the Lyapunov module chooses",
   .store = in<&S::controller, &C::c2>()},
  {.name = "controller.attitude_override", .type = Type::window, .law_specific = true, .unit = "s",
   .doc = "while `start < t < end` the attitude reference of `[reference.attitude]` replaces the attitude the "
          "controller computes (Algorithm 1's flip phase)"},
  {.name = "controller.nominal", .type = Type::table,
   .doc = "the model the controller uses (docs/model.md §14 (c)); each key optional, an absent key means \"the vehicle's "
          "own value\""},
  {.name = "controller.nominal.mass", .type = Type::number, .range = kPositive, .unit = "kg",
   .doc = "replaces `vehicle.mass` in the control law (m·g, m·ẍd)",
   .store = in<&S::controller, &C::nominal_mass>()},
  {.name = "controller.nominal.inertia", .type = Type::inertia, .unit = "kg·m²",
   .doc = "as `vehicle.inertia`; replaces it in the control law (gyroscopic and feed-forward terms)"},
  {.name = "controller.heading_singularity", .type = Type::choice, .choices = {"fail", "hold"},
   .law_specific = true,
   .doc = "what happens at the heading singularity (below)",
   .store = in<&S::controller, &C::heading_singularity>()},
  {.name = "controller.heading_margin", .type = Type::number, .range = kOpenUnit,
   .law_specific = true, .unit = "1",
   .doc = "ε: the state event `heading_singular` fires when \\|b3d × b1c\\| falls to ε",
   .store = in<&S::controller, &C::heading_margin>()},
  {.name = "controller.heading_release_margin", .type = Type::number,
   .range = {.min = {.value = {}, .open = true, .ref = "heading_margin"}, .max = {.value = 1.0, .open = true}},
   .law_specific = true, .unit = "1",
   .doc = "under `\"hold\"`, the event `heading_release` returns to Lee's heading when \\|b3d × b1c\\| rises to it",
   .default_text = "5 × `heading_margin`", .store = in<&S::controller, &C::heading_release_margin>()},
  {.name = "controller.heading_return_seconds", .type = Type::number, .range = kPositive,
   .law_specific = true, .unit = "s",
   .doc = "under `\"hold\"`, how long Rd takes to turn back from the held heading to Lee's after `heading_release`",
   .store = in<&S::controller, &C::heading_return_seconds>()},
  // Sampled-data control (docs/model.md §16).
  {.name = "controller.rate", .type = Type::number, .range = kPositive, .unit = "Hz",
   .doc = "sampled-data control: the law runs at `t_k = k / rate` only (time events `control_sample`, the first at "
          "the start) and its output is held until `t_{k+1}` (zero-order hold); its decisions (saturation, thrust-axis "
          "fallback, heading hold, the sign rule's jump; with `[vehicle.rotors]` the mixer's branches and clamps, the "
          "four rotor thrusts being the output held) are taken at the samples, not located between them. At most "
          "`1e6` samples over `t_final`; needs `simulation.events = \"located\"`",
   .default_text = "absent: continuous control", .store = in<&S::controller, &C::rate>()},

  // ----------------------------------------------------------- [reference]
  {.name = "reference", .type = Type::table, .need = Need::required, .doc = "the desired signals"},
  {.name = "reference.position", .type = Type::table, .need = Need::conditional,
   .when = "when `scenario.model = \"full\"`; **refused** when `\"attitude\"`", .doc = "desired position"},
  {.name = "reference.position.x", .type = Type::profile, .need = Need::required, .unit = "m",
   .doc = "desired x (world frame)", .profile = [](S& s) -> ScalarProfile& { return s.position_reference.axis[0]; }},
  {.name = "reference.position.y", .type = Type::profile, .need = Need::required, .unit = "m",
   .doc = "desired y (world frame)", .profile = [](S& s) -> ScalarProfile& { return s.position_reference.axis[1]; }},
  {.name = "reference.position.z", .type = Type::profile, .need = Need::required, .unit = "m",
   .doc = "desired z (world frame)", .profile = [](S& s) -> ScalarProfile& { return s.position_reference.axis[2]; }},
  {.name = "reference.position.heading", .type = Type::profile, .need = Need::conditional,
   .when = "yes where it applies; **refused** for the others", .law_specific = true, .unit = "rad",
   .doc = "GTC's heading `ψd`", .profile = [](S& s) -> ScalarProfile& { return s.position_reference.yaw; }},
  {.name = "reference.attitude", .type = Type::table, .need = Need::conditional,
   .when = "for `qoatc` and `hybrid_paper`, and for `gtc`/`hybrid_geometric` when `controller.attitude_override` "
           "is present; **refused** otherwise",
   .doc = "Euler Z-Y-X angles, `Rd = Rz(yaw) Ry(pitch) Rx(roll)` (docs/model.md §1)"},
  {.name = "reference.attitude.roll", .type = Type::profile, .need = Need::required, .unit = "rad",
   .doc = "desired roll", .profile = [](S& s) -> ScalarProfile& { return s.attitude_reference.roll; }},
  {.name = "reference.attitude.pitch", .type = Type::profile, .need = Need::required, .unit = "rad",
   .doc = "desired pitch", .profile = [](S& s) -> ScalarProfile& { return s.attitude_reference.pitch; }},
  {.name = "reference.attitude.yaw", .type = Type::profile, .need = Need::required, .unit = "rad",
   .doc = "desired yaw", .profile = [](S& s) -> ScalarProfile& { return s.attitude_reference.yaw; }},

  // ------------------------------------------------------------ profiles
  {.name = "profile.offset", .type = Type::number, .unit = "as the signal", .doc = "the constant part",
   .default_text = "`0`"},
  {.name = "profile.terms", .type = Type::terms, .doc = "terms added to the offset", .default_text = "empty"},
  {.name = "term.kind", .type = Type::choice, .need = Need::required,
   .choices = {"step", "ramp", "smoothstep", "rate", "sine", "cosine"},
   .doc = "what the term adds (table below); decides which other keys exist", .selects = true,
   .term = in_term<&ProfileTerm::kind>()},
  {.name = "term.start", .type = Type::number, .need = Need::required, .range = kNonNegative,
   .kinds = kind_bit(ProfileTerm::Kind::step) | kind_bit(ProfileTerm::Kind::ramp) |
            kind_bit(ProfileTerm::Kind::smoothstep) | kind_bit(ProfileTerm::Kind::rate),
   .unit = "s", .doc = "when the term starts: a breakpoint, i.e. a time event (docs/model.md §4)",
   .term = in_term<&ProfileTerm::start>()},
  {.name = "term.end", .type = Type::number, .need = Need::required, .range = {.min = {.value = {}, .open = true, .ref = "start"}},
   .kinds = kind_bit(ProfileTerm::Kind::ramp) | kind_bit(ProfileTerm::Kind::smoothstep),
   .unit = "s", .doc = "when the term ends: a breakpoint", .term = in_term<&ProfileTerm::end>()},
  {.name = "term.amount", .type = Type::number, .need = Need::required,
   .kinds = kind_bit(ProfileTerm::Kind::step) | kind_bit(ProfileTerm::Kind::ramp) |
            kind_bit(ProfileTerm::Kind::smoothstep),
   .unit = "as the signal", .doc = "the total change", .term = in_term<&ProfileTerm::amount>()},
  {.name = "term.rate", .type = Type::number, .need = Need::required, .kinds = kind_bit(ProfileTerm::Kind::rate),
   .unit = "signal/s", .doc = "the slope after `start`", .term = in_term<&ProfileTerm::rate>()},
  {.name = "term.amplitude", .type = Type::number, .need = Need::required,
   .kinds = kind_bit(ProfileTerm::Kind::sine) | kind_bit(ProfileTerm::Kind::cosine),
   .unit = "as the signal", .doc = "the amplitude", .term = in_term<&ProfileTerm::amplitude>()},
  {.name = "term.omega", .type = Type::number, .need = Need::required,
   .kinds = kind_bit(ProfileTerm::Kind::sine) | kind_bit(ProfileTerm::Kind::cosine),
   .unit = "rad/s", .doc = "the angular frequency", .term = in_term<&ProfileTerm::omega>()},
  {.name = "term.phase", .type = Type::number,
   .kinds = kind_bit(ProfileTerm::Kind::sine) | kind_bit(ProfileTerm::Kind::cosine),
   .unit = "rad", .doc = "the phase", .term = in_term<&ProfileTerm::phase>()},

  // ------------------------------------------------------------- [initial]
  {.name = "initial", .type = Type::table, .need = Need::required, .doc = "the state at t = 0"},
  {.name = "initial.position", .type = Type::vec3, .need = Need::conditional,
   .when = "when `model = \"full\"`; **refused** when `\"attitude\"`", .unit = "m",
   .doc = "world frame", .store = in<&S::initial, &InitialState::position>()},
  {.name = "initial.velocity", .type = Type::vec3, .need = Need::conditional,
   .when = "when `model = \"full\"`; **refused** when `\"attitude\"`", .unit = "m/s",
   .doc = "world frame", .store = in<&S::initial, &InitialState::velocity>()},
  {.name = "initial.angular_velocity", .type = Type::vec3, .need = Need::required, .unit = "rad/s",
   .doc = "body frame", .store = in<&S::initial, &InitialState::angular_velocity>()},
  {.name = "initial.rotor_speeds", .type = Type::array, .unit = "rad/s",
   .doc = "`[ω1, ω2, ω3, ω4]`, each in `[speed_min, speed_max]`: the motor states at `t = 0` (docs/model.md §15). "
          "Only with `vehicle.rotors.time_constant > 0`: at τ = 0 the rotor speeds are not states (refused)",
   .default_text = "hover, `T_i = m g / 4`: `ω_i = √(m g / (4 k_f))`", .shown_type = "array of 4 floats"},
  {.name = "initial.attitude", .type = Type::attitude, .need = Need::required,
   .doc = "a table with exactly ONE of the forms below (mixing two is refused)"},
  {.name = "initial.attitude.axis", .type = Type::vec3, .need = Need::conditional, .when = "with `angle_deg`",
   .unit = "1",
   .doc = "rotation axis n̂ = axis/\\|axis\\|, nonzero: `R0 = exp(a·n̂^)`"},
  {.name = "initial.attitude.angle_deg", .type = Type::number, .need = Need::conditional, .when = "with `axis`",
   .unit = "deg", .doc = "rotation angle `a` about `axis`"},
  {.name = "initial.attitude.quaternion", .type = Type::array, .need = Need::conditional, .when = "alone",
   .doc = "`[w, x, y, z]`: Hamilton, scalar first, active body-to-world (docs/model.md §1); unit to `1e-9`, else refused — "
          "never renormalised silently (tests/RELIABILITY.md case 22); within the tolerance it is normalised (round-off)"},
  {.name = "initial.attitude.matrix", .type = Type::array, .need = Need::conditional, .when = "alone",
   .doc = "`[[r11, r12, r13], [r21, r22, r23], [r31, r32, r33]]`, the rows of `R0`; orthonormal to `1e-9` "
          "(max \\|RᵀR − I\\|), `det = +1`: a reflection is refused; within the tolerance it is projected onto SO(3) "
          "(round-off)"},
  {.name = "initial.attitude.euler_deg", .type = Type::vec3, .need = Need::conditional, .when = "alone",
   .unit = "deg", .doc = "`[roll, pitch, yaw]`: `R0 = Rz(yaw) Ry(pitch) Rx(roll)`"},

  // -------------------------------------------------------------- [cutoff]
  {.name = "cutoff", .type = Type::window, .unit = "s", .doc = "thrust cut-off: `f = 0` for `start < t < end` "
   "(Algorithm 4)"},
  {.name = "window.start", .type = Type::number, .need = Need::required, .range = kNonNegative, .unit = "s",
   .doc = "start of the window"},
  {.name = "window.end", .type = Type::number, .need = Need::required, .range = {.min = {.value = {}, .open = true, .ref = "start"}},
   .unit = "s", .doc = "end of the window"},

  // ---------------------------------------------------------- [simulation]
  {.name = "simulation", .type = Type::table, .need = Need::required, .doc = "how the run is integrated"},
  {.name = "simulation.t_final", .type = Type::number, .need = Need::required, .range = kPositive, .unit = "s",
   .doc = "end of the run (it starts at 0)", .store = in<&S::simulation, &Sim::t_final>()},
  {.name = "simulation.output_step", .type = Type::number, .need = Need::required, .range = kUpToTFinal, .unit = "s",
   .doc = "spacing of the output grid", .store = in<&S::simulation, &Sim::output_step>()},
  {.name = "simulation.integrator", .type = Type::string,
   .doc = "the integrator's name, checked against the integrator registry when the run starts, not here",
   .non_empty = true, .store = in<&S::simulation, &Sim::integrator>()},
  {.name = "simulation.rtol", .type = Type::number, .range = {.min = {.value = 1e-15}, .max = {.value = 1.0}},
   .unit = "1", .doc = "relative tolerance (adaptive methods)", .store = in<&S::simulation, &Sim::rtol>()},
  {.name = "simulation.atol", .type = Type::number, .range = {.min = {.value = 0.0, .open = true}, .max = {.value = 1.0}},
   .unit = "state units", .doc = "absolute tolerance (adaptive methods)", .store = in<&S::simulation, &Sim::atol>()},
  {.name = "simulation.dt", .type = Type::number, .range = kUpToTFinal, .unit = "s",
   .doc = "step of the fixed-step methods", .store = in<&S::simulation, &Sim::dt>()},
  {.name = "simulation.events", .type = Type::choice, .choices = {"located", "naive"},
   .doc = "`\"located\"` (events as roots, docs/model.md §4) or `\"naive\"` (switch inside the step)",
   .store = in<&S::simulation, &Sim::events>()},
  {.name = "simulation.project", .type = Type::boolean, .doc = "CVODE BDF projection onto SO(3)",
   .store = in<&S::simulation, &Sim::project>()},
  {.name = "simulation.max_steps", .type = Type::integer, .range = kPositive, .unit = "steps",
   .doc = "per-run step budget", .store = in<&S::simulation, &Sim::max_steps>()},
  {.name = "simulation.max_wall_seconds", .type = Type::number, .range = kPositive, .unit = "s",
   .doc = "per-run wall-clock budget", .store = in<&S::simulation, &Sim::max_wall_seconds>()},
  {.name = "simulation.max_output_rows", .type = Type::integer, .range = kPositive, .unit = "rows",
   .doc = "the output grid, `floor(t_final / output_step) + 1` rows, must not exceed it (refused before "
          "integrating; ~0.5 kB of CSV a row). `quadbench compare` and `lyapunov` keep runs in memory and take at "
          "most 1e6 rows",
   .store = in<&S::simulation, &Sim::max_output_rows>()},

  // -------------------------------------------------------------- [sensor]
  {.name = "sensor", .type = Type::table, .doc = "what the controller measures (issue 13); absent: the state itself"},
  {.name = "sensor.attitude_noise_deg", .type = Type::number, .need = Need::required,
   .range = {.min = {.value = 0.0}, .max = {.value = 180.0}, .separate = true,
             .max_note = " (a standard deviation per axis, degrees)"},
   .unit = "deg", .doc = "σ: the controller sees `R·exp(n^)`, `n = σ·(N₁, N₂, N₃)` (radians)",
   .store = in<&S::sensor, &Sensor::attitude_noise_deg>()},
  {.name = "sensor.sample_rate", .type = Type::number, .need = Need::required, .range = kPositive, .unit = "Hz",
   .doc = "at most `1e5` samples over `t_final`: `n` is held constant over each period `[k/rate, (k+1)/rate)`; "
          "every sample instant is a time event (`sensor_sample`)",
   .store = in<&S::sensor, &Sensor::sample_rate>()},
  {.name = "sensor.seed", .type = Type::integer, .need = Need::required, .range = kNonNegative, .unit = "id",
   .doc = "`n` of sample `k` is a pure function of `(seed, k)` (the counter-based generator of sweeps, "
          "`src/random/counter.hpp`, draws 0–5 by Box–Muller): same seed, same bytes",
   .store = in<&S::sensor, &Sensor::seed>()},

  // --------------------------------------------------------- [environment]
  {.name = "environment", .type = Type::table,
   .doc = "the air's velocity `w(t)` (world frame, docs/model.md §17), felt through `vehicle.drag` only: refused "
          "without it, and with `scenario.model = \"attitude\"`; absent: still air"},
  {.name = "environment.wind", .type = Type::vec3, .unit = "m/s",
   .doc = "the constant wind `[w_x, w_y, w_z]`, world frame", .default_text = "`[0, 0, 0]`",
   .store = in<&S::environment, &Environment::wind>()},
  {.name = "environment.gust", .type = Type::table,
   .doc = "a deterministic gust added per world axis, `Σ_j a_j sin(2π f_j t + φ_j)`: smooth in t, so no events. "
          "Each key below holds 3 arrays (the x, y and z axis), term j of an axis in position j of each; an axis "
          "without gust is `[]`; at most 64 terms an axis",
   .default_text = "none"},
  {.name = "environment.gust.amplitude", .type = Type::array, .need = Need::required, .unit = "m/s",
   .doc = "`a_j` per axis, any finite value, e.g. `[[0.5, 0.2], [0.3], []]`",
   .shown_type = "3 arrays of floats (x, y, z)"},
  {.name = "environment.gust.frequency_hz", .type = Type::array, .need = Need::required, .unit = "Hz",
   .doc = "`f_j > 0` per axis, the same number of terms as `amplitude` on each axis",
   .shown_type = "3 arrays of floats (x, y, z)"},
  {.name = "environment.gust.phase", .type = Type::array, .unit = "rad",
   .doc = "`φ_j` per axis, shaped as `amplitude`", .default_text = "every `φ_j = 0`",
   .shown_type = "3 arrays of floats (x, y, z)"},

  // ------------------------------------------- [benchmark], [expect], [report]
  // The scenario's own experiment: read and validated by
  // scenario/experiment.cpp (SCHEMA.md's "Experiment" section).
  {.name = kBenchmarkTable, .type = Type::table,
   .doc = "what `quadbench reproduce` runs for this scenario: comparisons, Lyapunov overlays (see Experiment)"},
  {.name = "benchmark.in_main_job", .type = Type::boolean,
   .doc = "the default run goes to `<out>/runs/<scenario>/` (`false`: helix_fast_start, which the heading study runs)",
   .default_text = "`true`"},
  {.name = "benchmark.quick", .type = Type::boolean, .doc = "the default run is also part of `--quick`",
   .default_text = "`false`"},
  {.name = "benchmark.quick_integrators", .type = Type::array,
   .doc = "`--quick`: the integrators a study of this scenario runs (the heading study on helix_fast_start, the "
          "hysteresis study's jump-time table on attitude_hysteresis)",
   .default_text = "every registered one", .shown_type = "array of integrator names"},
  {.name = "benchmark.compare", .type = Type::table, .doc = "the integrator comparison (`quadbench compare`)"},
  {.name = "benchmark.compare.integrators", .type = Type::array, .doc = "the methods compared",
   .default_text = "every registered one", .shown_type = "array of integrator names"},
  {.name = "benchmark.compare.dts", .type = Type::array, .need = Need::required, .range = kPositive, .unit = "s",
   .doc = "steps of the fixed-step methods", .shown_type = "array of floats"},
  {.name = "benchmark.compare.tols", .type = Type::array, .range = kPositive, .unit = "1",
   .doc = "rtol = atol of the adaptive methods", .default_text = list_text(kToleranceLadder),
   .shown_type = "array of floats"},
  {.name = "benchmark.compare.quick_dts", .type = Type::array, .range = kPositive, .unit = "s",
   .doc = "`--quick` steps; without it the comparison is not part of `--quick`", .shown_type = "array of floats"},
  {.name = "benchmark.compare.quick_tols", .type = Type::array, .range = kPositive, .unit = "1",
   .doc = "`--quick` tolerances", .default_text = list_text(kQuickToleranceLadder), .shown_type = "array of floats"},
  {.name = "benchmark.compare.events", .type = Type::array, .choices = {"located", "naive"},
   .doc = "event handling of each run", .default_text = "`[\"located\"]`", .shown_type = "array of strings"},
  {.name = "benchmark.lyapunov", .type = Type::table, .doc = "the Lyapunov analysis (`quadbench lyapunov`)"},
  {.name = "benchmark.lyapunov.base", .type = Type::boolean,
   .doc = "analyse the scenario as written, into `<out>/lyapunov/<scenario>/`", .default_text = "`true`"},
  {.name = "benchmark.lyapunov.quick", .type = Type::boolean, .doc = "the base analysis is also part of `--quick`",
   .default_text = "`false`"},
  {.name = "benchmark.lyapunov.set", .type = Type::array,
   .doc = "`--set` overrides of the base analysis (e.g. `\"simulation.output_step=0.001\"`)",
   .default_text = "`[]`", .shown_type = "array of strings"},
  {.name = "benchmark.lyapunov.overlay", .type = Type::tables,
   .doc = "`[[benchmark.lyapunov.overlay]]`: the analysis again under another integrator and step, into "
          "`<out>/lyapunov/<scenario>__<integrator>_dt<dt>/`",
   .default_text = "none"},
  {.name = "benchmark.lyapunov.overlay.integrator", .type = Type::string, .need = Need::required,
   .doc = "a registered integrator's name", .non_empty = true},
  {.name = "benchmark.lyapunov.overlay.dt", .type = Type::number, .need = Need::required, .range = kPositive,
   .unit = "s", .doc = "its step"},
  {.name = "benchmark.lyapunov.overlay.quick", .type = Type::boolean, .doc = "also in `--quick`",
   .default_text = "`false`"},
  {.name = kExpectTable, .type = Type::table,
   .doc = "docs/model.md's expectations the report checks, with the text it shows (see Experiment)"},
  {.name = "expect.text", .type = Type::string, .doc = "what docs/model.md says of the scenario, shown above the table",
   .default_text = "absent"},
  {.name = "expect.check", .type = Type::tables,
   .doc = "`[[expect.check]]`, one per row of the report's table (below)", .default_text = "none"},
  {.name = "expect.check.quantity", .type = Type::string, .need = Need::required, .doc = "the row's label",
   .non_empty = true},
  {.name = "expect.check.expected", .type = Type::string, .need = Need::required,
   .doc = "what docs/model.md expects, as shown", .non_empty = true},
  {.name = "expect.check.metric", .type = Type::string, .need = Need::required,
   .doc = "what `scripts/qbscenarios.py` computes from `runs/<scenario>/` (its `METRICS`; an unknown name stops the "
          "report, exit 2)",
   .non_empty = true},
  {.name = "expect.check.unit", .type = Type::string, .doc = "shown after the value", .default_text = "absent"},
  {.name = "expect.check.t", .type = Type::number, .need = Need::conditional, .when = "per metric", .unit = "s",
   .doc = "a time (`roll_at`, `z_at`, `abs_y_at`, `distance_at`; the fit's start for `ex_decay_rate`, the start "
          "for `roll_range_after`)"},
  {.name = "expect.check.window", .type = Type::array, .need = Need::conditional, .when = "per metric", .unit = "s",
   .doc = "`t0 < t1`; `distance_max`, `roll_lag_max`", .shown_type = "`[t0, t1]`"},
  {.name = "expect.check.point", .type = Type::array, .need = Need::conditional, .when = "per metric", .unit = "m",
   .doc = "`distance_at`, `distance_max`", .shown_type = "3 floats"},
  {.name = "expect.check.z", .type = Type::number, .need = Need::conditional, .when = "per metric", .unit = "m",
   .doc = "`altitude_lost` (z − min pz)"},
  {.name = "expect.check.value", .type = Type::number, .unit = "as the metric",
   .doc = "✓ when \\|v − value\\| < tolerance", .default_text = "absent"},
  {.name = "expect.check.tolerance", .type = Type::number, .range = kPositive, .unit = "as the metric",
   .doc = "with `value`, or widening `at_most`", .default_text = "absent"},
  {.name = "expect.check.below", .type = Type::number, .unit = "as the metric", .doc = "✓ when v < below",
   .default_text = "absent"},
  {.name = "expect.check.at_most", .type = Type::number, .unit = "as the metric",
   .doc = "✓ when v ≤ at_most (+ `tolerance` when given)", .default_text = "absent"},
  {.name = "expect.check.at_least", .type = Type::number, .unit = "as the metric", .doc = "✓ when v ≥ at_least",
   .default_text = "absent"},
  {.name = kReportTable, .type = Type::table,
   .doc = "the default run's figures and its place in the report (see Experiment)"},
  {.name = "report.order", .type = Type::integer, .need = Need::required,
   .range = {.min = {.value = 0.0}, .max = {.value = 1000.0}}, .unit = "rank",
   .doc = "the scenario's place in REPORT.md's scenario sections and among the paper figures (the seed paper's "
          "order: S1 first); ties by name"},
  {.name = "report.figures", .type = Type::tables,
   .doc = "the figures of the default run, in this order (`[ { kind, paper }, ... ]`)", .default_text = "none"},
  {.name = "report.figures.kind", .type = Type::string, .need = Need::required,
   .doc = "one `scripts/figures.py` draws (`FIGURES` in `scripts/qbscenarios.py`, which "
          "`python3 scripts/figures.py --kinds` prints; "
          "`--check --results DIR` checks DIR/list.json against them; an unknown kind stops the script, exit 2); "
          "no repeats",
   .non_empty = true},
  {.name = "report.figures.paper", .type = Type::string,
   .doc = "names the seed paper's figure(s) it reproduces, shown in the caption", .non_empty = true,
   .default_text = "absent"},
  {.name = "report.z_comparison", .type = Type::string,
   .doc = "the scenarios giving the same name share one figure, `<name>_z_comparison` (height and position error "
          "over time; the first by `order` gives the desired height)",
   .non_empty = true, .default_text = "absent"},
  };
  // clang-format on
}

// A sweep's distributions, in the order of sweep::Distribution
// (tests/sweep/test_sweep.cpp): the one spelling of their names.
enum Dist : unsigned { uniform, normal, relative_normal, uniform_so3, uniform_s2, grid, seed };
constexpr unsigned dist(Dist d) { return 1u << d; }

std::vector<Key> make_sweep_table() {
  // clang-format off
  return {
  // --------------------------------------------------------------- [sweep]
  {.name = "sweep", .type = Type::table, .need = Need::required, .doc = "what is swept, over which base scenario"},
  {.name = "sweep.name", .type = Type::string, .need = Need::required,
   .doc = "default output folder `results/sweeps/<name>`", .non_empty = true},
  {.name = "sweep.description", .type = Type::string, .need = Need::required,
   .doc = "what is studied, the paper's or docs/model.md's section, what was chosen"},
  {.name = "sweep.scenario", .type = Type::string, .need = Need::required,
   .doc = "the base scenario, relative to the sweep file's folder"},
  {.name = "sweep.set", .type = Type::array,
   .doc = "fixed overrides in `--set` syntax, applied before every sample's", .default_text = "`[]`",
   .shown_type = "array of strings"},
  {.name = "sweep.samples", .type = Type::integer, .need = Need::conditional,
   .when = "when a `[[vary]]` entry is random", .range = {.min = {.value = 1.0}}, .unit = "samples",
   .doc = "total samples; default: the grid size. `--samples` replaces it"},
  {.name = "sweep.seed", .type = Type::integer, .range = kNonNegative, .unit = "id",
   .doc = "generator seed; `--seed` replaces it", .default_text = "`0`"},

  // -------------------------------------------------------------- [[vary]]
  {.name = "vary", .type = Type::tables, .doc = "zero or more entries, each varying one scenario key"},
  {.name = "vary.key", .type = Type::string, .need = Need::required,
   .doc = "the dotted scenario key varied (as in `--set`)"},
  {.name = "vary.distribution", .type = Type::choice, .need = Need::required,
   .choices = {"uniform", "normal", "relative_normal", "uniform_so3", "uniform_s2", "grid", "seed"},
   .doc = "how sample i's value is drawn (table above); decides which other keys exist", .selects = true},
  {.name = "vary.low", .type = Type::number, .need = Need::required, .kinds = dist(uniform),
   .unit = "as the key", .doc = "lower end"},
  {.name = "vary.high", .type = Type::number, .need = Need::required,
   .range = {.min = {.value = {}, .open = true, .ref = "low"}}, .kinds = dist(uniform), .unit = "as the key",
   .doc = "upper end"},
  {.name = "vary.relative", .type = Type::boolean, .kinds = dist(uniform) | dist(grid),
   .doc = "the value multiplies the base value (below)", .default_text = "`false`"},
  {.name = "vary.mean", .type = Type::number, .need = Need::required, .kinds = dist(normal), .unit = "as the key",
   .doc = "the mean"},
  {.name = "vary.sd", .type = Type::number, .need = Need::required, .range = kNonNegative,
   .kinds = dist(normal) | dist(relative_normal), .unit = "as the key (a fraction for `relative_normal`)",
   .doc = "the standard deviation"},
  {.name = "vary.values", .type = Type::array, .need = Need::conditional, .when = "this or `linspace`",
   .kinds = dist(grid), .doc = "the grid's values", .shown_type = "array of numbers, booleans or strings"},
  {.name = "vary.linspace", .type = Type::table, .need = Need::conditional, .when = "this or `values`",
   .kinds = dist(grid), .doc = "`count` values from `start` to `stop`, both included",
   .shown_type = "`{ start, stop, count }`"},
  {.name = "vary.linspace.start", .type = Type::number, .need = Need::required, .unit = "as the key",
   .doc = "the first value"},
  {.name = "vary.linspace.stop", .type = Type::number, .need = Need::required, .unit = "as the key",
   .doc = "the last value"},
  {.name = "vary.linspace.count", .type = Type::integer, .need = Need::required, .range = {.min = {.value = 1.0}},
   .unit = "values", .doc = "how many"},

  // ------------------------------------------------------------- [success]
  {.name = "success", .type = Type::table, .need = Need::required,
   .doc = "when a sample succeeds: its run completed and every threshold given holds; give `position_error` "
          "and/or `attitude_error_deg`"},
  {.name = "success.position_error", .type = Type::number, .range = kPositive, .unit = "m",
   .doc = "\\|p − xd\\| `<=` this at the final time (full model only)"},
  {.name = "success.attitude_error_deg", .type = Type::number, .range = kPositive, .unit = "deg",
   .doc = "geodesic angle between R and the Rd the controller used `<=` this at the final time"},
  {.name = "success.settle_by", .type = Type::number, .range = kPositive, .unit = "s",
   .doc = "`settle_time <=` this"},
  {.name = "success.min_altitude", .type = Type::number, .unit = "m", .doc = "the lowest `pz` of the run `>=` this"},

  // ---------------------------------------------------------------- [bins]
  {.name = "bins", .type = Type::table, .doc = "success rates of sweep.json binned over one column"},
  {.name = "bins.column", .type = Type::string, .need = Need::required,
   .doc = "a varied column of sweep.csv, e.g. `\"initial.attitude.angle_deg\"`"},
  {.name = "bins.edges", .type = Type::array, .need = Need::required, .unit = "as the column",
   .doc = "bins `[e_k, e_k+1)`, the last closed", .shown_type = "array of `>= 2` increasing floats"},

  // ------------------------------------------------------------- [certify]
  {.name = "certify", .type = Type::table,
   .doc = "which samples the verifier re-runs and with what; certification is on without it"},
  {.name = "certify.enabled", .type = Type::boolean,
   .doc = "`false` (or `quadbench sweep --no-certify`): verdicts are the fast integrator's, unverified",
   .default_text = "`true`"},
  {.name = "certify.integrator", .type = Type::string,
   .doc = "the verifier: a tolerance-controlled integrator (`quadbench list`)", .default_text = "`\"rkmk45\"`"},
  {.name = "certify.rtol", .type = Type::number, .range = kPositive, .unit = "1",
   .doc = "the verifier's relative tolerance", .default_text = "`1e-10`"},
  {.name = "certify.atol", .type = Type::number, .range = kPositive, .unit = "state units",
   .doc = "the verifier's absolute tolerance", .default_text = "`1e-10`"},
  {.name = "certify.recheck", .type = Type::choice, .choices = {"failures", "borderline", "all"},
   .doc = "which successes are re-run besides the audit: none, the borderline ones, all",
   .default_text = "`\"borderline\"`"},
  {.name = "certify.margin", .type = Type::number, .range = {.min = {.value = 1.0}}, .unit = "1",
   .doc = "borderline: a success metric within a factor `margin` of its threshold (final errors, settle time; "
          "`min_altitude` within (margin − 1)·\\|threshold\\| of it), or a singular margin (\\|b3d × b1c\\| of GTC's "
          "`heading_singular` event) that came below `margin` × the event's threshold",
   .default_text = "`10`"},
  {.name = "certify.audit", .type = Type::number, .range = {.min = {.value = 0.0}, .max = {.value = 1.0}},
   .unit = "1",
   .doc = "the fraction of the remaining samples re-run anyway: sample i is drawn when `u(seed, i, 2⁶⁴ − 1) < "
          "audit` (a draw number no `[[vary]]` entry uses)",
   .default_text = "`0.02`"},
  };
  // clang-format on
}

}  // namespace

std::span<const Key> keys() {
  static const std::vector<Key> table = [] {
    std::vector<Key> t = make_table();
    // The built-in laws, for SCHEMA.md (the registry keeps their names).
    for (Key& k : t)
      if (k.live_choices)
        for (const ControlLawInfo& law : controller_registry())
          if (law.built_in) k.choices.emplace_back(law.name);
    // The built-in laws' own keys (ControlLawInfo::own_keys), after the
    // table's controller.* rows: so SCHEMA.md, `quadbench schema`, key()
    // and children() see them as rows like any other.
    auto after = std::find_if(t.rbegin(), t.rend(), [](const Key& k) { return k.parent() == "controller"; }).base();
    for (const ControlLawInfo& law : controller_registry()) {
      if (!law.built_in) continue;
      for (const Key& own : law.own_keys) {
        if (std::any_of(t.begin(), t.end(), [&](const Key& k) { return k.name == own.name; }))
          throw std::logic_error("scenario schema: " + std::string(own.name) + " of controller type \"" + law.name +
                                 "\" is already a row (a key two laws read belongs in the table)");
        after = std::next(t.insert(after, own));
      }
    }
    return t;
  }();
  return table;
}

const Key& key(std::string_view dotted) {
  for (const Key& k : keys())
    if (k.name == dotted) return k;
  throw std::logic_error("scenario schema has no key \"" + std::string(dotted) + "\"");
}

bool applies_to(const Key& k, const ControlLawInfo& law) {
  if (!k.law_specific) return true;
  // A controller.* key by its last name part, another (the heading) whole.
  return law.reads(k.parent() == "controller" ? k.leaf() : k.name);
}

std::span<const Key> sweep_keys() {
  static const std::vector<Key> table = make_sweep_table();
  return table;
}

const Key& sweep_key(std::string_view dotted) {
  for (const Key& k : sweep_keys())
    if (k.name == dotted) return k;
  throw std::logic_error("sweep schema has no key \"" + std::string(dotted) + "\"");
}

std::vector<std::string> sweep_children(std::string_view parent, unsigned kinds) {
  std::vector<std::string> out;
  for (const Key& k : sweep_keys())
    if (k.parent() == parent && (k.kinds & kinds)) out.emplace_back(k.leaf());
  return out;
}

std::string schema_path(std::string_view dotted) {
  std::string out;
  bool in_index = false;
  for (char c : dotted) {
    if (c == '[') in_index = true;
    if (!in_index) out += c;
    if (c == ']') in_index = false;
  }
  return out;
}

std::vector<std::string> children(std::string_view parent, const ControlLawInfo* law, unsigned kinds) {
  std::vector<std::string> out;
  for (const Key& k : keys())
    if (k.parent() == parent && (!law || applies_to(k, *law)) && (k.kinds & kinds)) out.emplace_back(k.leaf());
  return out;
}

}  // namespace quadbench::schema
