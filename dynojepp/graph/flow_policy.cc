#include "dynojepp/graph/flow_policy.h"

#include <utility>


namespace dynojepp {

const char* FlowConfigName(FlowConfig config) {
  switch (config) {
    case FlowConfig::kUndirected:
      return "undirected";
    case FlowConfig::kDirected:
      return "directed";
    case FlowConfig::kDecoupled:
      return "decoupled";
    case FlowConfig::kCooperative:
      return "cooperative";
  }
  return "unknown";
}

std::optional<FlowConfig> ParseFlowConfig(const std::string& name) {
  for (FlowConfig c : AllFlowConfigs()) {
    if (name == FlowConfigName(c)) return c;
  }
  return std::nullopt;
}

std::vector<FlowConfig> AllFlowConfigs() {
  return {FlowConfig::kUndirected,
          FlowConfig::kDirected,
          FlowConfig::kDecoupled,
          FlowConfig::kCooperative};
}

std::vector<int> SourceBlocks(FlowConfig config,
                              Module owner,
                              const std::vector<Module>& block_modules) {
  std::vector<int> sources;
  if (config == FlowConfig::kUndirected) return sources;
  for (int i = 0; i < static_cast<int>(block_modules.size()); ++i) {
    if (block_modules[i] != owner) sources.push_back(i);
  }
  return sources;
}

AddFactorFn MakeFlowAddFactorFn(FlowConfig config,
                                const DirectedSolver* solver,
                                Window* window,
                                int64_t frame) {
  return [config, solver, window, frame](Module owner,
                                         ceres::CostFunction* cost,
                                         ceres::LossFunction* loss,
                                         const std::vector<double*>& blocks) {
    std::vector<Module> modules;
    modules.reserve(blocks.size());
    for (const double* b : blocks) {
      const BlockInfo* info = window->FindByData(b);
      // An unknown block makes Window::AddFactor reject the factor.
      modules.push_back(info ? info->module : owner);
    }
    std::vector<int> sources = SourceBlocks(config, owner, modules);
    if (!sources.empty()) cost = solver->MakeDirected(cost, std::move(sources));
    return window->AddFactor(owner, cost, loss, blocks, frame);
  };
}

}  // namespace dynojepp
