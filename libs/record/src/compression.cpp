// Chunk compression: zstd and the LZ4 frame format.
#include <lz4frame.h>
#include <zstd.h>

#include "armada/record/mcap.hpp"

namespace armada::record::detail {
namespace {

/// zstd level 1: the recorder runs next to the simulation, so speed matters more than ratio.
constexpr int zstd_level = 1;

struct lz4_dctx_deleter {
  void operator()(LZ4F_dctx* d) const { LZ4F_freeDecompressionContext(d); }
};

}  // namespace

std::string_view compression_name(compression c) {
  switch (c) {
    case compression::zstd: return "zstd";
    case compression::lz4: return "lz4";
    case compression::none: break;
  }
  return "";
}

void compress(compression c, std::span<const std::byte> in, std::vector<std::byte>& out) {
  if (c == compression::zstd) {
    out.resize(ZSTD_compressBound(in.size()));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), zstd_level);
    if (ZSTD_isError(n) != 0)
      throw std::runtime_error(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
    out.resize(n);
  } else if (c == compression::lz4) {
    LZ4F_preferences_t prefs{};
    prefs.frameInfo.contentSize = in.size();
    out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
    const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
    if (LZ4F_isError(n) != 0)
      throw std::runtime_error(std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
    out.resize(n);
  } else {
    out.assign(in.begin(), in.end());
  }
}

namespace {

void decompress_zstd(std::span<const std::byte> in, std::uint64_t size, std::vector<std::byte>& out) {
  const unsigned long long stated = ZSTD_getFrameContentSize(in.data(), in.size());
  if (stated == ZSTD_CONTENTSIZE_ERROR)
    throw std::runtime_error("not a zstd frame");
  if (stated != ZSTD_CONTENTSIZE_UNKNOWN && stated != size)
    throw std::runtime_error("the zstd frame holds " + std::to_string(stated) + " bytes, the chunk says " +
                             std::to_string(size));
  out.resize(static_cast<std::size_t>(size));
  const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
  if (ZSTD_isError(n) != 0)
    throw std::runtime_error(std::string("zstd decompression failed: ") + ZSTD_getErrorName(n));
  if (n != out.size())
    throw std::runtime_error("zstd data gives " + std::to_string(n) + " bytes, the chunk says " +
                             std::to_string(out.size()));
}

void decompress_lz4(std::span<const std::byte> in, std::uint64_t size, std::vector<std::byte>& out) {
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION)) != 0)
    throw std::runtime_error("cannot create an lz4 decompression context");
  const std::unique_ptr<LZ4F_dctx, lz4_dctx_deleter> dctx(raw);
  LZ4F_frameInfo_t info{};
  std::size_t in_pos = in.size();  // in: what may be read; out: what the frame header took
  const std::size_t r = LZ4F_getFrameInfo(dctx.get(), &info, in.data(), &in_pos);
  if (LZ4F_isError(r) != 0)
    throw std::runtime_error(std::string("not an lz4 frame: ") + LZ4F_getErrorName(r));
  if (info.contentSize != 0 && info.contentSize != size)
    throw std::runtime_error("the lz4 frame holds " + std::to_string(info.contentSize) + " bytes, the chunk says " +
                             std::to_string(size));
  out.resize(static_cast<std::size_t>(size));
  std::size_t out_pos = 0;
  for (;;) {
    std::size_t in_n = in.size() - in_pos, out_n = out.size() - out_pos;
    const std::size_t hint =
        LZ4F_decompress(dctx.get(), out.data() + out_pos, &out_n, in.data() + in_pos, &in_n, nullptr);
    if (LZ4F_isError(hint) != 0)
      throw std::runtime_error(std::string("lz4 decompression failed: ") + LZ4F_getErrorName(hint));
    in_pos += in_n;
    out_pos += out_n;
    if (hint == 0)
      break;  // frame complete
    if (in_n == 0 && out_n == 0)
      throw std::runtime_error(in_pos == in.size() ? "lz4 frame is cut short" : "lz4 data is larger than the chunk says");
  }
  if (out_pos != out.size())
    throw std::runtime_error("lz4 data gives " + std::to_string(out_pos) + " bytes, the chunk says " +
                             std::to_string(out.size()));
}

}  // namespace

void decompress(std::string_view algorithm, std::span<const std::byte> in, std::uint64_t uncompressed_size,
                std::vector<std::byte>& out) {
  if (algorithm != "zstd" && algorithm != "lz4")
    throw std::runtime_error("unsupported compression \"" + std::string(algorithm) + "\"");
  // A damaged size field must not make us allocate gigabytes: both frames usually state their
  // content size, which must agree; and neither format compresses by more than about 1:32768.
  if (uncompressed_size > (std::uint64_t{in.size()} << 16) + (1u << 20))
    throw std::runtime_error("implausible uncompressed size " + std::to_string(uncompressed_size) + " for " +
                             std::to_string(in.size()) + " compressed bytes");
  if (algorithm == "zstd")
    decompress_zstd(in, uncompressed_size, out);
  else
    decompress_lz4(in, uncompressed_size, out);
}

}  // namespace armada::record::detail
