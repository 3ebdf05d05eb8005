#pragma once
// Sub-pixel localisation of a bright spot (the tracer, in its colour channel) on a float image.
//
// Pixel convention (OpenCV): the centre of pixel (i, j) (column i, row j) is at (x, y) = (i, j);
// the centre of the top-left pixel is (0, 0).
//
// Methods:
//  - kCentroid: intensity-weighted centroid of the background-subtracted window (background =
//    median of the window's border pixels), re-centred on the estimate twice.
//  - kGaussian: the centroid refined by a least-squares fit of
//      I(x, y) = b + A exp(-((x - x0)^2 + (y - y0)^2) / (2 s^2))
//    with Ceres' TinySolver (Levenberg-Marquardt on dense normal equations, analytic Jacobian)
//    over the window.
//  - kRadialSymmetry: Parthasarathy, Nature Methods 9, 724 (2012): the point closest, in
//    weighted least squares, to the lines through every pixel corner along the local intensity
//    gradient (Roberts cross, 3x3 smoothing, weights |grad|^2 / distance to the centroid).
//    Closed form; no iterations.
//  - kDisk: the centroid of the bead's coverage, for a bead seen as a disk (shaded, with a
//    highlight, motion-blurred along a line): v = I - b (b = median of the window border,
//    s_b = 1.4826 x its median absolute deviation); L = the 15th percentile of v over the
//    pixels above half the window's largest v (about the bead's limb, the darkest of its fully
//    covered pixels); a pixel weighs clamp((v - t) / (L - t), 0, 1), t = min(2 s_b, L / 10),
//    except the pixels below L that the window border cannot reach through other such pixels
//    (holes: a highlight, noise), which weigh 1. Inside the bead the weight is 1 whatever the
//    shading or a highlight do, on its rim it follows the pixel's coverage (the limb's v times
//    the covered fraction), outside it is 0: the centroid of the disk's area, its geometric
//    centre. Re-centred on the estimate twice.
// The window is a square of half size `half_window` around the rounded start, clipped to the
// image (a spot on the border keeps the pixels it has).
#include <string>

#include <Eigen/Core>

namespace tumbler::imaging {

enum class LocalizeMethod { kCentroid, kGaussian, kRadialSymmetry, kDisk };
const char* ToString(LocalizeMethod m);  // "centroid" | "gaussian" | "radial-symmetry" | "disk"
bool ParseLocalizeMethod(const std::string& text, LocalizeMethod* m);

// A non-owning view of a float image, row-major; pixel (x, y) at data[y * stride + x].
struct FloatView {
  int width = 0;
  int height = 0;
  int stride = 0;  // floats per row
  const float* data = nullptr;
  float at(int x, int y) const { return data[static_cast<long>(y) * stride + x]; }
};

struct LocalizeOptions {
  LocalizeMethod method = LocalizeMethod::kDisk;
  int half_window = 6;       // px; the window is (2 h + 1)^2 pixels, clipped to the image
  double sigma_guess = 2.0;  // px; start of the Gaussian width (kGaussian)
  int max_iterations = 30;   // kGaussian
  bool IsValid(std::string* why) const;
};

struct SpotEstimate {
  bool ok = false;                 // false: too few pixels, singular system, fit diverged
  Eigen::Vector2d position{0, 0};  // px, OpenCV convention
  double amplitude = 0.0;          // A (kGaussian) or peak above background (others)
  double sigma = 0.0;              // s, px (kGaussian; 0 otherwise)
  double background = 0.0;         // b
  int iterations = 0;              // solver iterations (kGaussian)
  int pixels = 0;                  // pixels in the window
};

SpotEstimate LocalizeSpot(const FloatView& image, const Eigen::Vector2d& start, const LocalizeOptions& options);

}  // namespace tumbler::imaging
