// The toy example's figures: trajectories with covariance ellipses for cases
// (a), (c), (e) (as the paper's Fig. 3 a, c, e) and the sparsity of J and
// J^T J of the directed case coloured by module, with the entries the
// directed factor zeroes in red (as Fig. 4).
#ifndef DYNOJEPP_TOY_TOY_FIGURES_H_
#define DYNOJEPP_TOY_TOY_FIGURES_H_

#include "Eigen/Core"
#include "dynojepp/toy/toy_example.h"
#include "dynojepp/viz/matrix_pattern.h"
#include "opencv2/core.hpp"

namespace dynojepp {

// 95 % confidence in 2D: sqrt(chi2_2(0.95)).
constexpr double kEllipse95 = 2.4477468306808161;

cv::Mat DrawToyTrajectoryFigure(const ToyExampleResults& results);
cv::Mat DrawToySparsityFigure(const ToyExampleResults& results);

// The coloured patterns drawn by DrawToySparsityFigure (exposed for tests):
// the directed Jacobian and J^T J of case (e) marked against the undirected
// evaluation at the same point, and case (c)'s J^T J.
MatrixPattern DirectedJacobianPattern(const ToyExampleResults& results);
MatrixPattern DirectedNormalPattern(const ToyExampleResults& results);
MatrixPattern UndirectedNormalPattern(const ToyExampleResults& results);

}  // namespace dynojepp

#endif  // DYNOJEPP_TOY_TOY_FIGURES_H_
