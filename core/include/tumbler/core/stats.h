#pragma once
// The paper's statistics (Sec. IV B and its footnote), shared by experiment and simulation:
//  - binning of individual displacements by axial position (bin width, e.g. 1.25 d), bin means
//    with Student-t confidence intervals, counts;
//  - sampling weights N/n (N points in all, n in the point's bin);
//  - weighted least-squares polynomial fits (degree 1-4) by Householder QR on centred and
//    scaled x (never the normal equations), with the coefficient covariance;
//  - the lack-of-fit F-test (pure error from replicates = points sharing a bin) with statistic,
//    degrees of freedom, p-value and the decision at a chosen level (the paper: 1 %);
//  - normalised master curves dz/dz_max vs z/z_max, dz_max and z_max from the fitted curve.
// Bad input (size mismatch, NaN, too few points) throws tumbler::InputError.
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tumbler::core {

struct BinOptions {
  double width = 0.0;        // bin width, units of the position (e.g. 1.25 d in m); > 0
  double origin = 0.0;       // a bin edge; bin k covers [origin + k width, origin + (k+1) width)
  double confidence = 0.95;  // two-sided confidence level of the interval on the mean, in (0,1)
  bool IsValid(std::string* why) const;
};

struct Bin {
  long index = 0;                                 // k
  double lower = 0.0, upper = 0.0, center = 0.0;  // edges and middle, position units
  int count = 0;                                  // n
  double mean_position = 0.0;                     // mean of the positions in the bin
  double mean = 0.0;                              // mean of the values
  double std_dev = 0.0;                           // sample standard deviation (n - 1); 0 when n == 1
  double std_error = 0.0;                         // std_dev / sqrt(n)
  // Half width of the Student-t interval t_{(1+c)/2, n-1} * std_error; +inf when n == 1
  // (no interval from one value), so mean +- ci_half_width is always a valid statement.
  double ci_half_width = 0.0;
};

// Bin index of a position.
long BinIndex(double position, const BinOptions& options);

// Non-empty bins in increasing position, with means and confidence intervals.
std::vector<Bin> BinByPosition(std::span<const double> position, std::span<const double> value,
                               const BinOptions& options);

// Sampling weights N / n_bin(i) for each point (the paper's footnote).
std::vector<double> SamplingWeights(std::span<const double> position, const BinOptions& options);

// Two-sided Student-t quantile t_{(1+confidence)/2, dof} (Boost.Math).
double StudentTQuantile(double confidence, double dof);

struct PolynomialFit {
  int degree = 0;
  int num_points = 0;  // points with positive weight
  // The fit is held in the scaled variable s = (x - x_center) / x_scale: p(x) = sum_k a_k s^k.
  double x_center = 0.0, x_scale = 1.0;
  Eigen::VectorXd scaled_coefficients;  // a_0..a_degree
  Eigen::MatrixXd scaled_covariance;    // covariance of a ((degree+1)^2)
  // Power-basis coefficients in x itself, p(x) = sum_k b_k x^k, and their covariance. Exact
  // algebraically but ill-conditioned when |x_center| >> x_scale: prefer Evaluate() or
  // CoefficientsAbout() there.
  Eigen::VectorXd coefficients;
  Eigen::MatrixXd covariance;
  double rss = 0.0;                // weighted residual sum of squares sum w_i r_i^2
  int dof = 0;                     // num_points - (degree + 1)
  double residual_variance = 0.0;  // rss / dof (0 when dof == 0)
  int rank = 0;                    // numerical rank of the design matrix
  bool full_rank = false;

  double Evaluate(double x) const;
  double Derivative(double x) const;  // dp/dx
  // Taylor coefficients about x0: p(x) = sum_k c_k (x - x0)^k, computed stably from the scaled
  // form.
  Eigen::VectorXd CoefficientsAbout(double x0) const;
  // Standard error of the fitted curve at x (from scaled_covariance).
  double StandardError(double x) const;
  std::string BriefReport() const;
};

// Weighted least squares polynomial of `degree` in 1..4 (weights >= 0, empty = all 1).
// Needs at least degree + 1 distinct x with positive weight.
PolynomialFit FitPolynomial(std::span<const double> x, std::span<const double> y, int degree,
                            std::span<const double> weights = {});

struct LackOfFitTest {
  double sse = 0.0;             // weighted residual sum of squares of the fit
  double ss_pure_error = 0.0;   // sum over groups of w (y - weighted group mean)^2
  double ss_lack_of_fit = 0.0;  // sse - ss_pure_error
  int groups = 0;               // c, number of replicate groups
  int df_pure_error = 0;        // n - c
  int df_lack_of_fit = 0;       // c - p
  double f_statistic = 0.0;     // (SSLF / df_LF) / (SSPE / df_PE)
  double p_value = 1.0;         // P(F >= f_statistic) under F(df_LF, df_PE)
  double alpha = 0.01;          // significance level used
  bool valid = false;           // false when df_LF < 1, df_PE < 1 or SSPE == 0 (see message)
  bool fit_accepted = false;    // no significant lack of fit at level alpha (p_value >= alpha)
  std::string message;
  std::string BriefReport() const;
};

// Lack-of-fit F-test of `fit` on (x, y, weights); replicate groups are given by integer labels
// (e.g. BinIndex of each point: "repeated x within bins"). The F distribution of the statistic
// assumes Var(y_i) proportional to 1/w_i. Sampling weights N/n are not such weights: with
// strongly uneven bin counts they inflate the lack-of-fit mean square (by about
// mean(1/n_b) * mean(n_b)) and bias the test toward rejection; with nearly even counts (the
// paper's simulation, ~5000 per bin) the test is as stated.
LackOfFitTest TestLackOfFit(const PolynomialFit& fit, std::span<const double> x, std::span<const double> y,
                            std::span<const double> weights, std::span<const long> group, double alpha = 0.01);

// Upper tail of the Fisher F distribution, P(F >= f) for F(d1, d2) (Boost.Math).
double FisherFUpperTail(double f, double d1, double d2);

struct MasterCurve {
  double z_max = 0.0;                 // position of the fitted curve's extremum on [lo, hi] (see by_minimum)
  double dz_max = 0.0;                // the fitted curve's value there (< 0 when by_minimum)
  bool at_boundary = false;           // the extremum is at an end of the range (no interior one)
  bool by_minimum = false;            // the curve's largest excursion is negative (drift the other way):
                                      // normalised by its minimum, so the master curve keeps its shape
  bool valid = false;                 // z_max != 0 and dz_max != 0 (else nothing can be normalised)
  std::vector<double> z_normalised;   // z / z_max for each input point
  std::vector<double> dz_normalised;  // dz / dz_max
  std::string message;
};

// Finds the fitted polynomial's maximum on [lo, hi] and normalises (z, dz) by (z_max, dz_max).
// When the minimum is larger in magnitude than the maximum (a curve below zero: the drift goes
// the other way), the minimum is used instead and `by_minimum` says so.
MasterCurve NormaliseByMaximum(const PolynomialFit& fit, double lo, double hi, std::span<const double> z,
                               std::span<const double> dz);

// The fitted polynomial's highest interior local maximum on (lo, hi): a peak, not an end of the
// range (the paper's Delta z_max of a curve that rises from the equator and falls toward the
// pole). A grid of 2000 steps, refined by Brent's method; found = false when the curve has no
// interior maximum on the range (monotone there, or a minimum only).
struct InteriorPeak {
  bool found = false;
  double z = 0.0, value = 0.0;
};
InteriorPeak InteriorMaximum(const PolynomialFit& fit, double lo, double hi);

// The paper's recipe for a drift curve, the one both the report and the tests use: bins (means,
// 95 % CIs, counts), sampling weights N/n, the weighted polynomial fit and its lack-of-fit F-test
// with replicates = points sharing a bin. The master-curve normalisation is the caller's next
// step (NormaliseByMaximum on the fit), because which range and which points it normalises is
// the caller's choice.
struct DriftAnalysisOptions {
  BinOptions bins;      // bin width (e.g. 1.25 d), origin, confidence level
  int degree = 3;       // polynomial degree, 1..4 (the paper: cubic for spheres)
  double alpha = 0.01;  // significance level of the lack-of-fit test (the paper: 1 %)
  bool IsValid(std::string* why) const;
};

struct DriftAnalysis {
  std::vector<Bin> bins;        // non-empty bins, ascending (present even when the fit failed)
  bool fit_ok = false;          // false: too few points or distinct positions for the fit
  std::string fit_message;      // why the fit failed (fit_ok = false)
  std::vector<double> weights;  // sampling weights per point (fit_ok)
  PolynomialFit fit;            // (fit_ok)
  LackOfFitTest lack_of_fit;    // (fit_ok)
  std::string BriefReport() const;
};

// z: axial positions, dz: drift per pass (same units). Throws InputError on invalid options or
// inputs of different lengths; data too thin to fit come back as fit_ok = false with the reason.
DriftAnalysis AnalyzeDrift(std::span<const double> z, std::span<const double> dz, const DriftAnalysisOptions& options);

}  // namespace tumbler::core
