// arkode-imex: SUNDIALS ARKODE ARKStep with the additive pair ARK4(3)6L[2]SA
// (sundials/cvode_integrator.hpp; docs/model.md §5, docs/integrators.md).
#include "sundials/cvode_integrator.hpp"
#include "sundials/sundials_driver.hpp"
#include "sim/driver.hpp"

#include <arkode/arkode_arkstep.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

namespace quadbench {
namespace {

// The diagonal d of the implicit part fi(t, y) = d ⊙ y of the closed loop's
// flat field y' = f(t, y) (docs/model.md §5): the entries whose rate is
// linear in their own value with a constant, stiff coefficient, which
// arkode-imex integrates implicitly; every other entry of d is 0.  The one
// place the method asks the closed loop which entries those are.
// Contract: d has the length of the flat state and is constant between
// restarts (ARKStep is told fi is linear and not time dependent).
// The motor lag of docs/model.md §15 is the one such part: with motor states
// (τ > 0, the packing's entries 18..21 after Ω) ω̇_i = (ω_cmd,i − ω_i)/τ,
// where ω_cmd depends on (p, v, R, Ω) only, so d = −1/τ there.  The 18
// states (p, v, R, Ω) of docs/model.md §2 have none: without motor states
// d = 0, fi ≡ 0 and ARK4(3)6L runs as its explicit table alone.
void implicit_diagonal(const ClosedLoop& loop, N_Vector d) {
  N_VConst(0.0, d);
  if (!loop.has_motors()) return;
  double* dv = N_VGetArrayPointer(d);
  for (int i = kStateSize; i < kMotorStateSize; ++i) dv[i] = -1.0 / loop.motor_time_constant();
}

// ARKStepGetReturnFlagName returns a malloc'ed string the caller must free.
std::string flag_name(int flag) {
  char* name = ARKStepGetReturnFlagName(flag);
  std::string out = name ? name : "ARK_UNKNOWN_FLAG";
  std::free(name);
  return out;
}

struct BandMatrixGuard {
  SUNMatrix m = nullptr;
  ~BandMatrixGuard() {
    if (m) SUNMatDestroy(m);
  }
};
struct BandSolverGuard {
  SUNLinearSolver s = nullptr;
  ~BandSolverGuard() {
    if (s) SUNLinSolFree(s);
  }
};

// What the three callbacks share: the field's callback data and the
// implicit entries (index i with d_i ≠ 0, and d_i).
struct ImexData {
  sundials::CallbackData* field = nullptr;
  std::vector<sunindextype> index;
  std::vector<double> rate;
};

// fe = f − d ⊙ y: one closed-loop field evaluation (counted by the field,
// purpose integration), its implicit entries taken out.
int explicit_callback(realtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* data = static_cast<ImexData*>(user_data);
  const int flag = sundials::field_callback(t, y, ydot, data->field);
  if (flag != 0) return flag;
  const double* yv = N_VGetArrayPointer(y);
  double* dv = N_VGetArrayPointer(ydot);
  for (std::size_t k = 0; k < data->index.size(); ++k) dv[data->index[k]] -= data->rate[k] * yv[data->index[k]];
  return 0;
}

// fi = d ⊙ y: no field evaluation (exact zeros outside the implicit entries).
int implicit_callback(realtype /*t*/, N_Vector y, N_Vector ydot, void* user_data) {
  auto* data = static_cast<ImexData*>(user_data);
  N_VConst(0.0, ydot);
  const double* yv = N_VGetArrayPointer(y);
  double* dv = N_VGetArrayPointer(ydot);
  for (std::size_t k = 0; k < data->index.size(); ++k) dv[data->index[k]] = data->rate[k] * yv[data->index[k]];
  return 0;
}

// ∂fi/∂y = diag(d), by hand: ARKLS then forms I − γ diag(d), diagonal, which
// the zero-bandwidth band solver factors and solves entry by entry.
int jacobian_callback(realtype /*t*/, N_Vector /*y*/, N_Vector /*fy*/, SUNMatrix J, void* user_data,
                      N_Vector /*tmp1*/, N_Vector /*tmp2*/, N_Vector /*tmp3*/) {
  auto* data = static_cast<ImexData*>(user_data);
  SUNMatZero(J);
  for (std::size_t k = 0; k < data->index.size(); ++k)
    SM_ELEMENT_B(J, data->index[k], data->index[k]) = data->rate[k];
  return 0;
}

class ArkodeImexStepper final : public sundials::SundialsStepper {
 public:
  // `diagonal`: d given (ArkodeImexIntegrator::run_with_diagonal); null: the closed loop's.
  ArkodeImexStepper(double fixed_step, const std::vector<double>* diagonal)
      : SundialsStepper(false), fixed_step_(fixed_step), diagonal_(diagonal) {}
  ~ArkodeImexStepper() override {
    if (mem_) ARKStepFree(&mem_);
  }

