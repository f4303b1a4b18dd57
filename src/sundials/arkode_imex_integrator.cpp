// arkode-imex: SUNDIALS ARKODE ARKStep with the additive pair ARK4(3)6L[2]SA
// (sundials/cvode_integrator.hpp; docs/model.md §5, docs/integrators.md).
#include "sundials/cvode_integrator.hpp"
#include "sundials/sundials_driver.hpp"
#include "sim/driver.hpp"

#include <arkode/arkode_arkstep.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

namespace quadbench {
namespace {

// The implicit entries of the closed loop's flat field y' = f(t, y)
// (docs/model.md §5): the entries i whose rate is a relaxation,
// f_i(t, y) = d_i·y_i + g_i(t, y without the implicit entries), with a
// constant, stiff d_i < 0; d_i = 0 marks every other entry.  The one place
// the method asks the closed loop which entries those are.  Contract: d has
// the length of the flat state and is constant between restarts.
// The motor lag of docs/model.md §15 is the one such part: with motor states
// (τ > 0, the packing's entries 18..21 after Ω) ω̇_i = (ω_cmd,i − ω_i)/τ,
// where ω_cmd depends on (t, p, v, R, Ω) only, so d = −1/τ there.  The 18
// states (p, v, R, Ω) of docs/model.md §2 have none: without motor states
// d = 0 and ARK4(3)6L runs as its explicit table alone.
void implicit_diagonal(const ClosedLoop& loop, N_Vector d) {
  N_VConst(0.0, d);
  if (!loop.has_motors()) return;
  double* dv = N_VGetArrayPointer(d);
  for (int i = kStateSize; i < kMotorStateSize; ++i) dv[i] = -1.0 / loop.motor_time_constant();
}

// ARKStepGetReturnFlagName returns a malloc'ed string the caller must free.
std::string ark_flag_name(int flag) {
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

// What the three callbacks share: the field's callback data, the implicit
// entries (index i with d_i ≠ 0, and d_i) and a vector for fi's field.
struct ImexData {
  sundials::CallbackData* field = nullptr;
  std::vector<sunindextype> index;
  std::vector<double> rate;
  N_Vector whole = nullptr;
};

// The split (docs/model.md §5): the implicit entries' whole rates f_i are
// fi, every other entry's rate is fe.  The relaxation's forcing g_i (the
// motors' ω_cmd/τ) must be implicit with its decay: left explicit
// (fi = d ⊙ y alone), the pair's explicit weights, which are not its last
// explicit stage's, leave an error of order (h/τ)·h in ω in every step,
// and the steps shrink as τ does.
//
// fe: one closed-loop field evaluation (counted by the field), the
// implicit entries zeroed.
int explicit_callback(realtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* data = static_cast<ImexData*>(user_data);
  const int flag = sundials::field_callback(t, y, ydot, data->field);
  if (flag != 0) return flag;
  double* dv = N_VGetArrayPointer(ydot);
  for (const sunindextype i : data->index) dv[i] = 0.0;
  return 0;
}

// fi: one closed-loop field evaluation (counted by the field), the
// implicit entries' rates kept, every other entry 0.
int implicit_callback(realtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* data = static_cast<ImexData*>(user_data);
  const int flag = sundials::field_callback(t, y, data->whole, data->field);
  if (flag != 0) return flag;
  N_VConst(0.0, ydot);
  const double* wv = N_VGetArrayPointer(data->whole);
  double* dv = N_VGetArrayPointer(ydot);
  for (const sunindextype i : data->index) dv[i] = wv[i];
  return 0;
}

// The Newton matrix's Jacobian diag(d), by hand: ∂fi_i/∂y_i = d_i exactly
// (g_i does not depend on the implicit entries).  fi's dependence on the
// other entries is left out, which costs nothing: fi is 0 on them, so each
// stage's explicit entries are its explicit data, which the predictor
// (ARKStepSetPredictorMethod 5) already holds, and the stage equation for
// the implicit entries is then linear in them with the matrix I − γ diag(d).
// Diagonal: the zero-bandwidth band solver solves it entry by entry.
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
  explicit ArkodeImexStepper(double fixed_step) : SundialsStepper(false), fixed_step_(fixed_step) {}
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
      implicit_diagonal(data_.field->loop(), d.v);
      const double* dv = N_VGetArrayPointer(d.v);
      imex_.field = &data_;
      for (sunindextype i = 0; i < n; ++i) {
        if (dv[i] == 0.0) continue;
        imex_.index.push_back(i);
        imex_.rate.push_back(dv[i]);
      }
    }
    // d = 0 (no implicit entry): ARKStep runs the pair's explicit table
    // alone (fi = NULL): no Newton iteration or linear solve, and one field
    // evaluation per stage.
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
      // The stage equation is linear in the unknowns from the predictor
      // on (jacobian_callback), with a constant matrix: one Newton
      // iteration per implicit stage, no convergence test.
      check(ARKStepSetLinear(mem_, 0), "ARKStepSetLinear");
      check(ARKStepSetPredictorMethod(mem_, 5), "ARKStepSetPredictorMethod");
      // fi at a solved stage from the solve itself (z = data + γ fi(z)),
      // not from another field evaluation.
      check(ARKStepSetDeduceImplicitRhs(mem_, SUNTRUE), "ARKStepSetDeduceImplicitRhs");
      whole_.v = N_VClone(y);
      if (!whole_.v) throw std::runtime_error("N_VClone failed");
      imex_.whole = whole_.v;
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
  std::string flag_name(int flag) override { return ark_flag_name(flag); }

 private:
  bool implicit_ = false;  // some d_i ≠ 0: the IMEX pair; otherwise its explicit table alone
  double fixed_step_;  // > 0: ARKStepSetFixedStep
  void* mem_ = nullptr;
  ImexData imex_;
  sundials::VectorGuard whole_;
  BandMatrixGuard A_;
  BandSolverGuard LS_;
};

}  // namespace

RunResult ArkodeImexIntegrator::run(const ClosedLoop& loop, const RunSettings& settings) const {
  return run_with(loop, settings, 0.0);
}

RunResult ArkodeImexIntegrator::run_fixed_step(const ClosedLoop& loop, const RunSettings& settings) const {
  if (!(settings.dt > 0.0)) throw std::invalid_argument(name_ + " at a fixed step: dt must be > 0");
  return run_with(loop, settings, settings.dt);
}

RunResult ArkodeImexIntegrator::run_with(const ClosedLoop& loop, const RunSettings& settings,
                                         double fixed_step) const {
  if (!(settings.rtol > 0.0) || !(settings.atol > 0.0) || !(settings.t_final > settings.t0)) {
    throw std::invalid_argument("ARKODE: rtol, atol must be > 0 and t_final > t0");
  }
  if (settings.project) {
    throw std::invalid_argument(name_ + " has no projection option; CVODE BDF has (--project)");
  }
  ArkodeImexStepper stepper(fixed_step);
  return integrate(loop, settings, stepper, name_);
}

}  // namespace quadbench
