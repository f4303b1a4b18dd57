#include "sundials/cvode_integrator.hpp"
#include "sundials/sundials_driver.hpp"
#include "sim/driver.hpp"

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>

#include <chrono>
#include <cstdlib>
#include <stdexcept>

namespace quadbench {
namespace {

// ERKStepGetReturnFlagName returns a malloc'ed string the caller must free.
std::string erk_flag_name(int flag) {
  char* name = ERKStepGetReturnFlagName(flag);
  std::string out = name ? name : "ARK_UNKNOWN_FLAG";
  std::free(name);
  return out;
}

class ArkodeErkStepper final : public sundials::SundialsStepper {
 public:
  ArkodeErkStepper() : SundialsStepper(false) {}
  ~ArkodeErkStepper() override {
    if (mem_) ERKStepFree(&mem_);
  }

 protected:
  void create(double t, N_Vector y) override {
    const RunSettings& settings = *settings_;
    mem_ = ERKStepCreate(sundials::field_callback, t, y, context_.ctx);
    if (!mem_) throw std::runtime_error("ERKStepCreate failed");
    check(ERKStepSetErrHandlerFn(mem_, sundials::error_callback, &data_), "ERKStepSetErrHandlerFn");
    check(ERKStepSetUserData(mem_, &data_), "ERKStepSetUserData");
    check(ERKStepSStolerances(mem_, settings.rtol, settings.atol), "ERKStepSStolerances");
    check(ERKStepSetMaxNumSteps(mem_, -1), "ERKStepSetMaxNumSteps");
    check(ERKStepSetTableNum(mem_, ARKODE_DORMAND_PRINCE_7_4_5), "ERKStepSetTableNum");
    // A cubic Hermite interpolant for outputs and event location: the
    // default higher degree costs extra field evaluations per query
    // (bench/FIELD_SPEEDUP.md, 'sundials/arkode_integrator.cpp').
    check(ERKStepSetInterpolantDegree(mem_, 3), "ERKStepSetInterpolantDegree");
  }
  // ERKStepReInit resets the counters and the step-size history, like CVodeReInit.
  int reinit(double t, N_Vector y) override { return ERKStepReInit(mem_, sundials::field_callback, t, y); }
  int set_stop_time(double t) override { return ERKStepSetStopTime(mem_, t); }
  int one_step(double t_out, N_Vector y, double* t_ret) override {
    realtype tr = 0.0;
    const int flag = ERKStepEvolve(mem_, t_out, y, &tr, ARK_ONE_STEP);
    *t_ret = tr;
    return flag;
  }
  int dky(double t, N_Vector out) override { return ERKStepGetDky(mem_, t, 0, out); }
  double current_time() override {
    realtype t = 0.0;
    if (mem_) ERKStepGetCurrentTime(mem_, &t);
    return t;
  }
  void harvest(Counters& into) override {
    long v = 0;
    if (ERKStepGetNumErrTestFails(mem_, &v) == ARK_SUCCESS) into.error_test_failures += v;
  }
  std::string flag_name(int flag) override { return erk_flag_name(flag); }

 private:
  void* mem_ = nullptr;
};

}  // namespace

RunResult ArkodeErkIntegrator::run(const ClosedLoop& loop, const RunSettings& settings) const {
  if (!(settings.rtol > 0.0) || !(settings.atol > 0.0) || !(settings.t_final > settings.t0)) {
    throw std::invalid_argument("ARKODE: rtol, atol must be > 0 and t_final > t0");
  }
  if (settings.project) {
    throw std::invalid_argument(name_ + " has no projection option; CVODE BDF has (--project)");
  }
  ArkodeErkStepper stepper;
  return integrate(loop, settings, stepper, name_);
}

}  // namespace quadbench