 protected:
  void create(double t, N_Vector y) override {
    const RunSettings& settings = *settings_;
    const sunindextype n = N_VGetLength(y);
    {
      sundials::VectorGuard d;
      d.v = N_VClone(y);
      if (!d.v) throw std::runtime_error("N_VClone failed");
      double* dv = N_VGetArrayPointer(d.v);
      if (diagonal_) {
        if (static_cast<sunindextype>(diagonal_->size()) != n)
          throw std::invalid_argument("arkode-imex: the diagonal has " + std::to_string(diagonal_->size()) +
                                      " entries for " + std::to_string(n) + " states");
        std::copy(diagonal_->begin(), diagonal_->end(), dv);
      } else {
        implicit_diagonal(data_.field->loop(), d.v);
      }
      imex_.field = &data_;
      for (sunindextype i = 0; i < n; ++i) {
        if (dv[i] == 0.0) continue;
        imex_.index.push_back(i);
        imex_.rate.push_back(dv[i]);
      }
    }
    // d = 0 (no implicit entry): fi ≡ 0, and ARKStep runs the pair's
    // explicit table alone (fi = NULL), so no Newton iteration or linear
    // solve is spent on a zero implicit part: the same method, to round-off,
    // at the cost of its explicit stages only.
    implicit_ = !imex_.index.empty();
    mem_ = ARKStepCreate(explicit_callback, implicit_ ? implicit_callback : nullptr, t, y, context_.ctx);
    if (!mem_) throw std::runtime_error("ARKStepCreate failed");
    check(ARKStepSetErrHandlerFn(mem_, sundials::error_callback, &data_), "ARKStepSetErrHandlerFn");
    check(ARKStepSetUserData(mem_, &imex_), "ARKStepSetUserData");
    check(ARKStepSStolerances(mem_, settings.rtol, settings.atol), "ARKStepSStolerances");
    check(ARKStepSetMaxNumSteps(mem_, -1), "ARKStepSetMaxNumSteps");
    check(ARKStepSetTableNum(mem_, implicit_ ? ARKODE_ARK436L2SA_DIRK_6_3_4 : ARKODE_DIRK_NONE,
                             ARKODE_ARK436L2SA_ERK_6_3_4),
          "ARKStepSetTableNum");
    if (implicit_) {
      A_.m = SUNBandMatrix(n, 0, 0, context_.ctx);
      LS_.s = A_.m ? SUNLinSol_Band(y, A_.m, context_.ctx) : nullptr;
      if (!A_.m || !LS_.s) throw std::runtime_error("band linear solver allocation failed");
      check(ARKStepSetLinearSolver(mem_, LS_.s, A_.m), "ARKStepSetLinearSolver");
      check(ARKStepSetJacFn(mem_, jacobian_callback), "ARKStepSetJacFn");
      // fi is linear with a constant Jacobian: one Newton iteration per
      // implicit stage, no convergence test.
      check(ARKStepSetLinear(mem_, 0), "ARKStepSetLinear");
    }
    // The cubic Hermite interpolant, as arkode-erk's (outputs and event location).
    check(ARKStepSetInterpolantDegree(mem_, 3), "ARKStepSetInterpolantDegree");
    if (fixed_step_ > 0.0) check(ARKStepSetFixedStep(mem_, fixed_step_), "ARKStepSetFixedStep");
  }
  // ARKStepReInit resets the counters and the step-size history and keeps
  // the options (tables, linear solver, fixed step).
  int reinit(double t, N_Vector y) override {
    return ARKStepReInit(mem_, explicit_callback, implicit_ ? implicit_callback : nullptr, t, y);
  }
  int set_stop_time(double t) override { return ARKStepSetStopTime(mem_, t); }
  int one_step(double t_out, N_Vector y, double* t_ret) override {
    realtype tr = 0.0;
    const int flag = ARKStepEvolve(mem_, t_out, y, &tr, ARK_ONE_STEP);
    *t_ret = tr;
    return flag;
  }
  int dky(double t, N_Vector out) override { return ARKStepGetDky(mem_, t, 0, out); }
  double current_time() override {
    realtype t = 0.0;
    if (mem_) ARKStepGetCurrentTime(mem_, &t);
    return t;
  }
  // The solver's own counts (steps and field evaluations are the driver's
  // and the field's).  One direct solve per Newton iteration, so
  // newton_iterations is also the number of linear solves; jacobian_evals
  // are calls of the hand-written diag(d), which evaluate no field, and
  // rhs_evals_jacobian (difference quotients) stays 0.
  void harvest(Counters& into) override {
    long v = 0;
    if (ARKStepGetNumErrTestFails(mem_, &v) == ARK_SUCCESS) into.error_test_failures += v;
    if (ARKStepGetNumNonlinSolvIters(mem_, &v) == ARK_SUCCESS) into.newton_iterations += v;
    if (ARKStepGetNumNonlinSolvConvFails(mem_, &v) == ARK_SUCCESS) into.nonlinear_conv_failures += v;
    if (ARKStepGetNumJacEvals(mem_, &v) == ARK_SUCCESS) into.jacobian_evals += v;
    if (ARKStepGetNumLinRhsEvals(mem_, &v) == ARK_SUCCESS) into.rhs_evals_jacobian += v;
  }
  std::string flag_name(int flag) override { return quadbench::flag_name(flag); }

