// cxx_header.cpp - <srsw.h> from C++ (tests/header_test.sh builds this with
// g++ -std=c++11 -Wall -Wextra -Werror -pedantic and links it with
// libsrsw.a): the header parses as C++, its declarations have C linkage,
// and a round trip through the library works.
#include <srsw.h>
#include <cstdio>
#include <cstring>

int main() {
    const uint32_t w = 9, h = 11;
    static uint16_t px[w * h];
    for (size_t i = 0; i < w * h; i++) px[i] = static_cast<uint16_t>((i * 37) & 0x3ff);
    srsw_image img = {w, h, 1, 10, 0, px};

    srsw_encode_options opt;
    srsw_encode_options_default(&opt);
    opt.max_error = 0;
    opt.threads = 1;
    uint8_t *buf = nullptr;
    size_t n = 0;
    int rc = srsw_encode(&img, &opt, nullptr, 0, nullptr, &buf, &n, nullptr);
    if (rc != SRSW_OK) { std::fprintf(stderr, "cxx_header: encode: %s\n", srsw_strerror(rc)); return 1; }
    srsw_image back;
    rc = srsw_decode(buf, n, nullptr, nullptr, 0, &back);
    srsw_free(nullptr, buf);
    if (rc != SRSW_OK) { std::fprintf(stderr, "cxx_header: decode: %s\n", srsw_strerror(rc)); return 1; }
    bool same = back.width == w && back.height == h &&
                std::memcmp(back.pixels, px, sizeof px) == 0;
    srsw_free(nullptr, back.pixels);
    if (!same) { std::fprintf(stderr, "cxx_header: lossless round trip differs\n"); return 1; }
    std::printf("cxx_header: ok (srsw %s from C++)\n", SRSW_VERSION_STRING);
    return 0;
}
