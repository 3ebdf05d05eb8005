#include "tumbler/material/surrogate.h"

#include <cmath>
#include <limits>

#include <Eigen/Dense>

namespace tumbler::material {

int QuadraticTerms(int k) { return 1 + k + k * (k + 1) / 2; }

Eigen::VectorXd QuadraticRow(const Eigen::VectorXd& u) {
  const int k = static_cast<int>(u.size());
  Eigen::VectorXd row(QuadraticTerms(k));
  int t = 0;
  row(t++) = 1.0;
  for (int i = 0; i < k; ++i) row(t++) = u(i);
  for (int i = 0; i < k; ++i)
    for (int j = i; j < k; ++j) row(t++) = u(i) * u(j);
  return row;
}

double QuadraticSurface::Predict(const Eigen::VectorXd& u) const {
  if (!ok) return std::numeric_limits<double>::quiet_NaN();
  return QuadraticRow(u).dot(coefficients);
}

double QuadraticSurface::PredictionVariance(const Eigen::VectorXd& u) const {
  if (!ok || dof <= 0) return 0.0;
  const Eigen::VectorXd row = QuadraticRow(u);
  return row.dot(normal_inverse * row) * residual_sd * residual_sd;
}

QuadraticSurface FitQuadratic(const std::vector<Eigen::VectorXd>& u, const std::vector<double>& y) {
  QuadraticSurface s;
  if (u.empty() || u.size() != y.size()) return s;
  s.k = static_cast<int>(u.front().size());
  const int p = QuadraticTerms(s.k);
  const int n = static_cast<int>(u.size());
  if (n < p) return s;
  Eigen::MatrixXd x(n, p);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    x.row(i) = QuadraticRow(u[i]).transpose();
    b(i) = y[i];
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(x);
  if (qr.rank() < p) return s;
  s.coefficients = qr.solve(b);
  s.normal_inverse = (x.transpose() * x).inverse();
  s.dof = n - p;
  const double rss = (x * s.coefficients - b).squaredNorm();
  s.residual_sd = s.dof > 0 ? std::sqrt(rss / s.dof) : std::numeric_limits<double>::quiet_NaN();
  s.ok = true;
  return s;
}

}  // namespace tumbler::material
