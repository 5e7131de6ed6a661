// The sliding window: owner of ONE long-lived ceres::Problem shared by the
// three modules (estimation, prediction, planning).
//
// Every parameter block is keyed (Key) and tagged with the Module it belongs
// to and a frame index (the time step it describes; for landmarks the frame of
// first observation). Every residual block (factor) is tagged with its owner
// Module and whether it is directed (its cost is a DirectedCostFunction). The
// window owns the block storage (addresses are stable until removal), the
// cost and loss functions of its factors (itself, not through the Problem:
// Ceres' reference counts of shared costs, two std::maps over every factor,
// were a third of the cost of removing a factor; so a cost or loss object
// belongs to exactly one factor) and never owns manifolds: they are set
// with DO_NOT_TAKE_OWNERSHIP and must outlive the window (use the shared
// instances, e.g. SharedSE3Manifold()). Residual blocks added to problem()
// directly keep their costs and losses owned by the caller.
//
// Other modules add their blocks and factors here too. The usual way is the
// AddFactorFn made by MakeFlowAddFactorFn (graph/flow_policy.h): the flow
// config picks the source blocks of each factor from its owner and its
// blocks' modules, and the DirectedSolver wraps the cost when there are any.
// The Marginalizer reads the tags: only undirected estimation factors enter a
// marginalisation prior; any other factor touching a marginalised block is
// dropped with it.
#ifndef DYNOJEPP_GRAPH_WINDOW_H_
#define DYNOJEPP_GRAPH_WINDOW_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "ceres/cost_function.h"
#include "ceres/loss_function.h"
#include "ceres/manifold.h"
#include "ceres/problem.h"
#include "dynojepp/geometry/tangent_jacobians.h"
#include "dynojepp/graph/module.h"
#include "dynojepp/graph/small_object_pool.h"

namespace dynojepp {

// A parameter-block key: a symbol naming the kind of variable and up to two
// indices, e.g. {'x', k} a robot pose, {'h', object, k} an object motion,
// {'l', track} a static point. Symbols used by estimation: see
// estimation/keys.h. Other modules pick other symbols.
struct Key {
  char symbol = '?';
  int64_t i = 0;
  int64_t j = 0;

  friend bool operator==(const Key& a, const Key& b) {
    return a.symbol == b.symbol && a.i == b.i && a.j == b.j;
  }
  friend bool operator!=(const Key& a, const Key& b) { return !(a == b); }
  friend bool operator<(const Key& a, const Key& b) {
    if (a.symbol != b.symbol) return a.symbol < b.symbol;
    if (a.i != b.i) return a.i < b.i;
    return a.j < b.j;
  }
};

std::string KeyToString(const Key& key);

// A hash of Key for lookup tables (never iterated where order matters).
struct KeyHash {
  size_t operator()(const Key& key) const {
    uint64_t h = static_cast<uint64_t>(static_cast<unsigned char>(key.symbol));
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<uint64_t>(key.i);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<uint64_t>(key.j);
    return static_cast<size_t>(h ^ (h >> 29));
  }
};

struct BlockInfo {
  Key key;
  Module module = Module::kEstimation;
  int64_t frame = 0;
  int size = 0;          // ambient size
  int tangent_size = 0;  // manifold tangent size (= size when Euclidean)
  const ceres::Manifold* manifold = nullptr;  // nullptr: Euclidean
  double* data = nullptr;                     // owned by the window
  // Blocks with one chain id (>= 0) form a chain, in the order of their
  // frames (e.g. one object's motions, Estimator): SchurLm's CG can
  // precondition a chain's blocks together (SchurLmSolve,
  // chain_preconditioner). -1: in no chain. Set by SetChain.
  int64_t chain = -1;
};

struct FactorInfo {
  ceres::ResidualBlockId id = nullptr;
  Module owner = Module::kEstimation;
  bool directed = false;
  std::vector<Key> keys;
  // A free tag for the owner's bookkeeping (estimation stores the frame that
  // produced a measurement here; -1 if unused).
  int64_t frame = -1;
  // Insertion order, unique per window. Lists of factors are returned in this
  // order so that every solve and marginalisation is independent of heap
  // addresses (Ceres hands out residual blocks in hash order).
  int64_t sequence = -1;
};

class Window {
 public:
  Window();
  ~Window();
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  // ---- Parameter blocks ----------------------------------------------------
  // Adds a block with `size` doubles initialised from `init` and returns its
  // storage; nullptr (nothing added) if the key exists. `manifold` may be
  // nullptr (Euclidean); it is not owned and must outlive the window.
  double* AddBlock(const Key& key,
                   Module module,
                   int64_t frame,
                   int size,
                   const double* init,
                   const ceres::Manifold* manifold = nullptr);
  // The same for a block whose storage (`size` doubles at `data`, holding the
  // initial value) stays owned by the caller and must outlive its use here,
  // e.g. the arrays of an MpcHorizon. nullptr if the key is known or the
  // storage overlaps a block's.
  double* AddExternalBlock(const Key& key,
                           Module module,
                           int64_t frame,
                           int size,
                           double* data,
                           const ceres::Manifold* manifold = nullptr);
  // Removes the block and every factor that touches it (the factors first,
  // in insertion order). False if unknown.
  bool RemoveBlock(const Key& key);

