// write_cmyk_jpeg OUT_DIR: the CMYK and YCCK JPEGs of the parity images
// (make_parity_images.py writes the rest), which OpenImageIO cannot write:
// its reader converts them to RGB itself, and tessera-validate's decoder
// copies that conversion (worker/render/decode/jpeg.cpp).
#include <cstdio>  // jpeglib.h needs FILE

#include <jpeglib.h>

#include <random>
#include <string>
#include <vector>

namespace {

void write(const std::string& path, J_COLOR_SPACE stored, bool progressive) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return;
  jpeg_compress_struct c;
  jpeg_error_mgr err;
  c.err = jpeg_std_error(&err);
  jpeg_create_compress(&c);
  jpeg_stdio_dest(&c, f);
  c.image_width = 29;
  c.image_height = 17;
  c.input_components = 4;
  c.in_color_space = JCS_CMYK;
  jpeg_set_defaults(&c);
  jpeg_set_colorspace(&c, stored);
  if (progressive) jpeg_simple_progression(&c);
  jpeg_start_compress(&c, TRUE);
  std::mt19937 rnd(18);
  std::vector<unsigned char> row(29 * 4);
  while (c.next_scanline < c.image_height) {
    for (auto& v : row) v = (unsigned char)(rnd() & 0xff);
    JSAMPROW r = row.data();
    jpeg_write_scanlines(&c, &r, 1);
  }
  jpeg_finish_compress(&c);
  jpeg_destroy_compress(&c);
  std::fclose(f);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string dir = argv[1];
  write(dir + "/cmyk.jpg", JCS_CMYK, false);
  write(dir + "/ycck.jpg", JCS_YCCK, false);
  write(dir + "/ycck_progressive.jpg", JCS_YCCK, true);
  return 0;
}
