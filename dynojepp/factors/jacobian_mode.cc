#include "dynojepp/factors/jacobian_mode.h"

#include <atomic>

namespace dynojepp {
namespace {

std::atomic<bool>& AnalyticFlag() {
  static std::atomic<bool> flag(true);
  return flag;
}

}  // namespace

void SetUseAnalyticJacobians(bool analytic) { AnalyticFlag() = analytic; }
bool UseAnalyticJacobians() { return AnalyticFlag(); }

}  // namespace dynojepp
