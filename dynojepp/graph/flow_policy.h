// The information-flow configurations of DynoJEPP (paper Sec. VII, DESIGN §2)
// and the rule that turns a factor into a directed one when it is added.
//
//   undirected   every factor is ordinary; information flows both ways.
//   directed     DynoJEPP: a factor owned by module M reads, but never
//                pulls on, the blocks of other modules (they are its sources).
//                With the factors of Fig. 5 this is estimation -> prediction
//                -> planning.
//   decoupled    the baseline: the same directed graph, solved in two stages
//                (estimation alone, then prediction + planning with the
//                estimate held constant).
//   cooperative  C-DynoJEPP: `directed`, plus dynamic obstacle factors owned
//                by prediction that read the planned poses (planning ->
//                prediction), weighted by a cooperation weight.
//
// The factor graph (which factors exist, their covariances) is the same in
// every config except for the cooperative factors; only the directedness
// differs. That is the paper's fairness rule.
#ifndef DYNOJEPP_GRAPH_FLOW_POLICY_H_
#define DYNOJEPP_GRAPH_FLOW_POLICY_H_

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ceres/problem.h"
#include "dynojepp/graph/module.h"

namespace dynojepp {

enum class FlowConfig { kUndirected, kDirected, kDecoupled, kCooperative };

const char* FlowConfigName(FlowConfig config);
// "undirected", "directed", "decoupled", "cooperative"; nullopt otherwise.
std::optional<FlowConfig> ParseFlowConfig(const std::string& name);
// All four, in the order above.
std::vector<FlowConfig> AllFlowConfigs();

// The indices of the blocks that are sources for a factor owned by `owner`
// whose blocks belong to `block_modules`, under `config`.
std::vector<int> SourceBlocks(FlowConfig config,
                              Module owner,
                              const std::vector<Module>& block_modules);

// Returns an AddFactorFn that adds factors to `problem`, wrapping each one in a
// DirectedCostFunction when SourceBlocks() is not empty. `module_of` tells
// the module of a parameter block already in the problem.
AddFactorFn MakePolicyAdder(ceres::Problem* problem,
                            FlowConfig config,
                            std::function<Module(const double*)> module_of);

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_FLOW_POLICY_H_