  bool Has(const Key& key) const;
  double* Data(const Key& key) const;  // nullptr if unknown
  const BlockInfo* Find(const Key& key) const;
  const BlockInfo* FindByData(const double* data) const;
  // All keys (sorted), or those of one module / one frame. (KeysOfModule
  // walks Blocks(), so it is not thread-safe either.)
  std::vector<Key> Keys() const;
  std::vector<Key> KeysOfModule(Module module) const;
  std::vector<Key> KeysOfFrame(int64_t frame) const;
  // Every block's info in key order (Keys()' order). Kept between calls
  // (rebuilt after a block was added or removed; walking the block map is a
  // cache miss per node, and the stages of a step walk it several times):
  // valid until a block is added or removed. Not thread-safe.
  const std::vector<const BlockInfo*>& Blocks() const;

  // Ceres' program order, which Ceres does not expose
  // (Problem::GetParameterBlocks lists by address), mirrored: blocks and
  // factors in the order they were added, each removal moving the last one
  // into the removed one's place (ProblemImpl::DeleteBlockInVector, Ceres
  // 2.1). Only what was added through the window is in them. A problem
  // built from part of the window in this order has the reduced program
  // Ceres builds from the window's own (DynoJeppSystem's downstream stages).
  const std::vector<double*>& ProgramOrder() const { return program_order_; }
  // Sorts ids by the program order of the residual blocks (factors unknown to
  // the window last, in their given order) and removes duplicates.
  void SortByProgramOrder(std::vector<ceres::ResidualBlockId>* ids) const;

  // The factors touching any of `variable` (unknown keys skipped) with all
  // their blocks, as a new problem over the window's storage, costs, losses
  // and manifolds (none owned by it; it must not outlive them or the
  // window's changes to them): blocks not in `variable` are constant, and
  // blocks and factors are in program order. Its reduced program is the one
  // Ceres builds from problem() with every block outside `variable` constant
  // (the same residual and parameter blocks in the same order, so the same
  // solve), without the pass over the whole window that building it and its
  // fixed cost take there (issue #8: the downstream stages, README
  // "Performance", session 11). Its costs are those of its factors alone.
  std::unique_ptr<ceres::Problem> SubProblem(
      const std::vector<Key>& variable) const;
  // The factors touching any of `variable` in program order (then any
  // residual blocks added to problem() directly, which a window stage does
  // not list): the residual blocks of SubProblem(variable), as problem()'s
  // ids.
  std::vector<ceres::ResidualBlockId> StageResiduals(
      const std::vector<Key>& variable) const;

