#include "image.hpp"

#include <stb_image.h>
#include <stb_image_write.h>

#include <algorithm>
#include <cstdlib>

namespace exotune::ui {

RgbImage FromGlRgba(const std::uint8_t* rgba, int width, int height, int x, int y, int w, int h) {
  if (w <= 0 || h <= 0) {
    x = y = 0;
    w = width;
    h = height;
  }
  x = std::clamp(x, 0, width);
  y = std::clamp(y, 0, height);
  w = std::clamp(w, 0, width - x);
  h = std::clamp(h, 0, height - y);
  RgbImage img;
  img.width = w;
  img.height = h;
  img.rgb.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3);
  for (int r = 0; r < h; ++r) {
    const int src_row = height - 1 - (y + r);  // GL rows run bottom-up
    const std::uint8_t* src = rgba + (static_cast<std::size_t>(src_row) * width + x) * 4;
    std::uint8_t* dst = img.rgb.data() + static_cast<std::size_t>(r) * w * 3;
    for (int c = 0; c < w; ++c) {
      dst[c * 3 + 0] = src[c * 4 + 0];
      dst[c * 3 + 1] = src[c * 4 + 1];
      dst[c * 3 + 2] = src[c * 4 + 2];
    }
  }
  return img;
}

std::string WritePng(const std::string& path, const RgbImage& img) {
  if (img.width <= 0 || img.height <= 0) return "empty image";
  stbi_write_png_compression_level = 9;
  if (!stbi_write_png(path.c_str(), img.width, img.height, 3, img.rgb.data(), img.width * 3))
    return "cannot write " + path;
  return {};
}

std::string ReadPng(const std::string& path, RgbImage* img) {
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &n, 3);
  if (!data)
    return "cannot read " + path + ": " + (stbi_failure_reason() ? stbi_failure_reason() : "?");
  img->width = w;
  img->height = h;
  img->rgb.assign(data, data + static_cast<std::size_t>(w) * h * 3);
  stbi_image_free(data);
  return {};
}

ImageDiff CompareImages(const RgbImage& golden, const RgbImage& actual, int tol) {
  ImageDiff d;
  d.same_size = golden.width == actual.width && golden.height == actual.height;
  if (!d.same_size) return d;
  d.diff = golden;
  const std::size_t px = static_cast<std::size_t>(golden.width) * golden.height;
  for (std::size_t i = 0; i < px; ++i) {
    int m = 0;
    for (int c = 0; c < 3; ++c)
      m = std::max(m, std::abs(int(golden.rgb[i * 3 + c]) - int(actual.rgb[i * 3 + c])));
    d.max_delta = std::max(d.max_delta, m);
    std::uint8_t* o = &d.diff.rgb[i * 3];
    if (m > tol) {
      ++d.differing;
      o[0] = 255;
      o[1] = 0;
      o[2] = 0;
    } else {  // faded golden for context
      for (int c = 0; c < 3; ++c) o[c] = static_cast<std::uint8_t>(191 + o[c] / 4);
    }
  }
  d.fraction = px ? double(d.differing) / double(px) : 0.0;
  return d;
}

}  // namespace exotune::ui