 private:
  bool implicit_ = false;  // some d_i ≠ 0: the IMEX pair; otherwise its explicit table alone
  double fixed_step_;  // > 0: ARKStepSetFixedStep
  const std::vector<double>* diagonal_;
  void* mem_ = nullptr;
  ImexData imex_;
  BandMatrixGuard A_;
  BandSolverGuard LS_;
};

}  // namespace

RunResult ArkodeImexIntegrator::run(const ClosedLoop& loop, const RunSettings& settings) const {
  return run_with(loop, settings, 0.0, nullptr);
}

RunResult ArkodeImexIntegrator::run_fixed_step(const ClosedLoop& loop, const RunSettings& settings) const {
  if (!(settings.dt > 0.0)) throw std::invalid_argument(name_ + " at a fixed step: dt must be > 0");
  return run_with(loop, settings, settings.dt, nullptr);
}

RunResult ArkodeImexIntegrator::run_with_diagonal(const ClosedLoop& loop, const RunSettings& settings,
                                                  const std::vector<double>& d, double fixed_step) const {
  return run_with(loop, settings, fixed_step, &d);
}

RunResult ArkodeImexIntegrator::run_with(const ClosedLoop& loop, const RunSettings& settings, double fixed_step,
                                         const std::vector<double>* diagonal) const {
  if (!(settings.rtol > 0.0) || !(settings.atol > 0.0) || !(settings.t_final > settings.t0)) {
    throw std::invalid_argument("ARKODE: rtol, atol must be > 0 and t_final > t0");
  }
  if (settings.project) {
    throw std::invalid_argument(name_ + " has no projection option; CVODE BDF has (--project)");
  }
  ArkodeImexStepper stepper(fixed_step, diagonal);
  return integrate(loop, settings, stepper, name_);
}

}  // namespace quadbench
