// RGB images: PNG files (stb_image_write / stb_image from libstb) and the comparison
// used by the screenshot tests. Alpha is dropped on purpose: the OpenGL2 and OpenGL3
// backends agree in RGB but not in alpha (STACK.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace exotune::ui {

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, top row first, 3 bytes a pixel
};

// From a bottom-up RGBA buffer as glReadPixels returns it; crop x, y, w, h is in
// top-down pixel coordinates (w or h 0: the whole image).
RgbImage FromGlRgba(const std::uint8_t* rgba, int width, int height, int x = 0, int y = 0,
                    int w = 0, int h = 0);
// Write / read an RGB PNG. Return an empty string or the error.
std::string WritePng(const std::string& path, const RgbImage& img);
std::string ReadPng(const std::string& path, RgbImage* img);

struct ImageDiff {
  bool same_size = false;
  std::int64_t differing = 0;  // pixels with any channel beyond the tolerance
  int max_delta = 0;           // largest channel difference
  double fraction = 0.0;       // differing / pixels
  RgbImage diff;               // differing pixels red over a faded copy of the golden
};
ImageDiff CompareImages(const RgbImage& golden, const RgbImage& actual, int channel_tolerance);

}  // namespace exotune::ui
