#pragma once

#include <cstdint>
#include <vector>

#include "ems/image_t.hpp"

// The one codec of image_t, for every floor: the renderer encodes, the policies and the
// log readers decode.
namespace ems::lcmtypes {

// An image_t of `width` x `height` rows-top-down RGB pixels: raw (quality 0) or JPEG of
// that quality (1..100). Throws std::invalid_argument when the pixels do not fill the
// size, or for a quality outside 0..100.
image_t EncodeImage(int width, int height, std::vector<uint8_t> rgb, int jpeg_quality, int64_t utime);

// The RGB pixels of `image` (width x height x 3, rows top-down), decoded from JPEG when it
// is one. Throws std::invalid_argument naming what is wrong: a raw image whose data does
// not fill its size, a JPEG that does not decode to its size, an unknown pixel format.
std::vector<uint8_t> DecodeImage(const image_t& image);

}  // namespace ems::lcmtypes
