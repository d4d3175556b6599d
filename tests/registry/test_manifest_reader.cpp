// The ELF manifest reader on real libraries, synthetic images and corrupted bytes.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "elf_builder.hpp"
#include "mppi/registry.hpp"

namespace {

using mppi_test::make_elf;
using mppi_test::make_manifest;
using mppi_test::records;

const std::string kGood = std::string(MPPI_REG_TEST_PLUGINS) + "/good/libtest_reg_good.so";

std::vector<unsigned char> slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(f), {});
}

bool parse(const std::vector<unsigned char>& bytes, std::vector<mppi::Manifest>* out,
           std::string* err) {
  return mppi::read_manifests_from_memory(bytes.data(), bytes.size(), out, err);
}

TEST(ManifestReader, RealLibraryWithTwoPlugins) {
  std::vector<mppi::Manifest> ms;
  std::string err;
  ASSERT_TRUE(mppi::read_manifests(kGood, &ms, &err)) << err;
  ASSERT_EQ(ms.size(), 2u);
  std::vector<std::string> names{ms[0].name, ms[1].name};
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names[0], "reg_good_cost");
  EXPECT_EQ(names[1], "reg_good_sampler");
  // The file and memory readers agree.
  std::vector<mppi::Manifest> ms2;
  ASSERT_TRUE(parse(slurp(kGood), &ms2, &err)) << err;
  ASSERT_EQ(ms2.size(), 2u);
  EXPECT_EQ(std::string(ms2[0].name), std::string(ms[0].name));
}

TEST(ManifestReader, FileErrors) {
  std::vector<mppi::Manifest> ms;
  std::string err;
  EXPECT_FALSE(mppi::read_manifests("/nonexistent/libx.so", &ms, &err));
  EXPECT_NE(err.find("cannot open"), std::string::npos) << err;
  EXPECT_FALSE(mppi::read_manifests(MPPI_REG_TEST_PLUGINS, &ms, &err));
  EXPECT_EQ(err, "not a regular file");
  EXPECT_FALSE(mppi::read_manifests(std::string(MPPI_REG_TEST_PLUGINS) + "/junk/libbroken.so", &ms, &err));
  EXPECT_EQ(err, "not an ELF file");
}

TEST(ManifestReader, TruncatedFileOnDisk) {
  const auto bytes = slurp(kGood);
  const std::string path = ::testing::TempDir() + "mppi_truncated_" + std::to_string(::getpid()) + ".so";
  {
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size() / 2));
  }
  std::vector<mppi::Manifest> ms;
  std::string err;
  EXPECT_FALSE(mppi::read_manifests(path, &ms, &err));
  EXPECT_EQ(err, "truncated section header table");
  EXPECT_TRUE(ms.empty());
  std::remove(path.c_str());
}

TEST(ManifestReader, SyntheticImages) {
  std::vector<mppi::Manifest> ms;
  std::string err;
  auto a = make_manifest("alpha", mppi::PluginKind::kCost);
  auto b = make_manifest("beta", mppi::PluginKind::kTransport);
  ASSERT_TRUE(parse(make_elf(records({a, b})), &ms, &err)) << err;
  ASSERT_EQ(ms.size(), 2u);
  EXPECT_STREQ(ms[1].name, "beta");
  EXPECT_EQ(ms[1].kind, static_cast<std::uint32_t>(mppi::PluginKind::kTransport));

  EXPECT_FALSE(parse(make_elf(records({a}), ".other"), &ms, &err));
  EXPECT_EQ(err, "no .mppi_manifest section (not an mppi plugin)");
  EXPECT_TRUE(ms.empty());

  // Section names that only share a prefix do not match.
  EXPECT_FALSE(parse(make_elf(records({a}), ".mppi_manifest2"), &ms, &err));
  EXPECT_FALSE(parse(make_elf(records({a}), ".mppi_manifes"), &ms, &err));

  auto payload = records({a});
  payload.resize(payload.size() - 8);
  EXPECT_FALSE(parse(make_elf(payload), &ms, &err));
  EXPECT_NE(err.find("not a multiple of 512"), std::string::npos) << err;

  EXPECT_FALSE(parse(make_elf({}), &ms, &err));
  EXPECT_EQ(err, "empty .mppi_manifest section");
}

