// The scenario schema table (see schema.hpp).  The order of the entries is
// the order of SCHEMA.md and of every "allowed here" list the loader prints.
#include "scenario/schema.hpp"

#include "control/registry.hpp"
#include "scenario/experiment_toml.hpp"

#include <algorithm>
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
  {.name = "controller.omega_feedforward", .type = Type::boolean, .need = Need::required,
   .law_specific = true,
   .doc = "use `Ωd` in the damping term (docs/model.md §3.4)", .store = in<&S::controller, &C::omega_feedforward>()},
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

  // ------------------------------------------- [benchmark], [expect], [report]
  // The scenario's own experiment: read and validated by
  // scenario/experiment.cpp (SCHEMA.md's "Experiment" section).
  {.name = kBenchmarkTable, .type = Type::table,
   .doc = "what `quadbench reproduce` runs for this scenario: comparisons, Lyapunov overlays (see Experiment)"},
  {.name = kExpectTable, .type = Type::table,
   .doc = "SPEC's expectations the report checks, with the text it shows (see Experiment)"},
  {.name = kReportTable, .type = Type::table,
   .doc = "the default run's figures and its place in the report (see Experiment)"},
  };
  // clang-format on
}

}  // namespace

std::string_view Key::parent() const {
  const auto dot = name.rfind('.');
  return dot == std::string_view::npos ? std::string_view{} : name.substr(0, dot);
}

std::string_view Key::leaf() const {
  const auto dot = name.rfind('.');
  return dot == std::string_view::npos ? name : name.substr(dot + 1);
}

std::span<const Key> keys() {
  static const std::vector<Key> table = [] {
    std::vector<Key> t = make_table();
    // The built-in laws, for SCHEMA.md (the registry keeps their names).
    for (Key& k : t)
      if (k.live_choices)
        for (const ControlLawInfo& law : controller_registry())
          if (law.built_in) k.choices.emplace_back(law.name);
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

std::vector<std::string> children(std::string_view parent, const ControlLawInfo* law, unsigned kinds) {
  std::vector<std::string> out;
  for (const Key& k : keys())
    if (k.parent() == parent && (!law || applies_to(k, *law)) && (k.kinds & kinds)) out.emplace_back(k.leaf());
  return out;
}

}  // namespace quadbench::schema
