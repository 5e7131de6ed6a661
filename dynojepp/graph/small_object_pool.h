// A size-class pool for the window's small, numerous objects: the hot
// factors' cost and loss objects, the parameter blocks' storage and the
// window's table nodes (issue #8).
//
// Why: a reference step adds and removes ~1000 factors, and every solve walks
// all ~8000 of the window's factors, reading each one's cost object (its
// vtable and measurement), loss object, table node and parameter blocks.
// From the global heap these lie interleaved with everything else a step
// allocates (Ceres' residual blocks and hash nodes, vectors, Eigen
// temporaries), and the walks miss the caches more often. Here objects of one
// size class come from the same 64 KB slabs, side by side (README
// "Performance", session 22).
//
// Users: through PooledAllocation, TangentSizedCostFunction (the estimation
// factors' analytic costs), DirectedCostFunction, the planning's analytic
// unicycle and dynamic-obstacle costs and PooledHuberLoss (the point
// factors' loss); through PoolAllocator, Window's block map, factor table and
// the factors' block lists; and Window's block storage.
//
// Objects are 16-byte aligned (the default new alignment; a class needing
// more is served by the global aligned operator new instead). Requests of
// more than kSmallObjectMaxBytes go to the global operator new. A freed
// object's slot is reused by the next request of its size class (last freed,
// first reused); slabs are kept for the life of the process, so the pool's
// footprint is the peak number of live objects per size class (a reference
// window: 1.75 MB). Thread-safe (one mutex, taken once per request). Built with
// AddressSanitizer, the pool passes every request to the global operator new,
// so that ASan still sees each object's lifetime.
#ifndef DYNOJEPP_GRAPH_SMALL_OBJECT_POOL_H_
#define DYNOJEPP_GRAPH_SMALL_OBJECT_POOL_H_

#include <cstddef>
#include <new>

namespace dynojepp {

inline constexpr std::size_t kSmallObjectMaxBytes = 512;

// `bytes` from the pool (bytes > kSmallObjectMaxBytes or 0: from ::operator
// new). Throws std::bad_alloc as operator new does.
void* SmallObjectAllocate(std::size_t bytes);
// Returns `p`, allocated by SmallObjectAllocate(bytes) with the same `bytes`.
// nullptr is ignored.
void SmallObjectDeallocate(void* p, std::size_t bytes) noexcept;

struct SmallObjectPoolStats {
  bool pooling = false;          // false: every request goes to operator new
  std::size_t live_objects = 0;  // pooled objects allocated and not freed
  std::size_t slab_bytes = 0;    // memory held in slabs
};
SmallObjectPoolStats GetSmallObjectPoolStats();

// A standard allocator over the pool, for containers of small nodes (the
// window's block map and factor table; a request over kSmallObjectMaxBytes,
// such as a hash table's bucket array, goes to operator new).
template <typename T>
struct PoolAllocator {
  using value_type = T;
  static_assert(alignof(T) <= 16, "the pool's objects are 16-byte aligned");
  PoolAllocator() = default;
  template <typename U>
  PoolAllocator(const PoolAllocator<U>&) noexcept {}  // NOLINT: rebinding
  T* allocate(std::size_t n) {
    return static_cast<T*>(SmallObjectAllocate(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    SmallObjectDeallocate(p, n * sizeof(T));
  }
  template <typename U>
  bool operator==(const PoolAllocator<U>&) const noexcept {
    return true;
  }
  template <typename U>
  bool operator!=(const PoolAllocator<U>&) const noexcept {
    return false;
  }
};

// A base that makes `new Derived(...)` and `delete` (also through a base
// pointer with a virtual destructor: the deleting destructor passes the
// dynamic type's size) use the pool. Arrays and over-aligned types keep the
// global operators.
class PooledAllocation {
 public:
  static void* operator new(std::size_t bytes) {
    return SmallObjectAllocate(bytes);
  }
  static void operator delete(void* p, std::size_t bytes) noexcept {
    SmallObjectDeallocate(p, bytes);
  }
  static void* operator new(std::size_t bytes, std::align_val_t align) {
    return ::operator new(bytes, align);
  }
  static void operator delete(void* p,
                              std::size_t bytes,
                              std::align_val_t align) noexcept {
    ::operator delete(p, bytes, align);
  }

 protected:
  PooledAllocation() = default;
  ~PooledAllocation() = default;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_SMALL_OBJECT_POOL_H_
