#pragma once
// A PNG decoded by libpng's simplified API: width, height, RGB pixels row by row (a second reader
// of mmm-render's output, independent of lib/render).
#include <png.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mmm::test {

struct Decoded {
  int width = 0, height = 0;  // 0 when the file is not a PNG libpng can read
  std::vector<std::array<std::uint8_t, 3>> px;
};

inline Decoded decodePng(const std::string& path) {
  Decoded d;
  png_image img{};
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&img, path.c_str())) return d;
  img.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> buf(PNG_IMAGE_SIZE(img));
  if (!png_image_finish_read(&img, nullptr, buf.data(), 0, nullptr)) return d;
  d.width = int(img.width), d.height = int(img.height);
  for (std::size_t i = 0; i + 2 < buf.size(); i += 3) d.px.push_back({buf[i], buf[i + 1], buf[i + 2]});
  return d;
}

}  // namespace mmm::test
