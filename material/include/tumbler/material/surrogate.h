#pragma once
// A quadratic response surface y(u) = c0 + sum_i c_i u_i + sum_{i<=j} c_ij u_i u_j in k variables
// (u: the varied parameters scaled to [-1, 1]), fitted by least squares (Eigen, column-pivoting
// QR) to the values one observable took in the design's DEM runs. The regression is how the
// fit handles DEM noise: the surface averages the runs, and the scatter of the runs about it
// (residual_sd) measures the run-to-run noise of the observable.
#include <vector>

#include <Eigen/Core>

namespace tumbler::material {

// Number of coefficients of a quadratic in k variables: 1 + k + k(k + 1)/2.
int QuadraticTerms(int k);
// The regressors (1, u_1.., u_1^2, u_1 u_2, .., u_k^2) at u.
Eigen::VectorXd QuadraticRow(const Eigen::VectorXd& u);

struct QuadraticSurface {
  int k = 0;
  Eigen::VectorXd coefficients;    // in QuadraticRow's order
  Eigen::MatrixXd normal_inverse;  // (X^T X)^-1: prediction variance = row^T (X^T X)^-1 row * residual_sd^2
  int dof = 0;                     // runs - coefficients
  double residual_sd = 0.0;        // sqrt(RSS / dof); NaN when dof = 0
  bool ok = false;                 // false: fewer runs than coefficients, or a rank-deficient design

  double Predict(const Eigen::VectorXd& u) const;
  // Variance of the fitted mean at u (from the residual scatter); 0 when dof = 0.
  double PredictionVariance(const Eigen::VectorXd& u) const;
};

// Least squares through the points (u[i], y[i]). ok = false (and no coefficients) when there are
// fewer points than coefficients or the design does not determine them.
QuadraticSurface FitQuadratic(const std::vector<Eigen::VectorXd>& u, const std::vector<double>& y);

}  // namespace tumbler::material
