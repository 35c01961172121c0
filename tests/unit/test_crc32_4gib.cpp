// airs::state::crc32 over more than 4 GiB (zlib's lengths are 32 bits): a
// few seconds of CRC over the zero page, so label `slow`, apart from the
// unit tests of run state (test_run_state.cpp).
#include <sys/mman.h>
#include <zlib.h>

#include <cstdint>
#include <string>

#include <gtest/gtest.h>

#include "airs/state/files.hpp"

namespace {

// CRC-32 of n zero bytes by zlib's crc32_combine64 (doubling), independent
// of the streaming code under test.
std::uint32_t crc_of_zeros(std::uint64_t n) {
  const unsigned char zero = 0;
  uLong one = ::crc32(0L, &zero, 1), acc = 0;
  std::uint64_t have = 0;
  uLong pow = one;  // CRC of 2^k zeros
  for (std::uint64_t len = 1; n > 0; n >>= 1, len <<= 1) {
    if (n & 1) {
      acc = have == 0 ? pow : crc32_combine64(acc, pow, static_cast<z_off64_t>(len));
      have += len;
    }
    pow = crc32_combine64(pow, pow, static_cast<z_off64_t>(len));
  }
  return static_cast<std::uint32_t>(acc);
}

TEST(Crc32, BeyondFourGiB) {
  // 4 GiB + 3 zero bytes of anonymous memory mapped to the kernel's zero
  // page (no RSS). A 32-bit length would see 3 bytes.
  const std::size_t n = (std::size_t{1} << 32) + 3;
  void* p = ::mmap(nullptr, n, PROT_READ, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE | MAP_POPULATE, -1, 0);
  if (p == MAP_FAILED) GTEST_SKIP() << "cannot map 4 GiB of address space";
  const std::uint32_t got = airs::state::crc32(airs::state::ByteSpan(p, n));
  ::munmap(p, n);
  EXPECT_EQ(crc_of_zeros(3), airs::state::crc32(std::string(3, '\0')));  // the reference itself
  EXPECT_EQ(got, crc_of_zeros(n));
  EXPECT_NE(got, crc_of_zeros(3));
}

}  // namespace
