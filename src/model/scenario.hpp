// The complete, validated description of one closed-loop experiment.
//
// A Scenario is plain data: the loader (src/scenario/) fills it from a TOML
// file and checks every value; everything downstream (the closed-loop field,
// the integrators, the CLI) reads it and never mutates it.  Units are SI and
// frames follow docs/model.md §1: world z up, R maps body to world, Ω in body frame.
#pragma once

#include "model/integrator_roles.hpp"
#include "model/schema_key.hpp"

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace quadbench {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// ---------------------------------------------------------------- vehicle --

struct Saturation {
  // Thrust limits (N). f_min = 0 means "a propeller cannot pull".
  std::optional<double> thrust_min;
  std::optional<double> thrust_max;
  // Per-axis torque limit |M_i| <= torque_max_i (N·m), docs/model.md §2.
  std::optional<Vec3> torque_max;
  bool any() const { return thrust_min || thrust_max || torque_max; }
};

enum class RotorConfiguration { x, plus };
enum class MixerKind { clip, prioritized };

// [vehicle.rotors] (docs/model.md §15): the rotor-level vehicle.  Its
// allocation and mixers are control/mixer.hpp's.
struct RotorSpec {
  RotorConfiguration configuration = RotorConfiguration::x;
  double arm_length = 0.0;               // ℓ (m)
  std::array<int, 4> spin{1, -1, 1, -1};  // s_i ∈ {+1, −1}
  double thrust_coefficient = 0.0;       // k_f (N/(rad/s)²)
  double torque_coefficient = 0.0;       // k_m (N·m/(rad/s)²)
  double speed_min = 0.0;                // ω_min (rad/s)
  double speed_max = 0.0;                // ω_max (rad/s)
  double time_constant = 0.0;            // τ (s): 0 = rotor speed follows its command; > 0: motor states
  MixerKind mixer = MixerKind::clip;
};

struct Vehicle {
  double mass = 0.0;     // kg
  double gravity = 0.0;  // m/s², acts along -e3
  Mat3 inertia = Mat3::Zero();  // body frame, symmetric positive definite
  Saturation saturation;
  // vehicle.drag = (d_x, d_y, d_z) (kg/s, each >= 0): the linear rotor drag
  // D = diag(d) of docs/model.md §17, adding −R D Rᵀ (v − w) to m v̇.
  // Absent: no drag term at all (the field is §2's, bit for bit).
  std::optional<Vec3> drag;
  // Absent: f and M are applied as commanded (docs/model.md §2).  Present:
  // they go through the mixer to four rotors, whose limits are then the
  // plant's (the loader refuses [vehicle.saturation] with it).
  std::optional<RotorSpec> rotors;
};

// -------------------------------------------------------------- reference --

// One additive term of a scalar reference signal.  Terms with a start (and
// end) time introduce breakpoints, which become time events (docs/model.md §4): the
// signal is smooth between breakpoints and its phase (before / during /
// after) is decided by the event mode, never by comparing t inside a step.
struct ProfileTerm {
  enum class Kind {
    step,        // + amount                               for t > start
    ramp,        // + amount·(t-start)/(end-start), clamped on [start, end]
    smoothstep,  // + amount·s((t-start)/(end-start)), s = 10τ³-15τ⁴+6τ⁵
    rate,        // + rate·(t-start)                       for t > start
    sine,        // + amplitude·sin(omega·t + phase)       always
    cosine,      // + amplitude·cos(omega·t + phase)       always
  };
  Kind kind = Kind::step;
  double start = 0.0;
  double end = 0.0;
  double amount = 0.0;     // step, ramp, smoothstep
  double rate = 0.0;       // rate
  double amplitude = 0.0;  // sine, cosine
  double omega = 0.0;      // sine, cosine (rad/s)
  double phase = 0.0;      // sine, cosine (rad)
};

struct ScalarProfile {
  double offset = 0.0;
  std::vector<ProfileTerm> terms;
};

struct PositionReference {
  std::array<ScalarProfile, 3> axis;  // x, y, z (world, m)
  ScalarProfile yaw;                  // ψd for GTC's b1c (rad)
};

// Euler Z-Y-X reference angles (docs/model.md §1): Rd = Rz(ψ) Ry(θ) Rx(φ).
struct AttitudeReference {
  ScalarProfile roll, pitch, yaw;  // rad
};

// ------------------------------------------------------------- controller --

enum class Feedforward { exact, none };

// What GTC's desired attitude does at its heading singularity (docs/model.md §3.1:
// Lee's b2d = b3d × b1c / |b3d × b1c| is undefined where b3d ∥ b1c), met
// as the located state event `heading_singular` (issue 14).
enum class HeadingSingularity {
  fail,  // end the run there, status failed: the specified law has no solution past it
  hold,  // hold b1d (Rd's first column) from the event until the margin recovers,
         // then turn back to Lee's heading about b3d (Rd continuous throughout)
};
// |b3d × b1c| at which the event fires (controller.heading_margin) and, for
// `hold`, the larger margin at which Lee's heading returns
// (controller.heading_release_margin).  0.01 = b3d within 0.57° of the
// heading axis, where the feed-forward Ωd ~ |ḃ3d|/|b3d × b1c| is already
// 100× the thrust axis's own rate; the release at 5× keeps the two events
// apart (hysteresis) without holding the heading longer than needed.
inline constexpr double kDefaultHeadingMargin = 1e-2;
inline constexpr double kDefaultHeadingReleaseFactor = 5.0;
// After the release, Rd turns from the held heading back to Lee's about b3d
// over this time (controller.heading_return_seconds): a quintic smoothstep,
// so the turn starts and ends at zero rate; 1 s keeps a 180° turn's peak
// rate (1.875·π rad/s) below the helix gains' attitude bandwidth
// (√(kR/Jz) ≈ 7.6 rad/s).
inline constexpr double kDefaultHeadingReturnSeconds = 1.0;

// QOATC's sign rule s in M = −kq s qe.xyz − … (docs/model.md §3.2, §10).
enum class SignMode {
  none,        // s ≡ 1 on a continuous lift of qe: unwinds beyond 180°
  memoryless,  // s = sign(qe.w) (the paper's sign fix; discontinuous at 180°)
  hysteresis,  // s = h, a memory in the mode that jumps when h·qe.w ≤ −δ
               // (Mayhew, Sanfelice & Teel 2011)
};

struct TimeWindow {
  double start = 0.0;
  double end = 0.0;
};

struct ControllerParams {
  // controller.type: the name of a law in the controller registry
  // (control/registry.hpp), which says which of the members below it reads.
  std::string type;
  // Position loop (GTC, hybrids), diagonal per axis.
  Vec3 kx = Vec3::Zero();
  Vec3 kv = Vec3::Zero();
  // Geometric attitude loop (GTC).
  double kR = 0.0;
  double kOmega = 0.0;
  Feedforward feedforward = Feedforward::exact;
  // Quaternion attitude loop (QOATC, hybrids).
  double kq = 0.0;
  SignMode sign_mode = SignMode::memoryless;
  double hysteresis = 0.0;  // δ ∈ (0, 1), read only with SignMode::hysteresis
  bool gyro_compensation = false;
  // While inside this window the attitude reference (Euler angles) replaces
  // the attitude GTC would compute (Algorithm 1's flip phase; S4/S5 flips).
  std::optional<TimeWindow> attitude_override;
  // GTC / hybrid_geometric heading singularity (see HeadingSingularity).
  HeadingSingularity heading_singularity = HeadingSingularity::fail;
  double heading_margin = kDefaultHeadingMargin;
  double heading_release_margin = kDefaultHeadingReleaseFactor * kDefaultHeadingMargin;
  double heading_return_seconds = kDefaultHeadingReturnSeconds;
  // Lyapunov cross terms of Lee et al. (docs/model.md §8); optional, defaults chosen
  // by the Lyapunov module when absent.
  std::optional<double> c1;
  std::optional<double> c2;
  // [controller.nominal]: the mass and inertia the controller uses; absent
  // → the vehicle's (docs/model.md §14 (c): plant versus model).
  std::optional<double> nominal_mass;
  std::optional<Mat3> nominal_inertia;
  // controller.rate (Hz): sampled-data control (docs/model.md §16).  The law
  // runs at t_k = k / rate only and its output is held in between (zero-order
  // hold); absent: continuous control.
  std::optional<double> rate;
  // The keys the law of `type` declares in its own file
  // (ControlLawInfo::own_keys), by last name part, as checked by the loader
  // (the default filled in for an absent optional one).
  std::vector<std::pair<std::string, schema::Value>> law_values;
  // The value of own key `leaf`; std::logic_error when the law did not
  // declare it (a bug in the law, never bad input).
  const schema::Value& law_value(std::string_view leaf) const {
    for (const auto& [name, value] : law_values)
      if (name == leaf) return value;
    throw std::logic_error("controller." + std::string(leaf) + " is not a key of controller type \"" + type + "\"");
  }
};

// --------------------------------------------------------------- initial --

struct InitialState {
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  Mat3 attitude = Mat3::Identity();  // validated: orthonormal, det +1
  // The quaternion (w, x, y, z) when the file gave one: its sign starts the
  // continuous lift of the sign rules that need one (docs/model.md §10); q and −q
  // give the same R but opposite initial h.
  std::optional<std::array<double, 4>> attitude_quaternion;
  Vec3 angular_velocity = Vec3::Zero();
  // initial.rotor_speeds (rad/s): ω1..ω4 at t = 0 with motor lag
  // (vehicle.rotors.time_constant > 0, docs/model.md §15); absent: hover.
  std::optional<std::array<double, 4>> rotor_speeds;
};

// ---------------------------------------------------------------- sensor --

// [sensor]: what the controller measures (issue 13).  The controller sees
// R·exp(n^), n = noise·(N(0,1), N(0,1), N(0,1)) per axis, drawn from the
// counter-based generator (random/counter.hpp) at (seed, sample k) and held
// constant over [k/rate, (k+1)/rate); every sample instant is a time event.
struct Sensor {
  double attitude_noise_deg = 0.0;  // standard deviation per axis (deg)
  double sample_rate = 0.0;         // Hz
  std::uint64_t seed = 0;
};

// ----------------------------------------------------------- environment --

// [environment] (docs/model.md §17): the air's velocity w(t) in the world
// frame, a constant wind plus a deterministic gust per axis,
// w_i(t) = wind_i + Σ_j a_ij sin(2π f_ij t + φ_ij): smooth in t, so it needs
// no events.  It acts on the vehicle through vehicle.drag only (the loader
// refuses [environment] without it).
struct GustTerm {
  double amplitude = 0.0;     // m/s
  double frequency_hz = 0.0;  // Hz, > 0
  double phase = 0.0;         // rad
};

struct Environment {
  Vec3 wind = Vec3::Zero();                   // m/s, world frame
  std::array<std::vector<GustTerm>, 3> gust;  // per world axis x, y, z
};

// ------------------------------------------------------------ simulation --

enum class EventHandling { located, naive };

struct SimulationSettings {
  double t_final = 0.0;
  double output_step = 0.01;
  std::string integrator = kScenarioDefaultIntegrator;
  double rtol = 1e-8;
  double atol = 1e-8;
  double dt = 1e-3;  // fixed-step methods
  EventHandling events = EventHandling::located;
  bool project = false;           // CVODE BDF projection onto SO(3)
  long max_steps = 10'000'000;    // budget per run (all methods)
  double max_wall_seconds = 600;  // budget per run
  long max_output_rows = 10'000'000;  // output grid cap, checked by the loader (issue 11)
};

// How many rows the output grid of [t0, t_final] at `output_step` has
// (docs/model.md §7: t0 + k·h, then t_final), before OutputGrid's correction near
// t_final (at most one point fewer).  A double, so that an absurd size
// (1e300 s at 1e-9 s) is a number to refuse, not an overflow; the loader
// refuses grids above simulation.max_output_rows with it.
inline double output_row_count(double t0, double t_final, double output_step) {
  return std::floor((t_final - t0) / output_step + 1e-9) + 1.0;
}

enum class Model {
  full,      // R3 × R3 × SO(3) × R3
  attitude,  // SO(3) × R3 (p and v are held constant)
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source_path;  // file it was loaded from ("" if built in code)
  // vehicle_file as written (relative to source_path): where [vehicle]'s
  // keys not in the file itself came from ("" for none).
  std::string vehicle_file;
  Model model = Model::full;
  Vehicle vehicle;
  ControllerParams controller;
  PositionReference position_reference;
  AttitudeReference attitude_reference;
  InitialState initial;
  std::optional<TimeWindow> thrust_cutoff;  // f = 0 for start < t < end
  std::optional<Sensor> sensor;             // absent: the controller sees the state
  std::optional<Environment> environment;   // absent: still air (w = 0)
  SimulationSettings simulation;
};

}  // namespace quadbench
