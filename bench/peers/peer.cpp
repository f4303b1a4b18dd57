#include "peers/peer.hpp"

#include "sim/driver.hpp"

#include <sstream>
#include <stdexcept>

namespace quadbench::peers {

bool FlatField::eval(double t, const double* y, double* dydt) const {
  const State x = unpack(Eigen::Map<const FlatState>(y));
  Eigen::Map<FlatState> out(dydt);
  out = flat_derivative(x, field_(t, x));
  if (!out.allFinite()) {
    std::ostringstream s;
    s << "nonfinite: the closed-loop field returned NaN/Inf at t = " << t;
    reason_ = s.str();
    return false;
  }
  return true;
}

RunResult run_peer(const std::string& name, const ClosedLoop& loop, const RunSettings& settings,
                   Stepper& stepper) {
  if (settings.events != EventHandling::located)
    throw std::invalid_argument(name + ": peers integrate with located events only");
  return integrate(loop, settings, stepper, name);
}

const PeerInfo& find_peer(const std::string& name) {
  for (const auto& p : peer_registry())
    if (p.name == name) return p;
  std::ostringstream msg;
  msg << "unknown peer '" << name << "'; valid names:";
  for (const auto& p : peer_registry()) msg << ' ' << p.name;
  throw std::invalid_argument(msg.str());
}

}  // namespace quadbench::peers