  // The same stage for a minimiser other than Ceres' (graph/schur_lm.h): the
  // factors touching any of `variable` in program order (the residual
  // blocks of the reduced program), each with its cost, loss and blocks
  // (indices into `blocks`, the blocks in order of first use), and the
  // factors touching none of them (their cost is the stage's fixed cost).
  // `variable` must not hold a block that is constant in problem(). Valid
  // until the window changes. Not thread-safe (it marks the blocks).
  struct Stage {
    struct Factor {
      ceres::ResidualBlockId id = nullptr;
      const ceres::CostFunction* cost = nullptr;
      const ceres::LossFunction* loss = nullptr;  // nullptr: none
      // The cost's TangentJacobians interface (geometry/tangent_jacobians.h)
      // or nullptr.
      const TangentJacobians* tangent = nullptr;
      int first = 0;  // its blocks: block_indices[first, first + count)
      int count = 0;
    };
    std::vector<const BlockInfo*> blocks;
    std::vector<char> variable;         // per block
    std::vector<size_t> program_index;  // per block: its place in Ceres' order
    std::vector<int> block_indices;
    std::vector<Factor> factors;
    // Their blocks are not listed: first and count index fixed_data, the
    // blocks' storage.
    std::vector<Factor> fixed;
    std::vector<const double*> fixed_data;
  };
  // (Without `fixed`, the factors touching no variable block are not
  // listed.)
  void BuildStage(const std::vector<Key>& variable,
                  Stage* stage,
                  bool fixed = true) const;

  void SetConstant(const Key& key);
  void SetVariable(const Key& key);
  // Puts the block in chain `chain` (>= 0; -1 takes it out; BlockInfo::
  // chain). False (nothing changed) if the key is unknown or chain < -1.
  bool SetChain(const Key& key, int64_t chain);
  bool IsConstant(const Key& key) const;

  // ---- Factors -------------------------------------------------------------
  // Adds `cost` (and optional `loss`; both owned by the window from now on,
  // and by this factor alone: never pass one object to two factors) over the
  // blocks `keys`, owned by `owner`. Directedness is read off
  // the cost (a DirectedCostFunction is directed). Returns nullptr (cost and
  // loss deleted) if a key is unknown or repeated, or the block sizes do not
  // match.
  ceres::ResidualBlockId AddFactor(Module owner,
                                   ceres::CostFunction* cost,
                                   ceres::LossFunction* loss,
                                   const std::vector<Key>& keys,
                                   int64_t frame = -1);
  // The same, with the blocks given by their storage (as an AddFactorFn).
  ceres::ResidualBlockId AddFactor(Module owner,
                                   ceres::CostFunction* cost,
                                   ceres::LossFunction* loss,
                                   const std::vector<double*>& blocks,
                                   int64_t frame = -1);
  bool RemoveFactor(ceres::ResidualBlockId id);

  const FactorInfo* Factor(ceres::ResidualBlockId id) const;
  std::vector<ceres::ResidualBlockId> FactorsOf(const Key& key) const;
  std::vector<ceres::ResidualBlockId> FactorsOfModule(Module owner) const;
  // The directed factors (FactorInfo::directed) in program order: every
  // residual block of problem() whose cost is a DirectedCostFunction, if all
  // of them were added through the window. What a DirectedSolver's snapshot
  // may bind on problem() (DirectedSolver::Solve's bind_candidates), without
  // the pass over every residual block of the window (issue #8).
  std::vector<ceres::ResidualBlockId> DirectedFactors() const;
  // The factors touching any of `keys` (unknown keys skipped), in insertion
  // order, each once.
  std::vector<ceres::ResidualBlockId> FactorsOfAny(
      const std::vector<Key>& keys) const;
  // Sorts ids by insertion order (factors unknown to the window last, in their
  // given order) and removes duplicates.
  void SortByInsertion(std::vector<ceres::ResidualBlockId>* ids) const;
  int NumFactors() const { return static_cast<int>(factors_.size()); }
  int NumBlocks() const { return static_cast<int>(blocks_.size()); }

  // Removes every factor owned by `module` and every block belonging to it
  // (e.g. to rebuild the prediction and planning graphs at each step).
  void RemoveModule(Module module);

  ceres::Problem& problem() { return *problem_; }
  const ceres::Problem& problem() const { return *problem_; }

