// Link stubs for the fuzz binaries only (not the regression test): the
// parser subset (test/fuzz/CMakeLists.txt) leaves out the estimator, whose
// options constructor (and DefaultTBodyCamera(), which its member
// initialisers call) measurement_dataset.cc's DatasetEstimatorOptions()
// references. No fuzz target calls it; reaching it is a bug.
#include <cstdlib>

#include "dynojepp/estimation/estimator.h"

namespace dynojepp {
SE3d DefaultTBodyCamera() { std::abort(); }
EstimatorOptions::EstimatorOptions() { std::abort(); }
}  // namespace dynojepp