TEST(ManifestReader, RejectsBadRecords) {
  std::vector<mppi::Manifest> ms;
  std::string err;
  auto good = make_manifest("ok", mppi::PluginKind::kCost);

  auto m = good;
  m.magic ^= 1;
  EXPECT_FALSE(parse(make_elf(records({good, m})), &ms, &err));
  EXPECT_EQ(err, "manifest record 1: bad magic (not written by MPPI_EXPORT_PLUGIN)");

  for (std::uint32_t k : {0u, static_cast<std::uint32_t>(mppi::PluginKind::kParameterization) + 1u, 0xffffffffu}) {
    m = good;
    m.kind = k;
    EXPECT_FALSE(parse(make_elf(records({m})), &ms, &err)) << k;
    EXPECT_NE(err.find("unknown plugin kind"), std::string::npos) << err;
  }
  m = good;
  std::memset(m.name, 'a', sizeof m.name);
  EXPECT_FALSE(parse(make_elf(records({m})), &ms, &err));
  EXPECT_EQ(err, "manifest record 0: name is not NUL-terminated");
  m = good;
  std::memset(m.description, 'x', sizeof m.description);
  EXPECT_FALSE(parse(make_elf(records({m})), &ms, &err));
  EXPECT_EQ(err, "manifest record 0: description is not NUL-terminated");
  m = good;
  m.name[0] = '\0';
  EXPECT_FALSE(parse(make_elf(records({m})), &ms, &err));
  EXPECT_EQ(err, "manifest record 0: plugin name is not a C identifier");
  m = good;
  std::strcpy(m.name, "bad-name");
  EXPECT_FALSE(parse(make_elf(records({m})), &ms, &err));
  m = good;
  m.version[0] = '\n';
  EXPECT_FALSE(parse(make_elf(records({m})), &ms, &err));
  EXPECT_EQ(err, "manifest record 0: version contains control characters");
}

TEST(ManifestReader, RejectsBrokenHeaders) {
  std::vector<mppi::Manifest> ms;
  std::string err;
  const auto img = make_elf(records({make_manifest("ok", mppi::PluginKind::kCost)}));
  ASSERT_TRUE(parse(img, &ms, &err)) << err;

  EXPECT_FALSE(mppi::read_manifests_from_memory(nullptr, 0, &ms, &err));
  auto bad = img;
  bad[4] = 1;  // ELFCLASS32
  EXPECT_FALSE(parse(bad, &ms, &err));
  EXPECT_EQ(err, "not a 64-bit ELF file");
  bad = img;
  bad[5] = 2;  // big endian
  EXPECT_FALSE(parse(bad, &ms, &err));
  bad = img;
  const std::uint64_t huge = ~std::uint64_t{0} - 16;
  std::memcpy(&bad[0x28], &huge, 8);  // e_shoff near 2^64: must not wrap around
  EXPECT_FALSE(parse(bad, &ms, &err));
  EXPECT_EQ(err, "truncated section header table");
  bad = img;
  const std::uint16_t many = 0xfff0;
  std::memcpy(&bad[0x3C], &many, 2);
  EXPECT_FALSE(parse(bad, &ms, &err));
  EXPECT_EQ(err, "truncated section header table");
  bad = img;
  const std::uint16_t strndx = 9;
  std::memcpy(&bad[0x3E], &strndx, 2);
  EXPECT_FALSE(parse(bad, &ms, &err));
  EXPECT_EQ(err, "bad section name table index");
  // Manifest section offset past the end of the file.
  bad = img;
  std::uint64_t shoff;
  std::memcpy(&shoff, &bad[0x28], 8);
  std::memcpy(&bad[shoff + 2 * 64 + 24], &huge, 8);
  EXPECT_FALSE(parse(bad, &ms, &err));
  EXPECT_EQ(err, "truncated .mppi_manifest section");
  // Extended section numbering (e_shnum = 0, count in section 0's sh_size).
  bad = img;
  const std::uint16_t zero = 0;
  std::memcpy(&bad[0x3C], &zero, 2);
  const std::uint64_t three = 3;
  std::memcpy(&bad[shoff + 32], &three, 8);
  EXPECT_TRUE(parse(bad, &ms, &err)) << err;
  EXPECT_EQ(ms.size(), 1u);
}

