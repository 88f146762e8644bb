// PNG in memory through libpng's classic API (the simplified png_image API applies gamma
// conversions to 16-bit data, which would corrupt depth images).
#include "raygrasp/geometry/png.hpp"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

namespace {

// libpng's error callback target: the message, kept for the InputError after the longjmp.
struct ErrorSink {
  char message[256] = {0};
};

struct ReadState : ErrorSink {
  const std::string* bytes = nullptr;
  std::size_t pos = 0;
};

struct WriteState : ErrorSink {
  std::string out;
};

void onError(png_structp png, png_const_charp msg) {
  auto* st = static_cast<ErrorSink*>(png_get_error_ptr(png));
  if (st) std::snprintf(st->message, sizeof(st->message), "%s", msg ? msg : "libpng error");
  png_longjmp(png, 1);
}
void onWarning(png_structp, png_const_charp) {}  // warnings (e.g. bad CRC in ancillary chunks) are not errors

void readBytes(png_structp png, png_bytep out, png_size_t n) {
  auto* st = static_cast<ReadState*>(png_get_io_ptr(png));
  if (st->bytes->size() - st->pos < n) png_error(png, "file is truncated");
  std::memcpy(out, st->bytes->data() + st->pos, n);
  st->pos += n;
}

void writeBytes(png_structp png, png_bytep data, png_size_t n) {
  static_cast<WriteState*>(png_get_io_ptr(png))->out.append(reinterpret_cast<const char*>(data), n);
}
void flushNothing(png_structp) {}

// Everything that must survive a longjmp lives here, outside the setjmp frame's locals.
struct Decoder {
  ReadState st;
  png_structp png = nullptr;
  png_infop info = nullptr;
  std::vector<png_byte> pixels;
  std::vector<png_bytep> rows;
  PngImage img;
  ~Decoder() {
    if (png) png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
  }
};

bool decodeInto(Decoder& d) {
  if (setjmp(png_jmpbuf(d.png))) return false;
  png_set_read_fn(d.png, &d.st, readBytes);
  // Depth sensors write large frames; refuse absurd sizes before allocating.
  png_set_user_limits(d.png, 20000, 20000);
  png_read_info(d.png, d.info);
  const png_byte color = png_get_color_type(d.png, d.info);
  const png_byte depth = png_get_bit_depth(d.png, d.info);
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(d.png);
  if (color == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(d.png);
  if (png_get_valid(d.png, d.info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(d.png);
  if (png_get_interlace_type(d.png, d.info) != PNG_INTERLACE_NONE) png_set_interlace_handling(d.png);
  png_read_update_info(d.png, d.info);
  d.img.width = static_cast<int>(png_get_image_width(d.png, d.info));
  d.img.height = static_cast<int>(png_get_image_height(d.png, d.info));
  d.img.channels = png_get_channels(d.png, d.info);
  d.img.bit_depth = png_get_bit_depth(d.png, d.info);
  const std::size_t rowbytes = png_get_rowbytes(d.png, d.info);
  d.pixels.assign(rowbytes * static_cast<std::size_t>(d.img.height), 0);  // a member: libpng may longjmp past here
  d.rows.resize(static_cast<std::size_t>(d.img.height));
  for (int y = 0; y < d.img.height; ++y) d.rows[y] = d.pixels.data() + rowbytes * y;
  png_read_image(d.png, d.rows.data());
  png_read_end(d.png, nullptr);
  const std::size_t n = static_cast<std::size_t>(d.img.width) * d.img.height * d.img.channels;
  d.img.samples.resize(n);
  if (d.img.bit_depth == 16) {
    for (int y = 0; y < d.img.height; ++y)
      for (std::size_t i = 0; i < static_cast<std::size_t>(d.img.width) * d.img.channels; ++i) {
        const png_byte* p = d.rows[y] + 2 * i;  // PNG stores 16-bit samples big-endian
        d.img.samples[static_cast<std::size_t>(y) * d.img.width * d.img.channels + i] =
            static_cast<std::uint16_t>((p[0] << 8) | p[1]);
      }
  } else {
    for (int y = 0; y < d.img.height; ++y)
      for (std::size_t i = 0; i < static_cast<std::size_t>(d.img.width) * d.img.channels; ++i)
        d.img.samples[static_cast<std::size_t>(y) * d.img.width * d.img.channels + i] = d.rows[y][i];
  }
  return true;
}

struct Encoder {
  WriteState st;
  png_structp png = nullptr;
  png_infop info = nullptr;
  std::vector<png_byte> pixels;
  std::vector<png_bytep> rows;
  ~Encoder() {
    if (png) png_destroy_write_struct(&png, info ? &info : nullptr);
  }
};

bool encodeInto(Encoder& e, const PngImage& img) {
  if (setjmp(png_jmpbuf(e.png))) return false;
  static const int kColor[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                PNG_COLOR_TYPE_RGBA};
  png_set_write_fn(e.png, &e.st, writeBytes, flushNothing);
  png_set_IHDR(e.png, e.info, img.width, img.height, img.bit_depth, kColor[img.channels], PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  // Speed over size: pictures are written on every scan and plan (the scan flow's picture was
  // 13 % of its instructions at level 6 with adaptive filters, callgrind); SUB suits rendered
  // images, and level 2 loses little against 6 on them.
  png_set_filter(e.png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_set_compression_level(e.png, 2);
  png_write_info(e.png, e.info);
  png_write_image(e.png, e.rows.data());
  png_write_end(e.png, nullptr);
  return true;
}

}  // namespace

PngImage decodePng(const std::string& bytes, const std::string& what) {
  if (bytes.size() < 8 || png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, 8) != 0)
    throw InputError(what + ": not a PNG file (bad signature)");
  Decoder d;
  d.st.bytes = &bytes;
  d.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, static_cast<ErrorSink*>(&d.st), onError, onWarning);
  if (!d.png) throw std::bad_alloc();
  d.info = png_create_info_struct(d.png);
  if (!d.info) throw std::bad_alloc();
  if (!decodeInto(d)) throw InputError(what + ": broken PNG (" + std::string(d.st.message) + ")");
  return std::move(d.img);
}

std::string encodePng(const PngImage& img) {
  if (img.width < 1 || img.height < 1 || img.width > 100000 || img.height > 100000)
    throw InputError("encodePng: image size " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                     " is out of range");
  if (img.channels < 1 || img.channels > 4)
    throw InputError("encodePng: channels must be 1..4, found " + std::to_string(img.channels));
  if (img.bit_depth != 8 && img.bit_depth != 16)
    throw InputError("encodePng: bit depth must be 8 or 16, found " + std::to_string(img.bit_depth));
  const std::size_t per_row = static_cast<std::size_t>(img.width) * img.channels;
  if (img.samples.size() != per_row * img.height)
    throw InputError("encodePng: expected " + std::to_string(per_row * img.height) + " samples, found " +
                     std::to_string(img.samples.size()));
  Encoder e;
  const std::size_t bytes_per_sample = img.bit_depth / 8;
  e.pixels.resize(per_row * img.height * bytes_per_sample);
  for (std::size_t i = 0; i < img.samples.size(); ++i) {
    const std::uint16_t s = img.samples[i];
    if (img.bit_depth == 8) {
      if (s > 255) throw InputError("encodePng: 8-bit sample " + std::to_string(s) + " > 255");
      e.pixels[i] = static_cast<png_byte>(s);
    } else {
      e.pixels[2 * i] = static_cast<png_byte>(s >> 8);
      e.pixels[2 * i + 1] = static_cast<png_byte>(s & 0xff);
    }
  }
  e.rows.resize(img.height);
  for (int y = 0; y < img.height; ++y) e.rows[y] = e.pixels.data() + per_row * bytes_per_sample * y;
  e.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, static_cast<ErrorSink*>(&e.st), onError, onWarning);
  if (!e.png) throw std::bad_alloc();
  e.info = png_create_info_struct(e.png);
  if (!e.info) throw std::bad_alloc();
  if (!encodeInto(e, img)) throw InputError("encodePng: " + std::string(e.st.message));
  return std::move(e.st.out);
}

}  // namespace raygrasp
