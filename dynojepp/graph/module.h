// The three modules of DynoJEPP (paper Sec. V, Fig. 5) and the one way every
// factor enters a problem.
//
// Every parameter block belongs to one module and every factor is *owned* by
// one module. The flow policy (graph/flow_policy.h) decides, when a factor is
// added, which of its blocks are sources: under `directed`, the blocks that
// belong to another module than the factor's owner. Examples: a planning motion
// model touching the estimated pose X_k (source); a prediction smoothing factor
// touching estimated motions H_{k-1}, H_k (sources); a dynamic obstacle factor
// (planning) touching predicted motions (sources); the cooperative counterpart
// (owned by prediction) touching planned poses (sources). Factor builders
// therefore never wrap factors themselves: they call an AddFactorFn.
#ifndef DYNOJEPP_GRAPH_MODULE_H_
#define DYNOJEPP_GRAPH_MODULE_H_

#include <functional>
#include <vector>

#include "ceres/problem.h"

namespace dynojepp {

enum class Module { kEstimation = 0, kPrediction = 1, kPlanning = 2 };

inline const char* ModuleName(Module m) {
  switch (m) {
    case Module::kEstimation:
      return "estimation";
    case Module::kPrediction:
      return "prediction";
    case Module::kPlanning:
      return "planning";
  }
  return "unknown";
}

// Adds `cost` (with optional `loss`) over `blocks` as a factor owned by
// `owner`; returns the residual block id. Ownership of cost and loss passes to
// the callee.
using AddFactorFn =
    std::function<ceres::ResidualBlockId(Module owner,
                                         ceres::CostFunction* cost,
                                         ceres::LossFunction* loss,
                                         const std::vector<double*>& blocks)>;

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_MODULE_H_
