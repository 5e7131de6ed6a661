#include "dynojepp/graph/small_object_pool.h"

#include <cstddef>
#include <mutex>

namespace dynojepp {

namespace {

// Under AddressSanitizer (GCC's macro, Clang's feature test) every request
// goes to operator new, so that ASan tracks each object.
#if defined(__SANITIZE_ADDRESS__)
#define DYNOJEPP_POOL_BYPASSED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DYNOJEPP_POOL_BYPASSED 1
#endif
#endif
#ifdef DYNOJEPP_POOL_BYPASSED
constexpr bool kPooling = false;
#else
constexpr bool kPooling = true;
#endif

constexpr std::size_t kGranule = 16;
constexpr std::size_t kNumClasses = kSmallObjectMaxBytes / kGranule;
constexpr std::size_t kSlabBytes = 64 * 1024;
static_assert(kSmallObjectMaxBytes % kGranule == 0);
static_assert(__STDCPP_DEFAULT_NEW_ALIGNMENT__ >= kGranule,
              "slabs from operator new must be granule-aligned");
static_assert(alignof(std::max_align_t) <= kGranule);

struct Pool {
  std::mutex mutex;
  // Per size class: the freed slots (linked through their first word) and
  // the unused end of the newest slab.
  void* free_list[kNumClasses] = {};
  char* next[kNumClasses] = {};
  char* end[kNumClasses] = {};
  std::size_t live = 0;
  std::size_t slab_bytes = 0;
};

// Never destroyed: objects may be freed during static destruction.
Pool& ThePool() {
  static Pool* pool = new Pool;
  return *pool;
}

bool Pooled(std::size_t bytes) {
  return kPooling && bytes > 0 && bytes <= kSmallObjectMaxBytes;
}

std::size_t ClassOf(std::size_t bytes) { return (bytes - 1) / kGranule; }

inline void Prefetch(const void* p) {
#if defined(__GNUC__)
  if (p != nullptr) __builtin_prefetch(p, /*rw=*/1, /*locality=*/3);
#else
  (void)p;
#endif
}

}  // namespace

void* SmallObjectAllocate(std::size_t bytes) {
  if (!Pooled(bytes)) return ::operator new(bytes);
  const std::size_t c = ClassOf(bytes);
  const std::size_t slot = (c + 1) * kGranule;
  Pool& pool = ThePool();
  std::lock_guard<std::mutex> lock(pool.mutex);
  void* p = pool.free_list[c];
  if (p != nullptr) {
    void* next = *static_cast<void**>(p);
    pool.free_list[c] = next;
    // A freed slot is usually cold (the factors of a frame are freed when it
    // is marginalised, a window later), and reading its link is the
    // allocation's one cache miss (perf: ~95 % of its samples). The next
    // request of the class, typically the next factor of a batch, then finds
    // its slot in cache.
    Prefetch(next);
  } else {
    if (pool.next[c] == nullptr ||
        static_cast<std::size_t>(pool.end[c] - pool.next[c]) < slot) {
      char* slab = static_cast<char*>(::operator new(kSlabBytes));
      pool.slab_bytes += kSlabBytes;
      pool.next[c] = slab;
      pool.end[c] = slab + kSlabBytes;
    }
    p = pool.next[c];
    pool.next[c] += slot;
  }
  ++pool.live;
  return p;
}

void SmallObjectDeallocate(void* p, std::size_t bytes) noexcept {
  if (p == nullptr) return;
  if (!Pooled(bytes)) {
    ::operator delete(p);
    return;
  }
  const std::size_t c = ClassOf(bytes);
  Pool& pool = ThePool();
  std::lock_guard<std::mutex> lock(pool.mutex);
  *static_cast<void**>(p) = pool.free_list[c];
  pool.free_list[c] = p;
  --pool.live;
}

SmallObjectPoolStats GetSmallObjectPoolStats() {
  SmallObjectPoolStats stats;
  stats.pooling = kPooling;
  Pool& pool = ThePool();
  std::lock_guard<std::mutex> lock(pool.mutex);
  stats.live_objects = pool.live;
  stats.slab_bytes = pool.slab_bytes;
  return stats;
}

}  // namespace dynojepp
