#include "sundials/cvode_integrator.hpp"

#include "sundials/sundials_driver.hpp"
#include "sundials/version.hpp"
#include "lie/so3.hpp"
#include "sim/driver.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_proj.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_config.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <chrono>
#include <cstdlib>
#include <stdexcept>

namespace quadbench {

std::string sundials_version() { return SUNDIALS_VERSION; }

namespace {

using sundials::CallbackData;
using sundials::state_of;

struct MatrixGuard {
  SUNMatrix m = nullptr;
  ~MatrixGuard() {
    if (m) SUNMatDestroy(m);
  }
};
struct LinearSolverGuard {
  SUNLinearSolver s = nullptr;
  ~LinearSolverGuard() {
    if (s) SUNLinSolFree(s);
  }
};
struct NonlinearSolverGuard {
  SUNNonlinearSolver s = nullptr;
  ~NonlinearSolverGuard() {
    if (s) SUNNonlinSolFree(s);
  }
};

// Projection onto SO(3) (docs/model.md §5 "cvode-bdf + project"): the polar factor
// of R, the nearest rotation in the Frobenius norm.
int projection_callback(realtype /*t*/, N_Vector ycur, N_Vector corr, realtype /*eps*/,
                        N_Vector /*err*/, void* user_data) {
  auto* data = static_cast<CallbackData*>(user_data);
  try {
    const State x = state_of(ycur);
    const Mat3 Rp = lie::project_to_so3(x.R);
    N_VConst(0.0, corr);  // only R's entries move (18 or 22 numbers)
    double* c = N_VGetArrayPointer(corr);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) c[6 + 3 * i + j] = Rp(i, j) - x.R(i, j);
    return 0;
  } catch (...) {
    data->error = std::current_exception();
    return -1;
  }
}

// CVodeGetReturnFlagName returns a malloc'ed string the caller must free.
std::string cvode_flag_name(int flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string out = name ? name : "CV_UNKNOWN_FLAG";
  std::free(name);
  return out;
}

// CVodeReInit resets CVODE's counters; the stepper folds them into ours first.
void harvest(void* mem, bool newton, Counters& into) {
  long v = 0;
  if (CVodeGetNumErrTestFails(mem, &v) == CV_SUCCESS) into.error_test_failures += v;
  if (CVodeGetNumNonlinSolvIters(mem, &v) == CV_SUCCESS) into.newton_iterations += v;
  if (CVodeGetNumNonlinSolvConvFails(mem, &v) == CV_SUCCESS) into.nonlinear_conv_failures += v;
  if (newton) {
    if (CVodeGetNumJacEvals(mem, &v) == CV_SUCCESS) into.jacobian_evals += v;
    if (CVodeGetNumLinRhsEvals(mem, &v) == CV_SUCCESS) into.rhs_evals_jacobian += v;
  }
  if (CVodeGetNumProjEvals(mem, &v) == CV_SUCCESS) into.projections += v;
}

class CvodeStepper final : public sundials::SundialsStepper {
 public:
  CvodeStepper(bool bdf, const RunSettings& settings)
      : SundialsStepper(settings.project), bdf_(bdf) {}
  ~CvodeStepper() override {
    if (mem_) CVodeFree(&mem_);
  }

 protected:
  void create(double t, N_Vector y) override {
    const RunSettings& settings = *settings_;
    mem_ = CVodeCreate(bdf_ ? CV_BDF : CV_ADAMS, context_.ctx);
    if (!mem_) throw std::runtime_error("CVodeCreate failed");
    check(CVodeSetErrHandlerFn(mem_, sundials::error_callback, &data_), "CVodeSetErrHandlerFn");
    check(CVodeInit(mem_, sundials::field_callback, t, y), "CVodeInit");
    check(CVodeSetUserData(mem_, &data_), "CVodeSetUserData");
    check(CVodeSStolerances(mem_, settings.rtol, settings.atol), "CVodeSStolerances");
    // One step per call: the driver's own budget bounds the steps.
    check(CVodeSetMaxNumSteps(mem_, -1), "CVodeSetMaxNumSteps");
    // BDF: Newton with a dense direct solver (difference-quotient Jacobian).
    // Adams: fixed-point iteration, the usual choice for non-stiff problems.
    if (bdf_) {
      const sunindextype n = NV_LENGTH_S(y);  // 18, or 22 with motor states
      A_.m = SUNDenseMatrix(n, n, context_.ctx);
      LS_.s = SUNLinSol_Dense(y, A_.m, context_.ctx);
      if (!A_.m || !LS_.s) throw std::runtime_error("dense linear solver allocation failed");
      check(CVodeSetLinearSolver(mem_, LS_.s, A_.m), "CVodeSetLinearSolver");
    } else {
      NLS_.s = SUNNonlinSol_FixedPoint(y, 0, context_.ctx);
      if (!NLS_.s) throw std::runtime_error("fixed-point solver allocation failed");
      check(CVodeSetNonlinearSolver(mem_, NLS_.s), "CVodeSetNonlinearSolver");
    }
    if (settings.project) {
      check(CVodeSetProjFn(mem_, projection_callback), "CVodeSetProjFn");
      // Only the solution is projected, not the local error estimate.
      check(CVodeSetProjErrEst(mem_, SUNFALSE), "CVodeSetProjErrEst");
    }
  }
  int reinit(double t, N_Vector y) override { return CVodeReInit(mem_, t, y); }
  int set_stop_time(double t) override { return CVodeSetStopTime(mem_, t); }
  int one_step(double t_out, N_Vector y, double* t_ret) override {
    realtype tr = 0.0;
    const int flag = CVode(mem_, t_out, y, &tr, CV_ONE_STEP);
    *t_ret = tr;
    return flag;
  }
  int dky(double t, N_Vector out) override { return CVodeGetDky(mem_, t, 0, out); }
  double current_time() override {
    realtype t = 0.0;
    if (mem_) CVodeGetCurrentTime(mem_, &t);
    return t;
  }
  void harvest(Counters& into) override { quadbench::harvest(mem_, bdf_, into); }
  std::string flag_name(int flag) override { return cvode_flag_name(flag); }

 private:
  bool bdf_;
  void* mem_ = nullptr;
  MatrixGuard A_;
  LinearSolverGuard LS_;
  NonlinearSolverGuard NLS_;
};

}  // namespace

RunResult CvodeIntegrator::run(const ClosedLoop& loop, const RunSettings& settings) const {
  const bool bdf = method_ == Method::bdf;
  if (!(settings.rtol > 0.0) || !(settings.atol > 0.0) || !(settings.t_final > settings.t0)) {
    throw std::invalid_argument("CVODE: rtol, atol must be > 0 and t_final > t0");
  }
  if (settings.project && !bdf) {
    throw std::invalid_argument(
        "CVODE supports projection (CVodeSetProjFn) with BDF only (" + name_ + " is Adams)");
  }
  CvodeStepper stepper(bdf, settings);
  return integrate(loop, settings, stepper, name_);
}

}  // namespace quadbench