TEST(ManifestReader, EveryTruncationOfARealLibraryFailsCleanly) {
  const auto bytes = slurp(kGood);
  ASSERT_GT(bytes.size(), 1000u);
  std::vector<mppi::Manifest> ms;
  std::string err;
  ASSERT_TRUE(parse(bytes, &ms, &err)) << err;
  // The section header table sits at the end: every shorter prefix fails.
  const std::size_t step = std::max<std::size_t>(1, bytes.size() / 3000);
  for (std::size_t n = 0; n < bytes.size(); n += (n < 256 ? 1 : step)) {
    EXPECT_FALSE(mppi::read_manifests_from_memory(bytes.data(), n, &ms, &err)) << n;
    EXPECT_FALSE(err.empty());
  }
}

TEST(ManifestReader, RandomCorruptionNeverCrashesAndNeverYieldsInvalidRecords) {
  const auto base = make_elf(records({make_manifest("alpha", mppi::PluginKind::kCost),
                                      make_manifest("beta", mppi::PluginKind::kSampler)}));
  std::mt19937 rng(12345);
  int accepted = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    auto img = base;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int f = 0; f < flips; ++f) img[rng() % img.size()] = static_cast<unsigned char>(rng());
    if (rng() % 4 == 0) img.resize(rng() % img.size());
    std::vector<mppi::Manifest> ms;
    std::string err;
    if (mppi::read_manifests_from_memory(img.data(), img.size(), &ms, &err)) {
      ++accepted;
      for (const auto& m : ms) {
        EXPECT_EQ(m.magic, mppi::kManifestMagic);
        EXPECT_GE(m.kind, 1u);
        EXPECT_LE(m.kind, 6u);
        EXPECT_LT(std::strlen(m.name), sizeof m.name);
        EXPECT_GT(std::strlen(m.name), 0u);
      }
    } else {
      EXPECT_FALSE(err.empty());
      EXPECT_TRUE(ms.empty());
    }
  }
  EXPECT_GT(accepted, 0);  // flips in padding or descriptions keep the image valid
}

}  // namespace

namespace {

// The fuzzer's seed corpus (tests/fuzz/make_corpus.py) says what it claims.
TEST(ManifestReader, FuzzSeedCorpus) {
  const std::string dir = std::string(MPPI_TEST_SOURCE_DIR) + "/tests/fuzz/corpus/manifest/";
  std::vector<mppi::Manifest> ms;
  std::string err;
  ASSERT_TRUE(mppi::read_manifests(dir + "valid_two_records.elf", &ms, &err)) << err;
  ASSERT_EQ(ms.size(), 2u);
  EXPECT_STREQ(ms[0].name, "alpha");
  EXPECT_STREQ(ms[1].factory, "mppi_factory_beta");
  EXPECT_EQ(ms[1].kind, static_cast<std::uint32_t>(mppi::PluginKind::kTransport));
  EXPECT_FALSE(mppi::read_manifests(dir + "bad_magic.elf", &ms, &err));
  EXPECT_EQ(err, "manifest record 1: bad magic (not written by MPPI_EXPORT_PLUGIN)");
  EXPECT_FALSE(mppi::read_manifests(dir + "truncated_headers.elf", &ms, &err));
  EXPECT_EQ(err, "truncated section header table");
}

}  // namespace
