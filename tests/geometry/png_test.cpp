// PNG decoding against files made by an independent encoder (Python's zlib + struct, bytes below),
// encode/decode round trips, and refusal of broken input.
#include "raygrasp/geometry/png.hpp"

#include <gtest/gtest.h>

#include <random>

#include "raygrasp/geometry/error.hpp"

using raygrasp::decodePng;
using raygrasp::encodePng;
using raygrasp::InputError;
using raygrasp::PngImage;

namespace {

// 3x2 8-bit RGB: red, green, blue / (10,20,30), (40,50,60), (70,80,90).
const unsigned char kRgbBytes[] = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52,
    0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x02, 0x08, 0x02, 0x00, 0x00, 0x00, 0x12, 0x16, 0xf1,
    0x4d, 0x00, 0x00, 0x00, 0x17, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0xf8, 0xcf, 0xc0, 0xc0,
    0x00, 0xc1, 0x5c, 0x22, 0x72, 0x1a, 0x46, 0x36, 0x6e, 0x01, 0x51, 0x00, 0x33, 0x59, 0x04, 0xc0,
    0xe4, 0x24, 0x98, 0xcb, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82,
};
const std::string kRgb3x2(reinterpret_cast<const char*>(kRgbBytes), sizeof(kRgbBytes));
// 2x2 16-bit grey (a depth image in mm): 1000, 65535 / 0, 4242.
const unsigned char kGreyBytes[] = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00, 0x00, 0x00,
    0x02, 0x00, 0x00, 0x00, 0x02, 0x10, 0x00, 0x00, 0x00, 0x00, 0x07, 0x4d, 0x8e, 0xbb, 0x00, 0x00, 0x00, 0x12, 0x49,
    0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0x60, 0x7e, 0xf1, 0xff, 0x3f, 0x03, 0x03, 0x83, 0xc0, 0x24, 0x00, 0x15, 0x0a,
    0x03, 0x8c, 0xe8, 0xc8, 0x6f, 0xa0, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82,
};
const std::string kGrey16(reinterpret_cast<const char*>(kGreyBytes), sizeof(kGreyBytes));

TEST(Png, DecodesAnIndependentlyEncoded8BitRgbImage) {
  const PngImage img = decodePng(kRgb3x2, "rgb.png");
  EXPECT_EQ(img.width, 3);
  EXPECT_EQ(img.height, 2);
  EXPECT_EQ(img.channels, 3);
  EXPECT_EQ(img.bit_depth, 8);
  const std::vector<std::uint16_t> want = {255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 20, 30, 40, 50, 60, 70, 80, 90};
  EXPECT_EQ(img.samples, want);
}

TEST(Png, Keeps16BitDepthValuesRaw) {
  const PngImage img = decodePng(kGrey16, "depth.png");
  EXPECT_EQ(img.channels, 1);
  EXPECT_EQ(img.bit_depth, 16);
  const std::vector<std::uint16_t> want = {1000, 65535, 0, 4242};
  EXPECT_EQ(img.samples, want);
}

TEST(Png, RoundTripsEveryChannelCountAndDepth) {
  std::mt19937 rng(7);
  for (int depth : {8, 16})
    for (int ch = 1; ch <= 4; ++ch) {
      PngImage img;
      img.width = 17;
      img.height = 5;
      img.channels = ch;
      img.bit_depth = depth;
      std::uniform_int_distribution<int> d(0, depth == 8 ? 255 : 65535);
      for (int i = 0; i < img.width * img.height * ch; ++i) img.samples.push_back(static_cast<std::uint16_t>(d(rng)));
      const PngImage back = decodePng(encodePng(img), "rt.png");
      EXPECT_EQ(back.width, img.width);
      EXPECT_EQ(back.height, img.height);
      EXPECT_EQ(back.channels, ch);
      EXPECT_EQ(back.bit_depth, depth);
      EXPECT_EQ(back.samples, img.samples) << ch << " channels, " << depth << " bit";
    }
}

TEST(Png, RefusesBrokenInputNamingTheFile) {
  for (const std::string& bad : {std::string(), std::string("hello world"), kRgb3x2.substr(0, 40),
                                 kRgb3x2.substr(0, 8) + std::string(100, '\x07')}) {
    try {
      decodePng(bad, "bad.png");
      ADD_FAILURE() << "accepted " << bad.size() << " bytes";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("bad.png: ", 0), 0u) << e.what();
    }
  }
  std::string flipped = kRgb3x2;
  flipped[45] ^= 0x55;  // inside the compressed data: CRC and/or inflate fail
  EXPECT_THROW(decodePng(flipped, "x.png"), InputError);
}

TEST(Png, RefusesInconsistentImagesToEncode) {
  PngImage img;
  img.width = 2;
  img.height = 2;
  img.channels = 3;
  img.samples.assign(11, 0);
  EXPECT_THROW(encodePng(img), InputError);  // 12 samples needed
  img.samples.assign(12, 300);
  EXPECT_THROW(encodePng(img), InputError);  // > 255 at 8 bits
  img.samples.assign(12, 0);
  img.channels = 5;
  EXPECT_THROW(encodePng(img), InputError);
}

}  // namespace
