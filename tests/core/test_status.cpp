#include <cstdlib>

#include <gtest/gtest.h>

#include "msvio/core/status.h"
#include "msvio/core/time.h"

namespace msvio {
namespace {

Result<int> parsePositive(int x) {
  if (x <= 0) return Status::Errorf("value {} is not positive", x);
  return x;
}

TEST(Status, OkAndError) {
  EXPECT_TRUE(Status::Ok().ok());
  const Status e = Status::Error("bad").withContext("file.csv:3");
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(e.message(), "file.csv:3: bad");
}

TEST(Status, Result) {
  auto good = parsePositive(3);
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 3);
  auto bad = parsePositive(-1);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(), "value -1 is not positive");
}

TEST(Time, Conversions) {
  EXPECT_EQ(fromSec(1.5), 1'500'000'000);
  EXPECT_DOUBLE_EQ(toSec(1'403'715'273'262'142'976), 1403715273.262142976);
  // Doubles hold epoch-scale stamps to ~0.25 us: conversions are for math only, never for keys.
  EXPECT_LT(std::llabs(fromSec(toSec(1'403'715'273'262'142'976)) - 1'403'715'273'262'142'976), 1000);
}

}  // namespace
}  // namespace msvio
