#include "sundials/sundials_driver.hpp"

#include "lie/so3.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace quadbench::sundials {

ContextGuard::ContextGuard() {
#if SUNDIALS_VERSION_MAJOR >= 7
  if (SUNContext_Create(SUN_COMM_NULL, &ctx) != 0) throw std::runtime_error("SUNContext_Create failed");
#else
  if (SUNContext_Create(nullptr, &ctx) != 0) throw std::runtime_error("SUNContext_Create failed");
#endif
}
ContextGuard::~ContextGuard() { SUNContext_Free(&ctx); }

State state_of(N_Vector y) {
  const double* data = N_VGetArrayPointer(y);
  if (NV_LENGTH_S(y) == kMotorStateSize) return unpack(Eigen::Map<const MotorFlatState>(data));
  return unpack(Eigen::Map<const FlatState>(data));
}

void set_state(const State& x, N_Vector y) {
  double* data = N_VGetArrayPointer(y);
  if (NV_LENGTH_S(y) == kMotorStateSize)
    Eigen::Map<MotorFlatState>{data} = pack<kMotorStateSize>(x);
  else
    Eigen::Map<FlatState>{data} = pack(x);
}

namespace {

// ẏ of the N-number packing into ydot; false (ydot untouched) when it is
// not finite.
template <int N>
bool write_derivative(double t, N_Vector y, N_Vector ydot, const CallbackData& data) {
  const State x = unpack(Eigen::Map<const FlatVector<N>>(N_VGetArrayPointer(y)));
  const FlatVector<N> dy = flat_derivative<N>(x, (*data.field)(t, x));
  if (!dy.allFinite()) return false;
  Eigen::Map<FlatVector<N>>(N_VGetArrayPointer(ydot)) = dy;
  return true;
}

}  // namespace

int field_callback(realtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* data = static_cast<CallbackData*>(user_data);
  try {
    const bool finite = NV_LENGTH_S(y) == kMotorStateSize ? write_derivative<kMotorStateSize>(t, y, ydot, *data)
                                                          : write_derivative<kStateSize>(t, y, ydot, *data);
    // CVODE 6.4.1 does not treat NaN as a failure (tests/RELIABILITY.md, "Traps"): say so.
    if (!finite) {
      if (!data->nonfinite) data->nonfinite_time = t;
      data->nonfinite = true;
      return 1;  // recoverable: the solver may retry with a smaller step
    }
    return 0;
  } catch (...) {
    data->error = std::current_exception();
    return -1;
  }
}

void error_callback(int error_code, const char* module, const char* function, char* msg,
                    void* user_data) {
  auto* data = static_cast<CallbackData*>(user_data);
  if (error_code < 0) {
    std::ostringstream s;
    s << module << "::" << function << ": " << msg;
    data->last_message = s.str();
  }
}

SundialsStepper::SundialsStepper(bool project_outputs) : project_(project_outputs) {}

void SundialsStepper::check(int flag, const char* what) {
  if (flag < 0) throw std::runtime_error(std::string(what) + " failed: " + flag_name(flag));
}

void SundialsStepper::bind(const FieldContext& field, const RunSettings& settings) {
  data_.field = &field;
  settings_ = &settings;
  // The flat packing: 18 numbers, 22 with motor states (ClosedLoop::state_size).
  const int n = field.loop().state_size();
  if (y_.v) N_VDestroy(y_.v);
  if (scratch_.v) N_VDestroy(scratch_.v);
  y_.v = N_VNew_Serial(n, context_.ctx);
  scratch_.v = N_VNew_Serial(n, context_.ctx);
  if (!y_.v || !scratch_.v) throw std::runtime_error("N_VNew_Serial failed");
}

void SundialsStepper::restart(double t, const State& x, const Evaluation&) {
  set_state(x, y_.v);
  if (!created_) {
    create(t, y_.v);
    created_ = true;
  } else {
    harvest(solver_);
    check(reinit(t, y_.v), "ReInit");
  }
  t0_ = t1_ = t;
  x1_ = x;
}

bool SundialsStepper::step(double t_limit, std::string& reason) {
  // Set before every step: SUNDIALS disables a stop time once reached.
  check(set_stop_time(t_limit), "SetStopTime");
  t0_ = t1_;
  double t_ret = t0_;
  const int flag = one_step(t_limit, y_.v, &t_ret);
  if (data_.error) std::rethrow_exception(data_.error);
  if (flag < 0) {
    reason = flag_name(flag);
    if (!data_.last_message.empty()) reason += ": " + data_.last_message;
    if (data_.nonfinite) {
      std::ostringstream s;
      s << "nonfinite: the closed-loop field returned NaN/Inf at t = " << data_.nonfinite_time
        << " (the solver then stopped with " << reason << ")";
      reason = s.str();
    }
    t1_ = current_time();
    return false;
  }
  t1_ = t_ret;
  x1_ = state_of(y_.v);
  // CVODE projects its solution at the steps, not its interpolant; with
  // --project the recorded state, and the state a restart starts from, are
  // projected too.
  if (project_) x1_.R = lie::project_to_so3(x1_.R);
  return true;
}

void SundialsStepper::interpolate(double t, State& x) {
  const double tc = std::clamp(t, t0_, t1_);
  if (tc == t1_) {
    x = x1_;
    return;
  }
  check(dky(tc, scratch_.v), "GetDky");
  x = state_of(scratch_.v);
  if (project_) x.R = lie::project_to_so3(x.R);
}

void SundialsStepper::finish(Counters& counters) {
  if (created_) harvest(solver_);
  counters.error_test_failures += solver_.error_test_failures;
  counters.rejected_steps += solver_.error_test_failures;
  counters.newton_iterations += solver_.newton_iterations;
  counters.nonlinear_conv_failures += solver_.nonlinear_conv_failures;
  counters.jacobian_evals += solver_.jacobian_evals;
  counters.rhs_evals_jacobian += solver_.rhs_evals_jacobian;
  counters.projections += solver_.projections;
  solver_ = Counters{};
}

}  // namespace quadbench::sundials
