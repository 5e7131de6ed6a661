#include "dynojepp/graph/window.h"

#include <algorithm>
#include <cstdint>
#include <functional>
#include <iterator>
#include <limits>
#include <sstream>
#include <type_traits>
#include <typeinfo>
#include <unordered_set>
#include <utility>

#include "dynojepp/graph/directed_cost_function.h"
#include "dynojepp/graph/small_object_pool.h"

namespace dynojepp {

// by_owner_ has one slot per module.
static_assert(static_cast<int>(Module::kEstimation) == 0 &&
              static_cast<int>(Module::kPrediction) == 1 &&
              static_cast<int>(Module::kPlanning) == 2);
// AddFactor tests a cost's exact type instead of a dynamic_cast.
static_assert(std::is_final_v<DirectedCostFunction>);

std::string KeyToString(const Key& key) {
  std::ostringstream s;
  s << key.symbol << "(" << key.i << "," << key.j << ")";
  return s.str();
}

namespace {

// Removes entry `index` of a program-order list as Ceres removes a block
// from its program (ProblemImpl::DeleteBlockInVector): the last entry moves
// into its place. `index_of(entry)` points to an entry's stored index.
template <typename T, typename IndexOf>
void EraseAsCeres(std::vector<T>* order, size_t index, IndexOf index_of) {
  const T moved = order->back();
  const bool last = index + 1 == order->size();
  (*order)[index] = moved;
  order->pop_back();
  if (!last) *index_of(moved) = index;
}

}  // namespace

void Window::Block::FreeStorage::operator()(double* p) const noexcept {
  SmallObjectDeallocate(p, bytes);
}

Window::Window() {
  ceres::Problem::Options options;
  options.enable_fast_removal = true;
  // The window owns the costs and losses (OwnedFactor).
  options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(options);
}

Window::~Window() {
  // The problem's residual blocks first, then the costs they point to.
  problem_.reset();
}

double* Window::AddBlock(const Key& key,
                         Module module,
                         int64_t frame,
                         int size,
                         const double* init,
                         const ceres::Manifold* manifold) {
  if (size <= 0 || init == nullptr || Has(key)) return nullptr;
  if (manifold != nullptr && manifold->AmbientSize() != size) return nullptr;
  Block block;
  const std::size_t bytes = sizeof(double) * static_cast<std::size_t>(size);
  block.storage = std::unique_ptr<double[], Block::FreeStorage>(
      static_cast<double*>(SmallObjectAllocate(bytes)),
      Block::FreeStorage{bytes});
  std::copy(init, init + size, block.storage.get());
  block.info.key = key;
  block.info.module = module;
  block.info.frame = frame;
  block.info.size = size;
  block.info.tangent_size = manifold ? manifold->TangentSize() : size;
  block.info.manifold = manifold;
  block.info.data = block.storage.get();
  double* data = block.info.data;
  problem_->AddParameterBlock(
      data, size, const_cast<ceres::Manifold*>(manifold));
  AppendToProgramOrder(&block);
  Block* added = &blocks_.emplace(key, std::move(block)).first->second;
  block_of_data_[data] = added;
  block_of_key_[key] = added;
  max_owned_size_ = std::max(max_owned_size_, size);
  block_list_valid_ = false;
  return data;
}

double* Window::AddExternalBlock(const Key& key,
                                 Module module,
                                 int64_t frame,
                                 int size,
                                 double* data,
                                 const ceres::Manifold* manifold) {
  if (size <= 0 || data == nullptr || Has(key) || OverlapsABlock(data, size)) {
    return nullptr;
  }
  if (manifold != nullptr && manifold->AmbientSize() != size) return nullptr;
  Block block;
  block.info.key = key;
  block.info.module = module;
  block.info.frame = frame;
  block.info.size = size;
  block.info.tangent_size = manifold ? manifold->TangentSize() : size;
  block.info.manifold = manifold;
  block.info.data = data;
  problem_->AddParameterBlock(
      data, size, const_cast<ceres::Manifold*>(manifold));
  AppendToProgramOrder(&block);
  Block* added = &blocks_.emplace(key, std::move(block)).first->second;
  block_of_data_[data] = added;
  block_of_key_[key] = added;
  external_extent_.emplace(data, size);
  block_list_valid_ = false;
  return data;
}

bool Window::RemoveBlock(const Key& key) {
  auto it = blocks_.find(key);
  if (it == blocks_.end()) return false;
  double* data = it->second.info.data;
  // Remove the touching factors one by one in insertion order before the
  // block: Problem::RemoveParameterBlock would remove them in the hash order
  // of the block's residual set (enable_fast_removal), i.e. by address, and
  // each removal moves the program's last residual block into the freed
  // slot, so the residual order of every later solve (and the order in which
  // the costs are freed, hence later heap addresses) would depend on the
  // memory layout.
  for (ceres::ResidualBlockId id : FactorsOf(key)) RemoveFactor(id);
  // Factors unknown to the window (added to the problem directly) are still
  // removed by Ceres, in its order.
  problem_->RemoveParameterBlock(data);
  EraseAsCeres(&program_order_, it->second.program_index, [&](double* moved) {
    return &block_of_data_.at(moved)->program_index;
  });
  block_of_data_.erase(data);
  block_of_key_.erase(key);
  if (!it->second.storage) external_extent_.erase(data);
  blocks_.erase(it);
  block_list_valid_ = false;
  return true;
}

void Window::AppendToProgramOrder(Block* block) {
  block->program_index = program_order_.size();
  program_order_.push_back(block->info.data);
}

bool Window::OverlapsABlock(const double* data, int size) const {
  // Another external block: the first at or after `data` must start after
  // the range ends, and the last one before it must end before it starts
  // (std::less: a total order on pointers into different arrays, as the
  // map's).
  const std::less<const double*> before;
  auto next = external_extent_.lower_bound(data);
  if (next != external_extent_.end() && before(next->first, data + size))
    return true;
  if (next != external_extent_.begin()) {
    const auto& [begin, n] = *std::prev(next);
    if (before(data, begin + n)) return true;
  }
  // A block the window owns: its storage starts at one of these addresses
  // (doubles are 8-byte aligned), looked up as keys only.
  const std::uintptr_t origin = reinterpret_cast<std::uintptr_t>(data);
  for (int i = 1 - max_owned_size_; i < size; ++i) {
    const auto* at = reinterpret_cast<const double*>(
        origin + static_cast<std::uintptr_t>(static_cast<std::intptr_t>(i) *
                                             sizeof(double)));
    const Block* b = BlockOfData(at);
    if (b != nullptr && b->storage && i + b->info.size > 0) return true;
  }
  return false;
}

bool Window::Has(const Key& key) const { return block_of_key_.count(key) > 0; }

double* Window::Data(const Key& key) const {
  const BlockInfo* info = Find(key);
  return info ? info->data : nullptr;
}

const BlockInfo* Window::Find(const Key& key) const {
  auto it = block_of_key_.find(key);
  return it == block_of_key_.end() ? nullptr : &it->second->info;
}

const Window::Block* Window::BlockOfData(const double* data) const {
  auto it = block_of_data_.find(data);
  return it == block_of_data_.end() ? nullptr : it->second;
}

const BlockInfo* Window::FindByData(const double* data) const {
  const Block* block = BlockOfData(data);
  return block == nullptr ? nullptr : &block->info;
}

std::vector<Key> Window::Keys() const {
  std::vector<Key> keys;
  keys.reserve(blocks_.size());
  for (const auto& kv : blocks_) keys.push_back(kv.first);
  return keys;
}

const std::vector<const BlockInfo*>& Window::Blocks() const {
  if (!block_list_valid_) {
    block_list_.clear();
    block_list_.reserve(blocks_.size());
    for (const auto& kv : blocks_) block_list_.push_back(&kv.second.info);
    block_list_valid_ = true;
  }
  return block_list_;
}

std::vector<Key> Window::KeysOfModule(Module module) const {
  std::vector<Key> keys;
  for (const BlockInfo* info : Blocks()) {
    if (info->module == module) keys.push_back(info->key);
  }
  return keys;
}

std::vector<Key> Window::KeysOfFrame(int64_t frame) const {
  std::vector<Key> keys;
  for (const auto& kv : blocks_) {
    if (kv.second.info.frame == frame) keys.push_back(kv.first);
  }
  return keys;
}

void Window::SetConstant(const Key& key) {
  if (double* d = Data(key)) problem_->SetParameterBlockConstant(d);
}

bool Window::SetChain(const Key& key, int64_t chain) {
  auto it = block_of_key_.find(key);
  if (it == block_of_key_.end() || chain < -1) return false;
  it->second->info.chain = chain;
  return true;
}

void Window::SetVariable(const Key& key) {
  if (double* d = Data(key)) problem_->SetParameterBlockVariable(d);
}

bool Window::IsConstant(const Key& key) const {
  const double* d = Data(key);
  return d != nullptr && problem_->IsParameterBlockConstant(d);
}

ceres::ResidualBlockId Window::AddFactor(Module owner,
                                         ceres::CostFunction* cost,
                                         ceres::LossFunction* loss,
                                         const std::vector<Key>& keys,
                                         int64_t frame) {
  std::vector<double*> blocks;
  blocks.reserve(keys.size());
  for (const Key& key : keys) blocks.push_back(Data(key));
  return AddFactor(owner, cost, loss, blocks, frame);
}

ceres::ResidualBlockId Window::AddFactor(Module owner,
                                         ceres::CostFunction* cost,
                                         ceres::LossFunction* loss,
                                         const std::vector<double*>& blocks,
                                         int64_t frame) {
  bool ok =
      cost != nullptr && cost->parameter_block_sizes().size() == blocks.size();
  std::vector<Key> keys;
  std::vector<const Block*, PoolAllocator<const Block*>> owned_blocks;
  keys.reserve(blocks.size());
  owned_blocks.reserve(blocks.size());
  for (size_t i = 0; ok && i < blocks.size(); ++i) {
    const Block* b = BlockOfData(blocks[i]);
    if (b == nullptr || b->info.size != cost->parameter_block_sizes()[i]) {
      ok = false;
    } else {
      keys.push_back(b->info.key);
      owned_blocks.push_back(b);
    }
  }
  for (size_t a = 0; ok && a < blocks.size(); ++a) {
    for (size_t b = a + 1; b < blocks.size(); ++b)
      ok = ok && blocks[a] != blocks[b];
  }
  if (!ok) {
    delete cost;
    delete loss;
    return nullptr;
  }
  FactorInfo factor;
  factor.owner = owner;
  // DirectedCostFunction is final: the exact type test is the dynamic_cast.
  factor.directed = typeid(*cost) == typeid(DirectedCostFunction);
  factor.keys = std::move(keys);
  factor.frame = frame;
  factor.sequence = next_sequence_++;
  factor.id = problem_->AddResidualBlock(cost, loss, blocks);
  OwnerList& list = by_owner_[static_cast<int>(owner)];
  list.entries.emplace_back(factor.sequence, factor.id);
  if (factor.directed) directed_.insert(factor.id);
  ++list.live;
  const ceres::ResidualBlockId id = factor.id;
  OwnedFactor& owned = factors_[id];
  owned.info = std::move(factor);
  owned.cost.reset(cost);
  owned.loss.reset(loss);
  owned.tangent = dynamic_cast<const TangentJacobians*>(cost);
  owned.blocks = std::move(owned_blocks);
  owned.program_index = residual_order_.size();
  residual_order_.push_back(&owned);
  return id;
}

bool Window::RemoveFactor(ceres::ResidualBlockId id) {
  auto it = factors_.find(id);
  if (it == factors_.end()) return false;
  problem_->RemoveResidualBlock(id);
  EraseAsCeres(&residual_order_,
               it->second.program_index,
               [](OwnedFactor* moved) { return &moved->program_index; });
  OwnerList& list = by_owner_[static_cast<int>(it->second.info.owner)];
  if (it->second.info.directed) directed_.erase(id);
  factors_.erase(it);  // deletes the cost and loss
  --list.live;
  if (list.entries.size() > 64 && list.entries.size() > 2 * list.live) {
    list.entries.erase(
        std::remove_if(list.entries.begin(),
                       list.entries.end(),
                       [this](const auto& entry) { return !IsLive(entry); }),
        list.entries.end());
  }
  return true;
}

const FactorInfo* Window::Factor(ceres::ResidualBlockId id) const {
  auto it = factors_.find(id);
  return it == factors_.end() ? nullptr : &it->second.info;
}

std::vector<ceres::ResidualBlockId> Window::FactorsOf(const Key& key) const {
  std::vector<ceres::ResidualBlockId> ids;
  if (const double* d = Data(key)) {
    problem_->GetResidualBlocksForParameterBlock(d, &ids);
  }
  SortByInsertion(&ids);
  return ids;
}

std::vector<ceres::ResidualBlockId> Window::Touching(
    const std::vector<Key>& keys) const {
  std::vector<ceres::ResidualBlockId> touching, ids;
  for (const Key& key : keys) {
    const double* d = Data(key);
    if (d == nullptr) continue;
    problem_->GetResidualBlocksForParameterBlock(d, &ids);
    touching.insert(touching.end(), ids.begin(), ids.end());
  }
  return touching;
}

std::vector<ceres::ResidualBlockId> Window::FactorsOfAny(
    const std::vector<Key>& keys) const {
  std::vector<ceres::ResidualBlockId> touching = Touching(keys);
  SortByInsertion(&touching);  // also removes the repeats
  return touching;
}

std::vector<ceres::ResidualBlockId> Window::StageResiduals(
    const std::vector<Key>& variable) const {
  std::vector<ceres::ResidualBlockId> ids = Touching(variable);
  SortByProgramOrder(&ids);  // also removes the repeats
  return ids;
}

std::unique_ptr<ceres::Problem> Window::SubProblem(
    const std::vector<Key>& variable) const {
  ceres::Problem::Options options;
  options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.enable_fast_removal = false;
  // Every factor and block was checked when it entered the window.
  options.disable_all_safety_checks = true;
  auto sub = std::make_unique<ceres::Problem>(options);
  const std::vector<ceres::ResidualBlockId> ids = StageResiduals(variable);
  std::unordered_set<const double*> is_variable, in_use;
  for (const Key& key : variable) {
    if (const double* d = Data(key)) is_variable.insert(d);
  }
  std::vector<std::vector<double*>> blocks(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    problem_->GetParameterBlocksForResidualBlock(ids[i], &blocks[i]);
    in_use.insert(blocks[i].begin(), blocks[i].end());
  }
  for (double* data : program_order_) {
    if (in_use.count(data) == 0) continue;
    const Block& block = *block_of_data_.at(data);
    sub->AddParameterBlock(data,
                           block.info.size,
                           const_cast<ceres::Manifold*>(block.info.manifold));
    if (is_variable.count(data) == 0 ||
        problem_->IsParameterBlockConstant(data)) {
      sub->SetParameterBlockConstant(data);
    }
  }
  for (size_t i = 0; i < ids.size(); ++i) {
    sub->AddResidualBlock(
        const_cast<ceres::CostFunction*>(
            problem_->GetCostFunctionForResidualBlock(ids[i])),
        const_cast<ceres::LossFunction*>(
            problem_->GetLossFunctionForResidualBlock(ids[i])),
        blocks[i]);
  }
  return sub;
}

void Window::BuildStage(const std::vector<Key>& variable,
                        Stage* stage,
                        bool fixed) const {
  stage->blocks.clear();
  stage->variable.clear();
  stage->block_indices.clear();
  stage->program_index.clear();
  stage->factors.clear();
  stage->fixed.clear();
  stage->fixed_data.clear();
  const uint64_t mark = ++stage_count_;
  for (const Key& key : variable) {
    auto it = block_of_key_.find(key);
    if (it == block_of_key_.end()) continue;
    it->second->stage = mark;
    it->second->stage_variable = true;
    it->second->stage_index = -1;
  }
  auto list = [&](const OwnedFactor* f) {
    bool touches = false;
    for (const Block* b : f->blocks)
      touches = touches || (b->stage == mark && b->stage_variable);
    Stage::Factor out;
    out.id = f->info.id;
    out.cost = f->cost.get();
    out.loss = f->loss.get();
    out.tangent = f->tangent;
    if (!touches) {
      if (!fixed) return;
      out.first = static_cast<int>(stage->fixed_data.size());
      out.count = static_cast<int>(f->blocks.size());
      for (const Block* b : f->blocks)
        stage->fixed_data.push_back(b->info.data);
      stage->fixed.push_back(out);
      return;
    }
    out.first = static_cast<int>(stage->block_indices.size());
    out.count = static_cast<int>(f->blocks.size());
    for (const Block* b : f->blocks) {
      if (b->stage != mark) {  // a constant block
        b->stage = mark;
        b->stage_variable = false;
        b->stage_index = -1;
      }
      if (b->stage_index < 0) {
        stage->variable.push_back(b->stage_variable);
        stage->program_index.push_back(b->program_index);
        b->stage_index = static_cast<int>(stage->blocks.size());
        stage->blocks.push_back(&b->info);
      }
      stage->block_indices.push_back(b->stage_index);
    }
    stage->factors.push_back(out);
  };
  if (!fixed) {
    // Only the factors touching a variable block are listed: gathered from
    // Ceres' residual set of each variable block (Touching;
    // enable_fast_removal) and put in program order, the order of the walk
    // below, instead of walking every factor (issue #8: a downstream
    // stage's few hundred factors in a window of thousands).
    std::vector<const OwnedFactor*>& candidates = stage_candidates_;
    candidates.clear();
    for (ceres::ResidualBlockId id : Touching(variable)) {
      auto f = factors_.find(id);
      if (f != factors_.end()) candidates.push_back(&f->second);
    }
    std::sort(candidates.begin(),
              candidates.end(),
              [](const OwnedFactor* a, const OwnedFactor* b) {
                return a->program_index < b->program_index;
              });
    candidates.erase(std::unique(candidates.begin(), candidates.end()),
                     candidates.end());
    for (const OwnedFactor* f : candidates) list(f);
    return;
  }
  // The factors are nodes of factors_ and their block lists heap arrays,
  // scattered as the window grew: prefetch a later factor's node, and its
  // block list once the node is in (issue #8: pointer chasing was most of
  // this loop's time). A prefetch changes no result.
  const size_t nfactors = residual_order_.size();
  constexpr size_t kNodeAhead = 8, kListAhead = 4;
  for (size_t i = 0; i < nfactors; ++i) {
    if (i + kNodeAhead < nfactors) {
      const char* node =
          reinterpret_cast<const char*>(residual_order_[i + kNodeAhead]);
      __builtin_prefetch(node);
      __builtin_prefetch(node + sizeof(OwnedFactor) - 1);
    }
    if (i + kListAhead < nfactors)
      __builtin_prefetch(residual_order_[i + kListAhead]->blocks.data());
    list(residual_order_[i]);
  }
}

namespace {

// Sorts ids by key(id) (stable), then drops repeated ids (a known id has one
// key, so its repeats are adjacent).
template <typename KeyOf>
void SortByKeyOnce(std::vector<ceres::ResidualBlockId>* ids, KeyOf key_of) {
  std::vector<std::pair<int64_t, ceres::ResidualBlockId>> keyed;
  keyed.reserve(ids->size());
  for (ceres::ResidualBlockId id : *ids) keyed.emplace_back(key_of(id), id);
  std::stable_sort(
      keyed.begin(), keyed.end(), [](const auto& a, const auto& b) {
        return a.first < b.first;
      });
  ids->clear();
  for (size_t i = 0; i < keyed.size(); ++i) {
    if (i > 0 && keyed[i].second == keyed[i - 1].second) continue;
    ids->push_back(keyed[i].second);
  }
}

}  // namespace

void Window::SortByProgramOrder(
    std::vector<ceres::ResidualBlockId>* ids) const {
  int64_t unknown = static_cast<int64_t>(residual_order_.size());
  SortByKeyOnce(ids, [&](ceres::ResidualBlockId id) {
    auto it = factors_.find(id);
    return it == factors_.end()
               ? unknown++
               : static_cast<int64_t>(it->second.program_index);
  });
}

void Window::SortByInsertion(std::vector<ceres::ResidualBlockId>* ids) const {
  int64_t unknown = std::numeric_limits<int64_t>::max() / 2;
  SortByKeyOnce(ids, [&](ceres::ResidualBlockId id) {
    const FactorInfo* f = Factor(id);
    return f != nullptr ? f->sequence : unknown++;
  });
}

std::vector<ceres::ResidualBlockId> Window::FactorsOfModule(
    Module owner) const {
  // Already in insertion order (what SortByInsertion would give).
  std::vector<ceres::ResidualBlockId> ids;
  const OwnerList& list = by_owner_[static_cast<int>(owner)];
  ids.reserve(list.live);
  for (const auto& entry : list.entries) {
    if (IsLive(entry)) ids.push_back(entry.second);
  }
  return ids;
}

std::vector<ceres::ResidualBlockId> Window::DirectedFactors() const {
  std::vector<ceres::ResidualBlockId> ids(directed_.begin(), directed_.end());
  SortByProgramOrder(&ids);
  return ids;
}

bool Window::IsLive(
    const std::pair<int64_t, ceres::ResidualBlockId>& entry) const {
  auto it = factors_.find(entry.second);
  return it != factors_.end() && it->second.info.sequence == entry.first;
}

void Window::RemoveModule(Module module) {
  for (ceres::ResidualBlockId id : FactorsOfModule(module)) RemoveFactor(id);
  for (const Key& key : KeysOfModule(module)) RemoveBlock(key);
}

}  // namespace dynojepp
