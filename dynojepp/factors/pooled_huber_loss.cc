#include "dynojepp/factors/pooled_huber_loss.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dynojepp {

void PooledHuberLoss::Evaluate(double s, double rho[3]) const {
  if (s > b_) {
    // Beyond the threshold: linear in r = sqrt(s) > 0. The first derivative
    // a / r is kept positive (at least the smallest normal double), as
    // Ceres keeps it.
    const double r = std::sqrt(s);
    rho[0] = 2.0 * a_ * r - b_;
    rho[1] = std::max(std::numeric_limits<double>::min(), a_ / r);
    rho[2] = -rho[1] / (2.0 * s);
  } else {
    rho[0] = s;
    rho[1] = 1.0;
    rho[2] = 0.0;
  }
}

}  // namespace dynojepp
