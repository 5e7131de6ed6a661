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

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ceres/problem.h"
#include "dynojepp/graph/directed_solver.h"
#include "dynojepp/graph/module.h"
#include "dynojepp/graph/window.h"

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

// The one way factors enter the joint problem: an AddFactorFn that adds each
// factor to `window` (which must already hold its blocks; their modules are
// read from the window's tags), made directed through solver.MakeDirected()
// over SourceBlocks() when that list is not empty, so that directed factors
// bind to the solver's source snapshot (the default kFrozenPerSolve policy
// needs it). `frame` is stored as the factors' tag. Window and solver must
// outlive the function.
AddFactorFn MakeFlowAddFactorFn(FlowConfig config,
                                const DirectedSolver* solver,
                                Window* window,
                                int64_t frame = -1);

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_FLOW_POLICY_H_
