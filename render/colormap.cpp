#include "render/colormap.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ss {

namespace {

Rgbf viridis(double t) {
  t = std::clamp(t, 0.0, 1.0);
  // Polynomial fit of viridis (coefficients of c0 + c1 t + ... + c6 t^6 per channel).
  static const double c[7][3] = {
      {0.2777273272234177, 0.005407344544966578, 0.3340998053353061},
      {0.1050930431085774, 1.404613529898575, 1.384590162594685},
      {-0.3308618287255563, 0.214847559468213, 0.09509516302823659},
      {-4.634230498983486, -5.799100973351585, -19.33244095627987},
      {6.228269936347081, 14.17993336680509, 56.69055260068105},
      {4.776384997670288, -13.74514537774601, -65.35303263337234},
      {-5.435455855934631, 4.645852612178535, 26.3124352495832}};
  double out[3];
  for (int ch = 0; ch < 3; ++ch) {
    double v = c[6][ch];
    for (int k = 5; k >= 0; --k) v = v * t + c[k][ch];
    out[ch] = std::clamp(v, 0.0, 1.0);
  }
  return {static_cast<float>(out[0]), static_cast<float>(out[1]), static_cast<float>(out[2])};
}

double linear_to_srgb(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
}

// OKLab (Ottosson 2020) -> sRGB.
Rgbf oklab_to_srgb(double L, double a, double b) {
  const double l_ = L + 0.3963377774 * a + 0.2158037573 * b;
  const double m_ = L - 0.1055613458 * a - 0.0638541728 * b;
  const double s_ = L - 0.0894841775 * a - 1.2914855480 * b;
  const double l = l_ * l_ * l_, m = m_ * m_ * m_, s = s_ * s_ * s_;
  const double R = 4.0767416621 * l - 3.3077115913 * m + 0.2309699292 * s;
  const double G = -1.2684380046 * l + 2.6097574011 * m - 0.3413193965 * s;
  const double B = -0.0041960863 * l - 0.7034186147 * m + 1.7076147010 * s;
  return {static_cast<float>(linear_to_srgb(R)), static_cast<float>(linear_to_srgb(G)),
          static_cast<float>(linear_to_srgb(B))};
}

Rgbf oklch_cyclic(double t) {
  t -= std::floor(t);
  // Lightness and chroma chosen so that the whole hue circle stays inside sRGB; hue 29 deg is red.
  const double L = 0.68, C = 0.115, hue = (29.0 + 360.0 * t) * M_PI / 180.0;
  return oklab_to_srgb(L, C * std::cos(hue), C * std::sin(hue));
}

}  // namespace

const std::vector<std::string>& colormap_names() {
  static const std::vector<std::string> names = {"viridis", "grey", "oklch_cyclic"};
  return names;
}

bool colormap_is_cyclic(const std::string& name) { return name == "oklch_cyclic"; }

Rgbf colormap(const std::string& name, double t) {
  if (name == "viridis") return viridis(t);
  if (name == "grey") {
    float v = static_cast<float>(std::clamp(t, 0.0, 1.0));
    return {v, v, v};
  }
  if (name == "oklch_cyclic") return oklch_cyclic(t);
  std::string known;
  for (const auto& n : colormap_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown colour map '" + name + "' (known: " + known + ")");
}

Rgba to_rgba8(Rgbf c, float alpha) {
  auto q = [](float v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); };
  return {q(c.r), q(c.g), q(c.b), q(alpha)};
}

}  // namespace ss
