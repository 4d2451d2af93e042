// The private line/field/number helpers behind every dataset reader.
#include <gtest/gtest.h>

#include "../../src/io/csv_util.h"

namespace msvio::io_detail {
namespace {

TEST(CsvUtil, SecondsToNanosecondsIsExact) {
  int64_t t = 0;
  ASSERT_TRUE(parseSecondsToNs("1305031102.175304", t));
  EXPECT_EQ(t, 1305031102175304000);
  ASSERT_TRUE(parseSecondsToNs("1403715273.262142976", t));
  EXPECT_EQ(t, 1403715273262142976);
  ASSERT_TRUE(parseSecondsToNs("12", t));
  EXPECT_EQ(t, 12000000000);
  ASSERT_TRUE(parseSecondsToNs(".5", t));
  EXPECT_EQ(t, 500000000);
  ASSERT_TRUE(parseSecondsToNs("1.0000000004", t));  // 10th decimal rounds half up
  EXPECT_EQ(t, 1000000000);
  ASSERT_TRUE(parseSecondsToNs("1.0000000005", t));
  EXPECT_EQ(t, 1000000001);
  ASSERT_TRUE(parseSecondsToNs("  7.25 ", t));
  EXPECT_EQ(t, 7250000000);
  for (const char* bad : {"", ".", "-1.0", "1e9", "1.2.3", "abc", "1,5", "99999999999999999999"}) {
    EXPECT_FALSE(parseSecondsToNs(bad, t)) << bad;
  }
}

TEST(CsvUtil, NumbersAndStamps) {
  double x = 0;
  EXPECT_EQ(parseDouble("9.0874956666666655", x), NumberParse::kOk);
  EXPECT_EQ(x, 9.0874956666666655);
  EXPECT_EQ(parseDouble(" +1e-3 ", x), NumberParse::kOk);
  EXPECT_EQ(x, 1e-3);
  EXPECT_EQ(parseDouble("nan", x), NumberParse::kNonFinite);
  EXPECT_EQ(parseDouble("-inf", x), NumberParse::kNonFinite);
  EXPECT_EQ(parseDouble("1e999", x), NumberParse::kNonFinite);
  EXPECT_EQ(parseDouble("1.5x", x), NumberParse::kMalformed);
  EXPECT_EQ(parseDouble("", x), NumberParse::kMalformed);
  int64_t t = 0;
  EXPECT_TRUE(parseInt64("1403715273262142976", t));
  EXPECT_EQ(t, 1403715273262142976);
  EXPECT_FALSE(parseInt64("1403715273262142976.0", t));
  EXPECT_FALSE(parseInt64("99999999999999999999", t));
}

TEST(CsvUtil, SplitFields) {
  std::string_view f[4];
  EXPECT_EQ(splitFields("1, a.png ,x", ',', f, 4), 3u);
  EXPECT_EQ(f[1], "a.png");
  EXPECT_EQ(splitFields("1,2,3,4,5,6", ',', f, 4), 6u);  // counts beyond the stored ones
  EXPECT_EQ(splitFields("1,", ',', f, 4), 2u);
  EXPECT_EQ(f[1], "");
  EXPECT_EQ(splitFields("  1305.1 \t rgb/x.png  ", ' ', f, 4), 2u);
  EXPECT_EQ(f[0], "1305.1");
  EXPECT_EQ(f[1], "rgb/x.png");
  EXPECT_TRUE(isCommentOrBlank("  # note"));
  EXPECT_TRUE(isCommentOrBlank(" \t"));
  EXPECT_FALSE(isCommentOrBlank("1,2"));
}

}  // namespace
}  // namespace msvio::io_detail
