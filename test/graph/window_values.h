#ifndef DYNOJEPP_TEST_GRAPH_WINDOW_VALUES_H_
#define DYNOJEPP_TEST_GRAPH_WINDOW_VALUES_H_

#include <vector>

#include "dynojepp/graph/window.h"

namespace dynojepp {
namespace testing_util {

// The values of the window's blocks `keys`, stacked in that order.
inline std::vector<double> WindowValues(const Window& w,
                                        const std::vector<Key>& keys) {
  std::vector<double> out;
  for (const Key& key : keys)
    out.insert(out.end(), w.Data(key), w.Data(key) + w.Find(key)->size);
  return out;
}

}  // namespace testing_util
}  // namespace dynojepp

#endif  // DYNOJEPP_TEST_GRAPH_WINDOW_VALUES_H_
