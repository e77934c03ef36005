// The .npz reader: what NpzWriter writes reads back exactly; damaged
// archives give a status naming the problem.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "aimppi/sim/npz.hpp"
#include "aimppi/sim/npz_reader.hpp"

namespace aimppi::sim {
namespace {

std::vector<std::uint8_t> sample_archive() {
  NpzWriter w;
  w.add_f64("x", {2, 3}, {1, 2, 3, 4, 5, 6});
  w.add_f32("y", {4}, {0.5f, -1.0f, 2.0f, 3.5f});
  w.add_i32("empty", {0, 5}, {});
  w.add_u8("flags", {3}, {1, 0, 1});
  w.add_text("meta", "{\"k\": 1}");
  return w.bytes();
}

TEST(NpzReader, ReadsWhatTheWriterWrote) {
  const auto bytes = sample_archive();
  std::vector<NpyArray> a;
  ASSERT_TRUE(read_npz(bytes.data(), bytes.size(), &a).is_ok());
  ASSERT_EQ(a.size(), 5u);
  EXPECT_EQ(a[0].name, "x");
  EXPECT_EQ(a[0].descr, "<f8");
  EXPECT_EQ(a[0].shape, (std::vector<std::size_t>{2, 3}));
  ASSERT_EQ(a[0].data.size(), 48u);
  double v[6];
  std::memcpy(v, a[0].data.data(), 48);
  EXPECT_EQ(v[5], 6.0);
  EXPECT_EQ(a[1].descr, "<f4");
  EXPECT_EQ(a[2].shape, (std::vector<std::size_t>{0, 5}));
  EXPECT_TRUE(a[2].data.empty());
  EXPECT_EQ(a[3].descr, "|u1");
  EXPECT_EQ(std::string(a[4].data.begin(), a[4].data.end()), "{\"k\": 1}");
  EXPECT_FALSE(a[4].fortran_order);
}

TEST(NpzReader, DamageIsNamed) {
  const auto good = sample_archive();
  std::vector<NpyArray> a;
  auto message = [&](std::vector<std::uint8_t> b) {
    const Status s = read_npz(b.data(), b.size(), &a);
    EXPECT_FALSE(s.is_ok());
    EXPECT_TRUE(a.empty());
    return std::string(s.message());
  };
  EXPECT_NE(message({}).find("end-of-central-directory"), std::string::npos);
  auto cut = good;
  cut.resize(good.size() / 2);
  EXPECT_NE(message(cut).find("npz:"), std::string::npos);
  auto flipped = good;
  flipped[100] ^= 0x10;  // inside the first member's data: its CRC no longer matches
  EXPECT_NE(message(flipped).find("CRC-32"), std::string::npos);
  auto compressed = good;
  // The first central entry's method field (the directory starts after all members).
  for (std::size_t i = 0; i + 4 <= compressed.size(); ++i) {
    if (compressed[i] == 0x50 && compressed[i + 1] == 0x4b && compressed[i + 2] == 1 &&
        compressed[i + 3] == 2) {
      compressed[i + 10] = 8;
      break;
    }
  }
  EXPECT_NE(message(compressed).find("compressed"), std::string::npos);
}

TEST(NpzReader, MissingFileIsIoError) {
  std::vector<NpyArray> a;
  EXPECT_EQ(read_npz_file("/nonexistent/x.npz", &a).code(), StatusCode::kIoError);
}

}  // namespace
}  // namespace aimppi::sim