 private:
  struct Block {
    BlockInfo info;
    // From the small-object pool (graph/small_object_pool.h), so that the
    // blocks' values lie side by side; null for an external block.
    struct FreeStorage {
      std::size_t bytes;
      void operator()(double* p) const noexcept;
    };
    std::unique_ptr<double[], FreeStorage> storage{nullptr, FreeStorage{0}};
    size_t program_index = 0;           // in program_order_
    // BuildStage's marks: the stage it was last seen in, whether it is
    // variable there, and its index in the stage's blocks (-1: not listed
    // yet).
    mutable uint64_t stage = 0;
    mutable bool stage_variable = false;
    mutable int stage_index = -1;
  };
  void AppendToProgramOrder(Block* block);
  // The block whose storage is `data`; nullptr if none (FindByData).
  const Block* BlockOfData(const double* data) const;
  // The factors touching any of `keys` (unknown keys skipped), with
  // repeats, in no particular order.
  std::vector<ceres::ResidualBlockId> Touching(
      const std::vector<Key>& keys) const;

  std::unique_ptr<ceres::Problem> problem_;
  // The maps' nodes from the small-object pool (side by side for the stage
  // builds' walks over the factors and their blocks).
  std::map<Key,
           Block,
           std::less<Key>,
           PoolAllocator<std::pair<const Key, Block>>>
      blocks_;
  mutable std::vector<const BlockInfo*> block_list_;  // Blocks()
  mutable bool block_list_valid_ = false;
  std::vector<double*> program_order_;
  struct OwnedFactor;
  std::vector<OwnedFactor*> residual_order_;  // factors_' nodes are stable
  mutable uint64_t stage_count_ = 0;
  // BuildStage's scratch without `fixed` (kept for its capacity).
  mutable std::vector<const OwnedFactor*> stage_candidates_;
  // Lookup only: nothing that reaches a solve, a marginalisation or a
  // removal iterates these three hash maps (block_of_data_, block_of_key_,
  // factors_; their order is the heap's); lists are returned by key or
  // insertion order.
  // The block of each storage pointer (std::map nodes are stable).
  std::unordered_map<const double*, Block*> block_of_data_;
  // The block of each key (Find, Has: a hash lookup instead of the tree's
  // walk, issue #8).
  std::unordered_map<Key, Block*, KeyHash> block_of_key_;
  // Caller storage that overlaps a block's is refused (OverlapsABlock)
  // instead of reaching Ceres' aliasing check, which aborts: the external
  // blocks' storage by address, to its size, and the largest block the
  // window owns (a window block overlapping [data, data + size) starts fewer
  // than that many doubles before data, or inside the range).
  std::map<const double*, int> external_extent_;
  int max_owned_size_ = 0;
  bool OverlapsABlock(const double* data, int size) const;
  struct OwnedFactor {
    FactorInfo info;
    std::unique_ptr<ceres::CostFunction> cost;
    std::unique_ptr<ceres::LossFunction> loss;
    // The cost's tangent-space Jacobians, if it has them (looked up once).
    const TangentJacobians* tangent = nullptr;
    size_t program_index = 0;  // in residual_order_
    // In the order of info.keys.
    std::vector<const Block*, PoolAllocator<const Block*>> blocks;
  };
  std::unordered_map<
      ceres::ResidualBlockId,
      OwnedFactor,
      std::hash<ceres::ResidualBlockId>,
      std::equal_to<ceres::ResidualBlockId>,
      PoolAllocator<std::pair<const ceres::ResidualBlockId, OwnedFactor>>>
      factors_;
  // The same factors per owner module, by insertion sequence:
  // FactorsOfModule() without a pass over every factor (RemoveModule runs
  // twice per joint step). Appended in sequence order; a removed factor's
  // entry stays until the list is compacted (more than half of it removed),
  // so that removing a factor costs no tree erase (issue #8: thousands per
  // marginalisation). An entry is live if factors_ holds its id with its
  // sequence (Ceres may reuse a removed factor's address).
  struct OwnerList {
    std::vector<std::pair<int64_t, ceres::ResidualBlockId>> entries;
    size_t live = 0;
  };
  bool IsLive(const std::pair<int64_t, ceres::ResidualBlockId>& entry) const;
  OwnerList by_owner_[3];
  // The ids of the directed factors (few: the factors between modules).
  std::unordered_set<ceres::ResidualBlockId> directed_;
  int64_t next_sequence_ = 0;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_WINDOW_H_
